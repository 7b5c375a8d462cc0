// Steady state against analytic profiles c ∝ exp(∫ w/D dz).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "helpers.hpp"
#include "segflux/solvers/steady.hpp"

using namespace segflux::solvers;
using test::make_problem;
using test::uniform_faces;

namespace {

// ln Σ_j exp(v_j), in long double, for the independent normalisation.
long double lse(const std::vector<long double>& v) {
  const long double m = *std::max_element(v.begin(), v.end());
  long double s = 0;
  for (long double x : v) s += std::exp(x - m);
  return m + std::log(s);
}

// Closed form of ln Σ_j h e^{q z_j} for a uniform grid, z_j = (j + 1/2) h
// (geometric series), so the reference does not share the solver's log-sum-exp.
double log_norm_uniform(double q, double h, std::size_t n) {
  if (q == 0) return std::log(h * static_cast<double>(n));
  const double zlast = (q > 0) ? (static_cast<double>(n) - 0.5) * h : 0.5 * h;
  const double a = std::fabs(q) * h;
  return std::log(h) + q * zlast + std::log(-std::expm1(-a * static_cast<double>(n))) -
         std::log(-std::expm1(-a));
}

// The 1e-10 relative requirement on c, as a bound on ln c: 1e-10, plus the
// rounding of ln c itself (a few ulp of the span of ln c over the domain),
// which no method in double precision can beat once that span exceeds ~1e6.
double log_tol(double span) { return 1e-10 + 8 * 2.2e-16 * span; }

}  // namespace

// Constant w, D on a uniform grid: the SG steady state is exact at the cell
// centres, c_i = M e^{q z_i} / Σ_j h e^{q z_j}, q = w/D. Pe per cell 1e-6 … 1e6.
TEST(Steady, ConstantCoefficientsMatchExponentialAtAllPeclet) {
  const std::size_t n = 50;
  const double L = 1.0, h = L / n, D = 0.7, M = 2.5;
  for (double pe_cell : {1e-6, 1e-3, 0.1, 1.0, 10.0, 1e3, 1e6}) {
    for (double sign : {1.0, -1.0}) {
      const double q = sign * pe_cell / h, w = q * D;
      Problem p = make_problem(uniform_faces(n, L), [&](double) { return w; },
                               [&](double) { return D; });
      std::vector<double> c0(n, M / L);
      const SteadyResult r = solve_steady(p, c0);
      const double ln_s = log_norm_uniform(q, h, n);
      const double span = std::fabs(q) * L;
      const auto z = p.centres();
      for (std::size_t i = 0; i < n; ++i) {
        const double ref = std::log(M) + q * z[i] - ln_s;
        ASSERT_TRUE(std::isfinite(r.log_c[i])) << "Pe " << pe_cell << " i " << i;
        EXPECT_NEAR(r.log_c[i], ref, log_tol(span)) << "Pe " << pe_cell * sign << " i " << i;
        if (std::fabs(ref) < 700) {  // c itself, where it is a normal double
          EXPECT_NEAR(r.c[i], std::exp(ref), log_tol(span) * std::exp(ref));
        }
      }
      EXPECT_NEAR(mass(p, r.c), M, 1e-12 * M) << "Pe " << pe_cell * sign;
      EXPECT_EQ(r.regions, 1);
      EXPECT_TRUE(r.note.empty());
    }
  }
}

// Smoothly varying coefficients. The SG steady state satisfies
// ln c_{i+1} − ln c_i = w_f Δ_f / D_f exactly, so it reproduces
// c ∝ exp(Q(z)), Q' = w/D, when the face values carry the exact integral,
// w_f = D_f (Q(z_{i+1}) − Q(z_i))/Δ_f (a "Pe_face = ∫ w/D" discretisation).
// D_f varies (1 + 0.5 cos 5z), Q = S (sin 3z + z²) changes slope sign, the
// grid is stretched, and S sweeps the largest Pe per cell from 1e-6 to 1e6.
TEST(Steady, VaryingCoefficientsExactWithIntegratedFacePeclet) {
  const std::size_t n = 120;
  const double L = 2.0, M = 1.3;
  std::vector<double> faces(n + 1);
  for (std::size_t i = 0; i <= n; ++i) {
    const double x = static_cast<double>(i) / n;
    faces[i] = L * (x + 0.2 * std::sin(M_PI * x) / M_PI);
  }
  auto Qu = [](double z) { return std::sin(3 * z) + z * z; };
  for (double pe_max : {1e-6, 1e-2, 1.0, 1e2, 1e4, 1e6}) {
    Problem p;
    p.faces = faces;
    const auto z = p.centres();
    double raw_max = 0;
    for (std::size_t i = 0; i + 1 < n; ++i) raw_max = std::max(raw_max, std::fabs(Qu(z[i + 1]) - Qu(z[i])));
    const double S = pe_max / raw_max;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double Df = 1.0 + 0.5 * std::cos(5 * faces[i + 1]);
      const double dz = z[i + 1] - z[i];
      p.D.push_back(Df);
      p.w.push_back(Df * S * (Qu(z[i + 1]) - Qu(z[i])) / dz);
    }
    std::vector<double> c0(n, M / L);
    const SteadyResult r = solve_steady(p, c0);
    const auto hw = p.widths();
    std::vector<long double> v(n);
    double qmin = 1e300, qmax = -1e300;
    for (std::size_t i = 0; i < n; ++i) {
      v[i] = static_cast<long double>(S) * Qu(z[i]) + std::log(static_cast<long double>(hw[i]));
      qmin = std::min(qmin, S * Qu(z[i]));
      qmax = std::max(qmax, S * Qu(z[i]));
    }
    const long double ln_s = lse(v);
    for (std::size_t i = 0; i < n; ++i) {
      const double ref = static_cast<double>(std::log(static_cast<long double>(M)) + S * Qu(z[i]) - ln_s);
      EXPECT_NEAR(r.log_c[i], ref, log_tol(qmax - qmin)) << "Pe_max " << pe_max << " i " << i;
    }
    EXPECT_NEAR(mass(p, r.c), M, 1e-12 * M);
  }
}

