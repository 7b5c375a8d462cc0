// "expm" (contour integral of the resolvent) against exp(tA)c0 in long double,
// at total Péclet numbers 1 … 1e4 with plug and pure-advection faces; its
// output times, refusals; CVODE's tridiagonal solver against its band solver;
// the global error of "implicit" against rtol.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "helpers.hpp"
#include "segflux/solvers/transient.hpp"

using namespace segflux::solvers;
using test::uniform_faces;

namespace {

using LD = long double;

// exp(tA)c0 by Eigen's scaling and squaring in long double, A assembled here
// from sg_weights (not from the solvers' operator).
std::vector<double> reference(const Problem& p, const std::vector<double>& c0, double t) {
  const std::size_t n = p.cells();
  const auto h = p.widths();
  Eigen::Matrix<LD, -1, -1> A = Eigen::Matrix<LD, -1, -1>::Zero(n, n);
  for (std::size_t f = 0; f + 1 < n; ++f) {
    const SgWeights s = sg_weights(p.w[f], p.D[f], 0.5 * (h[f] + h[f + 1]));
    A(f, f) -= s.a / h[f];
    A(f, f + 1) += s.b / h[f];
    A(f + 1, f) += s.a / h[f + 1];
    A(f + 1, f + 1) -= s.b / h[f + 1];
  }
  Eigen::Matrix<LD, -1, 1> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = c0[i];
  const Eigen::Matrix<LD, -1, -1> E = (A * static_cast<LD>(t)).exp();
  const Eigen::Matrix<LD, -1, 1> y = E * x;
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = static_cast<double>(y[i]);
  return r;
}

enum class Faces { plain, plug, advection };

// D ∝ √(1 − 0.9z), w = pe·D·(1 + z)/1.5: total Péclet ∫w/D dz = pe. A plug face
// (D = w = 0) in the middle, or two pure-advection faces (D = 0) pointing at each other.
Problem scene(std::size_t n, double pe, Faces kind) {
  Problem p;
  p.faces = uniform_faces(n);
  for (std::size_t f = 1; f < n; ++f) {
    const double z = p.faces[f];
    double D = std::sqrt(1.0 - 0.9 * z), w = pe * D * (1 + z) / 1.5;
    if (kind == Faces::plug && f == n / 2) w = D = 0;
    if (kind == Faces::advection && f == n / 3) D = 0;
    if (kind == Faces::advection && f == 2 * n / 3) {
      D = 0;
      w = -w;
    }
    p.w.push_back(w);
    p.D.push_back(D);
  }
  return p;
}

std::vector<double> wavy(const Problem& p) {
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::cos(5.0 * z));
  return c0;
}

}  // namespace

// The coarse rule of expm meets rtol (its error estimate), the returned fine rule
// is far more accurate: assert relative L1 ≤ rtol against the long-double
// exponential at every Péclet number and horizon (from 1% of the advective time
// 1/pe to 3 diffusive times, where c is steady). Measured (N = 60): ≤ 1.3e-12 at
// rtol = 1e-6, ≤ 3e-13 at 1e-10.
TEST(Expm, MatchesLongDoubleExponentialFromPe1To1e4) {
  for (double pe : {1.0, 10.0, 50.0, 200.0, 1e4})
    for (Faces kind : {Faces::plain, Faces::plug, Faces::advection}) {
      const Problem p = scene(60, pe, kind);
      const auto c0 = wavy(p);
      for (double t : {0.01 / pe, 1.0 / pe, 3.0 / pe, 3.0}) {
        const auto ref = reference(p, c0, t);
        for (double rtol : {1e-6, 1e-10}) {
          TransientOptions o;
          o.t_end = t;
          o.rtol = rtol;
          o.atol = 1e-3 * rtol;
          const TransientResult r = integrate(p, c0, "expm", o);
          EXPECT_LE(test::rel_l1(p, r.c, ref), rtol)
              << "Pe " << pe << " faces " << static_cast<int>(kind) << " t " << t << " rtol " << rtol;
          EXPECT_LE(r.raw_mass_drift, 1e-12) << "Pe " << pe << " t " << t;
          EXPECT_GE(r.min_c, 0.0);
        }
      }
    }
}

// Mass per region: a plug face splits the domain and no mass crosses it, as
// integrated (before integrate()'s projection): each side keeps its mass to 1e-12
// relative (round-off of ~60 cells times the rule's normalisation error).
TEST(Expm, KeepsTheMassOfEachRegion) {
  const Problem p = scene(60, 50.0, Faces::plug);
  const auto c0 = wavy(p);
  TransientOptions o;
  o.t_end = 0.02;
  o.clip_negative = false;
  const TransientResult r = integrate(p, c0, "expm", o);
  double left0 = 0, left1 = 0, right0 = 0, right1 = 0;
  for (std::size_t i = 0; i < 60; ++i) {
    (i < 30 ? left0 : right0) += c0[i];
    (i < 30 ? left1 : right1) += r.c[i];
  }
  EXPECT_NEAR(left1, left0, 1e-12 * left0);
  EXPECT_NEAR(right1, right0, 1e-12 * right0);
  EXPECT_LE(r.raw_mass_drift, 1e-12);
  EXPECT_GT(test::rel_l1(p, r.c, c0), 1e-2);  // and it moved
}

