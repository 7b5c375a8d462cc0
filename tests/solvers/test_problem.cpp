// Bernoulli function, SG flux limits, Problem::validate.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "helpers.hpp"
#include "segflux/solvers/problem.hpp"

using namespace segflux::solvers;

namespace {
// Independent reference: long double quotient (valid away from 0 and overflow).
double bernoulli_ld(double x) {
  const long double X = x;
  return static_cast<double>(X / std::expm1(X));
}
}  // namespace

TEST(Bernoulli, ValueAtZeroAndSeriesRegion) {
  EXPECT_EQ(bernoulli(0.0), 1.0);
  // B(x) = 1 − x/2 + x²/12 − …: at x = 1e-10 the quotient x/expm1(x) is exact to 1 ulp.
  for (double x : {1e-300, 1e-12, 1e-10, -1e-8, 1e-6, -5e-4, 9.99e-4, 1.001e-3, 0.3, -2.0, 17.0}) {
    EXPECT_NEAR(bernoulli(x), bernoulli_ld(x), 4e-16 * std::fabs(bernoulli_ld(x))) << "x = " << x;
  }
}

TEST(Bernoulli, LargeArgumentsNeitherOverflowNorNaN) {
  // B(−x) = B(x) + x exactly in real arithmetic.
  for (double x : {30.0, 300.0, 700.0, 710.0, 800.0, 1e5, 1e300}) {
    const double bp = bernoulli(x), bm = bernoulli(-x);
    EXPECT_TRUE(std::isfinite(bp) && std::isfinite(bm)) << x;
    EXPECT_GE(bp, 0.0);
    EXPECT_NEAR(bm, x + bp, 4e-16 * x) << x;
  }
  EXPECT_NEAR(bernoulli(700.0), 700.0 * std::exp(-700.0), 1e-15 * 700.0 * std::exp(-700.0));
  EXPECT_EQ(bernoulli(1e300), 0.0);
  EXPECT_EQ(bernoulli(INFINITY), 0.0);
  EXPECT_EQ(bernoulli(-INFINITY), INFINITY);
}

TEST(SgFlux, SmallPecletIsCentralDiffusionPlusCentralAdvection) {
  const double D = 2.0, dz = 0.1, cl = 3.0, cr = 1.5;
  for (double pe : {1e-12, 1e-8, -1e-6}) {
    const double w = pe * D / dz;
    const double central = D * (cl - cr) / dz + w * 0.5 * (cl + cr);
    // SG = central + (D/dz)(Pe²/12)(cl − cr) + O(Pe⁴): B(∓Pe) = 1 ± Pe/2 + Pe²/12 + …
    const double second = D / dz * pe * pe / 12.0 * (cl - cr);
    EXPECT_NEAR(sg_flux(w, D, dz, cl, cr), central + second, 1e-14 * std::fabs(central)) << pe;
    EXPECT_GT(std::fabs(second), 0.0);
  }
  EXPECT_NEAR(sg_flux(0.0, D, dz, cl, cr), D * (cl - cr) / dz, 1e-15);
}

TEST(SgFlux, LargePecletIsUpwind) {
  const double dz = 0.1, cl = 3.0, cr = 1.5;
  for (double pe : {1e3, 1e8, 1e300}) {
    const double w = 0.7, D = w * dz / pe;
    EXPECT_NEAR(sg_flux(w, D, dz, cl, cr), w * cl, 1e-14 * w * cl) << pe;
    EXPECT_NEAR(sg_flux(-w, D, dz, cl, cr), -w * cr, 1e-14 * w * cr) << pe;
  }
  // Pe overflowing (D subnormal) is still upwind, not NaN.
  EXPECT_NEAR(sg_flux(1e10, 1e-320, 1.0, cl, cr), 1e10 * cl, 1e-5 * cl);
}

TEST(SgFlux, ZeroDiffusivityFace) {
  EXPECT_EQ(sg_flux(2.0, 0.0, 0.1, 3.0, 1.5), 2.0 * 3.0);
  EXPECT_EQ(sg_flux(-2.0, 0.0, 0.1, 3.0, 1.5), -2.0 * 1.5);
  EXPECT_EQ(sg_flux(0.0, 0.0, 0.1, 3.0, 1.5), 0.0);  // plug face
  const SgWeights s = sg_weights(0.0, 0.0, 0.1);
  EXPECT_EQ(s.a, 0.0);
  EXPECT_EQ(s.b, 0.0);
}

TEST(SgFlux, ZeroAtTheExponentialRatioAndWeightsIdentity) {
  const double dz = 0.05, D = 0.3;
  for (double pe : {-50.0, -1.0, -1e-4, 1e-4, 0.999, 1.0, 1.001, 7.0, 200.0}) {
    const double w = pe * D / dz;
    const SgWeights s = sg_weights(w, D, dz);
    EXPECT_GE(s.a, 0.0);
    EXPECT_GE(s.b, 0.0);
    EXPECT_NEAR(s.a - s.b, w, 1e-14 * (std::fabs(w) + D / dz)) << pe;
    // cr/cl = e^Pe gives J = 0 (relative to the size of either term).
    const double cl = 1.0, cr = std::exp(pe);
    EXPECT_NEAR(sg_flux(w, D, dz, cl, cr), 0.0, 1e-14 * s.a * cl) << pe;
  }
}

TEST(ProblemValidate, NamesTheArrayIndexAndValue) {
  Problem p = test::make_problem(test::uniform_faces(4), [](double) { return 1.0; },
                                 [](double) { return 1.0; });
  EXPECT_NO_THROW(p.validate());
  Problem q = p;
  q.D[1] = -2.5;
  try {
    q.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("D[1] = -2.5"), std::string::npos) << e.what();
  }
  q = p;
  q.w[2] = NAN;
  EXPECT_THROW(q.validate(), std::invalid_argument);
  q = p;
  q.faces[2] = q.faces[1];
  try {
    q.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("faces[2]"), std::string::npos) << e.what();
  }
  q = p;
  q.w.pop_back();
  EXPECT_THROW(q.validate(), std::invalid_argument);
  q = p;
  q.D[0] = 0.0;  // pure-advection face: allowed
  EXPECT_NO_THROW(q.validate());
}

TEST(Mass, CompensatedSumOfManyCells) {
  const std::size_t n = 100000;
  Problem p = test::make_problem(test::uniform_faces(n, 3.0), [](double) { return 0.0; },
                                 [](double) { return 1.0; });
  std::vector<double> c(n, 1.0 / 3.0);
  EXPECT_NEAR(mass(p, c), 1.0, 1e-15);
  EXPECT_THROW(mass(p, std::vector<double>(n - 1, 1.0)), std::invalid_argument);
}

TEST(Helpers, ErrorMeasuresCanFail) {
  Problem p = test::make_problem(test::uniform_faces(2), [](double) { return 0.0; },
                                 [](double) { return 1.0; });
  EXPECT_NEAR(test::rel_l1(p, {1.0, 2.0}, {1.0, 1.0}), 0.5, 1e-15);
  EXPECT_NEAR(test::rel_max({1.0, 2.0}, {1.0, 1.0}), 1.0, 1e-15);
  EXPECT_FALSE(test::all_finite({1.0, NAN}));
  EXPECT_TRUE(test::all_finite({1.0, 0.0}));
}