// The same smooth profile with the natural point values w(z_f), D(z_f):
// ln c_{i+1} − ln c_i = Δ q(z_f) is the midpoint rule of ∫ q, so on a uniform
// grid the error in ln c is O(Δz²). Measured order must be 2 ± 0.1.
TEST(Steady, PointValueFacesConvergeAtSecondOrder) {
  const double L = 2.0;
  auto Q = [](double z) { return 3.0 * (std::sin(3 * z) + z * z); };
  auto q = [](double z) { return 3.0 * (3 * std::cos(3 * z) + 2 * z); };
  auto D = [](double z) { return 1.0 + 0.5 * std::cos(5 * z); };
  std::vector<double> err;
  for (std::size_t n : {100, 200, 400, 800}) {
    Problem p = make_problem(uniform_faces(n, L), [&](double z) { return q(z) * D(z); }, D);
    const SteadyResult r = solve_steady(p, std::vector<double>(n, 1.0));
    const auto z = p.centres();
    // Compare shapes: remove the constant by anchoring at cell 0.
    double e = 0;
    for (std::size_t i = 0; i < n; ++i)
      e = std::max(e, std::fabs((r.log_c[i] - r.log_c[0]) - (Q(z[i]) - Q(z[0]))));
    err.push_back(e);
  }
  for (std::size_t k = 0; k + 1 < err.size(); ++k) {
    const double order = std::log2(err[k] / err[k + 1]);
    EXPECT_NEAR(order, 2.0, 0.1) << "refinement " << k;
  }
}

// A profile spanning e^{1e5}: c underflows to 0 over most of the domain, ln c
// stays finite and exact, the mass is kept.
TEST(Steady, ProfileFarBeyondDoubleRange) {
  const std::size_t n = 200;
  const double L = 1.0, h = L / n, D = 1e-3, q = 1e5, w = q * D, M = 1.0;
  Problem p = make_problem(uniform_faces(n, L), [&](double) { return w; }, [&](double) { return D; });
  const SteadyResult r = solve_steady(p, std::vector<double>(n, 1.0));
  ASSERT_TRUE(test::all_finite(r.log_c));
  ASSERT_TRUE(test::all_finite(r.c));
  const double ln_s = log_norm_uniform(q, h, n);
  const auto z = p.centres();
  std::size_t underflowed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(r.log_c[i], std::log(M) + q * z[i] - ln_s, log_tol(q * L));
    EXPECT_GE(r.c[i], 0.0);
    if (r.c[i] == 0.0) ++underflowed;
  }
  EXPECT_GT(underflowed, n / 2);
  EXPECT_GT(r.c[n - 1], 0.0);
  EXPECT_NEAR(mass(p, r.c), M, 1e-12);
}