// Several output times from one call: each c(t_k) matches the reference to rtol
// (errors add over the intervals: 5 intervals, each far below rtol), and the
// same as separate integrate() calls from c0 to rtol.
TEST(Expm, SeveralOutputTimes) {
  const Problem p = scene(60, 10.0, Faces::plain);
  const auto c0 = wavy(p);
  const std::vector<double> times{0.001, 0.01, 0.03, 0.1, 1.0};
  TransientOptions o;
  o.rtol = 1e-8;
  o.atol = 1e-11;
  const auto rs = integrate_at(p, c0, "expm", times, o);
  ASSERT_EQ(rs.size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_EQ(rs[k].t_reached, times[k]);
    EXPECT_LE(test::rel_l1(p, rs[k].c, reference(p, c0, times[k])), o.rtol) << times[k];
    TransientOptions one = o;
    one.t_end = times[k];
    EXPECT_LE(test::rel_l1(p, rs[k].c, integrate(p, c0, "expm", one).c), o.rtol) << times[k];
  }
  // Any back end takes the list; bad lists are refused.
  const auto cv = integrate_at(p, c0, "cvode", times, o);
  EXPECT_LE(test::rel_l1(p, cv.back().c, rs.back().c), 10 * o.rtol);
  EXPECT_THROW(integrate_at(p, c0, "expm", {0.1, 0.05}, o), std::invalid_argument);
  EXPECT_THROW(integrate_at(p, c0, "expm", {0.0, 0.05}, o), std::invalid_argument);
}

// Refusals: a tolerance below the rounding of the contour sum (its terms reach
// e^M max|c| with M = πN/24 ≈ 4.5, so 8ε·e^M ≈ 1.6e-13 > rtol = 1e-15) is
// refused naming the rounding; a high-Péclet case whose estimate needs the step
// halved (measured: 4 substeps) is refused under max_steps = 1, naming it.
TEST(Expm, RefusesWhatItCannotDeliver) {
  const Problem p = scene(60, 10.0, Faces::plain);
  TransientOptions o;
  o.t_end = 0.1;
  o.rtol = 1e-15;
  o.atol = 1e-18;
  try {
    integrate(p, wavy(p), "expm", o);
    FAIL() << "expm accepted rtol = 1e-15";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("rounding"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("expm", 0), 0u) << e.what();
  }
  const Problem q = scene(60, 200.0, Faces::plain);
  TransientOptions h;
  h.t_end = 0.0015;
  h.rtol = 1e-6;
  h.atol = 1e-9;
  const TransientResult ok = integrate(q, wavy(q), "expm", h);
  ASSERT_GT(ok.counters.steps, 1) << "the case no longer needs substeps: pick another";
  h.max_steps = 1;
  try {
    integrate(q, wavy(q), "expm", h);
    FAIL() << "expm exceeded max_steps = 1";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
  }
}

// CVODE with the tridiagonal SUNLinearSolver and with SUNLinSol_Band solve the
// same Newton systems exactly (both direct): the answers agree to the
// tolerance (measured 1.5e-11 at rtol 1e-8: the band path reuses stale
// γ with a correction, so the step sequences differ slightly).
TEST(CvodeLinearSolver, TridiagonalAgreesWithBand) {
  for (double pe : {1.0, 50.0}) {
    const Problem p = scene(200, pe, Faces::plug);
    const auto c0 = wavy(p);
    TransientOptions o;
    o.t_end = 0.5 / pe;
    o.rtol = 1e-8;
    o.atol = 1e-11;
    const TransientResult tri = integrate(p, c0, "cvode", o);
    o.cvode_band = true;
    const TransientResult band = integrate(p, c0, "cvode", o);
    EXPECT_LE(test::rel_l1(p, tri.c, band.c), o.rtol) << pe;
    EXPECT_GT(tri.counters.linear_solves, 0);
    EXPECT_GE(tri.counters.nonlinear_iterations, tri.counters.linear_solves);
    EXPECT_GT(tri.counters.factorizations, 0);
  }
}

// "implicit" controls its step so that the global error follows rtol
// (tolerance proportionality): on a chute-like problem half-way to steady,
// error/rtol is the same to a factor 2 from rtol 1e-6 to 1e-10 (measured 3.75,
// 3.85, 3.85; 0.8–1.3 on the bench scenes; before, it grew from 1.1 to 720),
// and stays below 30 at 1e-12, where the step tolerance is floored at 10 ε
// (measured 14.6).
TEST(Implicit, GlobalErrorFollowsRtol) {
  Problem p;
  p.faces = uniform_faces(40);
  for (std::size_t f = 1; f < 40; ++f) {
    const double z = p.faces[f];
    p.w.push_back(4.0 * std::sqrt(1.0 - z));
    p.D.push_back(std::sqrt(1.0 - z));
  }
  const auto c0 = wavy(p);
  const auto ref = reference(p, c0, 0.05);
  auto ratio = [&](double rtol) {
    TransientOptions o;
    o.t_end = 0.05;
    o.rtol = rtol;
    o.atol = 1e-3 * rtol;
    return test::rel_l1(p, integrate(p, c0, "implicit", o).c, ref) / rtol;
  };
  const double r6 = ratio(1e-6);
  EXPECT_GE(r6, 0.3);
  EXPECT_LE(r6, 5.0);
  for (double rtol : {1e-8, 1e-10}) {
    const double r = ratio(rtol);
    EXPECT_GE(r / r6, 0.5) << rtol;
    EXPECT_LE(r / r6, 2.0) << rtol;
  }
  EXPECT_LE(ratio(1e-12), 30.0);
}