// A plug (D = w = 0 faces) cuts the domain: two flowing regions keep their
// initial mass, the plug cells keep c0.
TEST(Steady, PlugKeepsRegionMassesAndPlugConcentration) {
  const std::size_t n = 30;
  Problem p = make_problem(uniform_faces(n), [](double) { return 2.0; }, [](double) { return 0.5; });
  for (std::size_t k = 12; k <= 16; ++k) p.w[k] = p.D[k] = 0.0;  // cells 13..16 isolated
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  std::vector<double> c0(n);
  for (double& x : c0) x = u(rng);
  const SteadyResult r = solve_steady(p, c0);
  EXPECT_EQ(r.regions, 2);
  EXPECT_EQ(r.isolated_cells, 4);
  EXPECT_FALSE(r.note.empty());
  const double h = 1.0 / n;
  auto region_mass = [&](const std::vector<double>& c, std::size_t a, std::size_t b) {
    double m = 0;
    for (std::size_t i = a; i <= b; ++i) m += c[i] * h;
    return m;
  };
  EXPECT_NEAR(region_mass(r.c, 0, 12), region_mass(c0, 0, 12), 1e-12 * region_mass(c0, 0, 12));
  EXPECT_NEAR(region_mass(r.c, 17, 29), region_mass(c0, 17, 29), 1e-12 * region_mass(c0, 17, 29));
  for (std::size_t i = 13; i <= 16; ++i) EXPECT_EQ(r.c[i], c0[i]);
  const double pe = 2.0 * h / 0.5;
  for (std::size_t i : {0, 5, 11, 17, 20, 28})
    EXPECT_NEAR(r.log_c[i + 1] - r.log_c[i], pe, 1e-12) << i;
  EXPECT_TRUE(test::all_finite(r.c));
}

// Pure-advection faces (D = 0, w ≠ 0): the drained side is emptied (c = 0,
// ln c = −∞), the mass goes downstream, nothing is NaN.
TEST(Steady, PureAdvectionFaceDrainsOneSide) {
  const std::size_t n = 20;
  for (double dir : {1.0, -1.0}) {
    Problem p = make_problem(uniform_faces(n), [](double) { return 1.0; }, [](double) { return 1.0; });
    p.D[9] = 0.0;
    p.w[9] = dir * 0.8;
    const std::vector<double> c0(n, 1.0);
    const SteadyResult r = solve_steady(p, c0);
    EXPECT_EQ(r.drained_faces, 1);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_FALSE(std::isnan(r.c[i]) || std::isnan(r.log_c[i]));
      const bool drained = (dir > 0) ? i <= 9 : i >= 10;
      if (drained) {
        EXPECT_EQ(r.c[i], 0.0) << i;
        EXPECT_EQ(r.log_c[i], -INFINITY) << i;
      } else {
        EXPECT_GT(r.c[i], 0.0) << i;
      }
    }
    EXPECT_NEAR(mass(p, r.c), 1.0, 1e-12);
  }
  // A source segment drained on both sides splits its mass half/half (documented convention).
  Problem p = make_problem(uniform_faces(n), [](double) { return 0.0; }, [](double) { return 1.0; });
  p.D[4] = 0.0;
  p.w[4] = -1.0;  // cells 5.. drain left across face 4
  p.D[14] = 0.0;
  p.w[14] = 1.0;  // cells ..14 drain right across face 14
  std::vector<double> c0(n, 0.0);
  for (std::size_t i = 5; i <= 14; ++i) c0[i] = 1.0;
  const SteadyResult r = solve_steady(p, c0);
  for (std::size_t i = 5; i <= 14; ++i) EXPECT_EQ(r.c[i], 0.0);
  double left = 0, right = 0;
  for (std::size_t i = 0; i <= 4; ++i) left += r.c[i] / n;
  for (std::size_t i = 15; i < n; ++i) right += r.c[i] / n;
  EXPECT_NEAR(left, 0.25, 1e-14);
  EXPECT_NEAR(right, 0.25, 1e-14);
  EXPECT_NE(r.note.find("half"), std::string::npos);
}

TEST(Steady, TinyGridsAndEmptyRegions) {
  // N = 1: nothing moves.
  Problem p1;
  p1.faces = {0.0, 0.5};
  const SteadyResult r1 = solve_steady(p1, {3.0});
  EXPECT_NEAR(r1.c[0], 3.0, 1e-15);
  // N = 4 with Pe = 1 per cell, exact ratios e.
  Problem p4 = make_problem(uniform_faces(4), [](double) { return 4.0; }, [](double) { return 1.0; });
  const SteadyResult r4 = solve_steady(p4, std::vector<double>(4, 1.0));
  for (std::size_t i = 0; i + 1 < 4; ++i) EXPECT_NEAR(r4.c[i + 1] / r4.c[i], std::exp(1.0), 1e-14);
  // A region with no mass stays empty, not NaN.
  Problem pz = p4;
  pz.w[1] = pz.D[1] = 0.0;
  const SteadyResult rz = solve_steady(pz, {0.0, 0.0, 1.0, 1.0});
  EXPECT_EQ(rz.c[0], 0.0);
  EXPECT_EQ(rz.c[1], 0.0);
  EXPECT_NEAR(rz.c[2] + rz.c[3], 2.0, 1e-14);
  EXPECT_THROW(solve_steady(p4, {1.0, -1.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(solve_steady(p4, {1.0, 1.0}), std::invalid_argument);
}
