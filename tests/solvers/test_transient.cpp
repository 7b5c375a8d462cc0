// Transient back ends: convergence to the steady state, accuracy at finite
// time against the matrix exponential, mass, positivity, guards.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "helpers.hpp"
#include "segflux/solvers/steady.hpp"
#include "segflux/solvers/transient.hpp"

using namespace segflux::solvers;
using test::make_problem;
using test::uniform_faces;

namespace {

// Independent reference at finite time: c(t) = exp(tA) c0 with A assembled
// here from sg_flux (one unit vector at a time), not from the solvers' operator.
std::vector<double> expm_reference(const Problem& p, const std::vector<double>& c0, double t) {
  const std::size_t n = p.cells();
  const auto h = p.widths();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<double> e(n, 0.0);
    e[j] = 1.0;
    for (std::size_t f = 0; f + 1 < n; ++f) {
      const double J = sg_flux(p.w[f], p.D[f], 0.5 * (h[f] + h[f + 1]), e[f], e[f + 1]);
      A(f, j) -= J / h[f];
      A(f + 1, j) += J / h[f + 1];
    }
  }
  Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(c0.data(), n);
  Eigen::MatrixXd E = (A * t).exp();
  Eigen::VectorXd y = E * x;
  return std::vector<double>(y.data(), y.data() + n);
}

// Chute-like: w, D ∝ √(1 − z) (Bagnold), w/D = 4, upward drift.
Problem chute(std::size_t n) {
  return make_problem(uniform_faces(n), [](double z) { return 4.0 * std::sqrt(1.0 - z); },
                      [](double z) { return std::sqrt(1.0 - z); });
}

std::vector<double> bump(const Problem& p) {
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.8 * std::cos(6.0 * z));
  return c0;
}

class EveryMethod : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST(Transient, MethodNamesAndUnknownMethod) {
  const auto& m = transient_methods();
  ASSERT_EQ(m.size(), 6u);
  EXPECT_EQ(m[0], "implicit");
  EXPECT_EQ(m[5], "expm");
  Problem p = chute(10);
  try {
    integrate(p, bump(p), "euler", TransientOptions{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rosenbrock4"), std::string::npos) << e.what();
  }
  TransientOptions bad;
  bad.rtol = -1;
  EXPECT_THROW(integrate(p, bump(p), "implicit", bad), std::invalid_argument);
}

// Finite time t = 0.05 (the profile is still far from steady): every back end
// matches exp(tA)c0 to 100·rtol in relative L1 (rtol bounds the local error;
// the global error is a modest multiple of it).
TEST_P(EveryMethod, MatchesMatrixExponentialAtFiniteTime) {
  const Problem p = chute(40);
  const auto c0 = bump(p);
  TransientOptions opt;
  opt.t_end = 0.05;
  opt.rtol = 1e-7;
  opt.atol = 1e-12;
  const TransientResult r = integrate(p, c0, GetParam(), opt);
  const auto ref = expm_reference(p, c0, opt.t_end);
  EXPECT_LT(test::rel_l1(p, r.c, ref), 100 * opt.rtol) << GetParam();
  // And the answer did move: the check is not trivially c ≈ c0.
  EXPECT_GT(test::rel_l1(p, c0, ref), 1e-2);
  EXPECT_LE(r.mass_drift, 1e-12);
  EXPECT_LE(r.raw_mass_drift, 1e-12);  // on an ordinary problem, without the final projection
  EXPECT_GT(r.counters.steps, 0);
  // expm evaluates no A·c: it solves (z − A)x = c at its quadrature nodes
  EXPECT_GT(r.counters.rhs_evals + (GetParam() == "expm" ? r.counters.linear_solves : 0), 0);
  EXPECT_GT(r.wall_s, 0.0);
  EXPECT_EQ(r.method, GetParam());
}

// Long times reach the steady state of the steady solver.
TEST_P(EveryMethod, LongTimeReachesSteadyState) {
  const Problem p = chute(50);
  const auto c0 = bump(p);
  TransientOptions opt;
  opt.t_end = 20.0;  // slowest rate ≳ π²·min D ~ 1: e^{-20} of the transient remains at most
  opt.rtol = 1e-8;
  opt.atol = 1e-14;
  const TransientResult r = integrate(p, c0, GetParam(), opt);
  const SteadyResult s = solve_steady(p, c0);
  EXPECT_LT(test::rel_l1(p, r.c, s.c), 1e-6) << GetParam();
  EXPECT_LE(r.mass_drift, 1e-12);
  EXPECT_GE(r.min_c, 0.0);
  EXPECT_TRUE(test::all_finite(r.c));
}

// Positivity: what each method guarantees is c ≥ 0 after clip_negative; as
// integrated, negatives stay below the error tolerance, |c_min| ≤ 10·(atol + rtol·max c).
TEST_P(EveryMethod, PositivityAsIntegratedAndAfterClip) {
  // A step profile with a steep front: the hardest case for positivity.
  const Problem p = chute(60);
  std::vector<double> c0(60, 0.0);
  for (std::size_t i = 0; i < 10; ++i) c0[i] = 1.0;
  TransientOptions opt;
  opt.t_end = 0.3;
  opt.rtol = 1e-5;
  opt.atol = 1e-10;
  const TransientResult r = integrate(p, c0, GetParam(), opt);
  double cmax = 0;
  for (double x : r.c) cmax = std::max(cmax, x);
  EXPECT_GE(r.raw_min_c, -10 * (opt.atol + opt.rtol * cmax)) << GetParam();
  EXPECT_GE(r.min_c, 0.0);
  EXPECT_LE(r.clipped_mass, 10 * (opt.atol + opt.rtol));
  EXPECT_LE(r.mass_drift, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Solvers, EveryMethod, ::testing::ValuesIn(transient_methods()),
                         [](const auto& param_info) {
                           std::string s = param_info.param;
                           for (char& ch : s)
                             if (ch == '-') ch = '_';
                           return s;
                         });

TEST(Transient, ProgressIsThrottled) {
  const Problem p = chute(400);
  TransientOptions opt;
  opt.t_end = 5.0;
  opt.rtol = 1e-9;
  int calls = 0;
  opt.progress = [&](double t, double te) {
    ++calls;
    EXPECT_LE(t, te);
  };
  const TransientResult r = integrate(p, bump(p), "implicit", opt);
  EXPECT_GE(calls, 1);  // at least the final call
  EXPECT_LE(calls, 2 + static_cast<int>(10 * r.wall_s * 1.5));
}

TEST(Transient, ExplicitMethodRefusesStiffProblemQuickly) {
  const std::size_t n = 10000;
  const Problem p = make_problem(uniform_faces(n), [](double) { return 0.1; }, [](double) { return 1.0; });
  TransientOptions opt;
  opt.t_end = 100.0;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    integrate(p, std::vector<double>(n, 1.0), "dopri5", opt);
    FAIL() << "dopri5 did not refuse";
  } catch (const SolverError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dz^2/(2D)"), std::string::npos) << m;
    EXPECT_NE(m.find("\"implicit\""), std::string::npos) << m;
    EXPECT_NE(m.find("max_steps"), std::string::npos) << m;
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(waited, 0.5);
  // The IMEX method refuses on its advective CFL when that alone is hopeless.
  const Problem q = make_problem(uniform_faces(n), [](double) { return 1e4; }, [](double) { return 1e-9; });
  try {
    integrate(q, std::vector<double>(n, 1.0), "arkode-imex", opt);
    FAIL() << "arkode-imex did not refuse";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("CFL"), std::string::npos) << e.what();
  }
}

TEST(Transient, WallTimeLimitIsRespected) {
  const std::size_t n = 2000;
  const Problem p = make_problem(uniform_faces(n), [](double) { return 0.1; }, [](double) { return 1.0; });
  TransientOptions opt;
  opt.t_end = 1.0;
  opt.max_wall_s = 0.2;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(integrate(p, std::vector<double>(n, 1.0), "dopri5", opt), SolverError);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(waited, 0.6);
}

TEST(Transient, Rosenbrock4RefusesLargeGrids) {
  const std::size_t n = 3000;
  const Problem p = make_problem(uniform_faces(n), [](double) { return 0.1; }, [](double) { return 1.0; });
  try {
    integrate(p, std::vector<double>(n, 1.0), "rosenbrock4", TransientOptions{});
    FAIL();
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("rosenbrock4_max_cells"), std::string::npos) << e.what();
  }
}

TEST(Transient, CvodeConstraintsOption) {
  // With CVodeSetConstraints the result is non-negative as integrated.
  const Problem p = chute(60);
  std::vector<double> c0(60, 0.0);
  for (std::size_t i = 0; i < 10; ++i) c0[i] = 1.0;
  TransientOptions opt;
  opt.t_end = 0.3;
  opt.rtol = 1e-5;
  opt.atol = 1e-10;
  opt.cvode_constraints = true;
  const TransientResult r = integrate(p, c0, "cvode", opt);
  EXPECT_GE(r.raw_min_c, 0.0);
  EXPECT_TRUE(test::all_finite(r.c));
}

// D = w = 0 everywhere (a domain that is all plug): nothing moves, no NaN, for every back end.
TEST_P(EveryMethod, AllPlugDomainDoesNotMove) {
  Problem p = make_problem(uniform_faces(12), [](double) { return 0.0; }, [](double) { return 0.0; });
  std::vector<double> c0;
  for (std::size_t i = 0; i < 12; ++i) c0.push_back(0.5 + 0.1 * static_cast<double>(i));
  TransientOptions opt;
  opt.t_end = 3.0;
  const TransientResult r = integrate(p, c0, GetParam(), opt);
  for (std::size_t i = 0; i < 12; ++i) EXPECT_NEAR(r.c[i], c0[i], 1e-15 * c0[i]) << GetParam() << " " << i;
  EXPECT_LE(r.raw_mass_drift, 1e-15);
}

// max_steps is a hard limit for every back end, reported as a SolverError that names it.
TEST_P(EveryMethod, MaxStepsIsAHardLimit) {
  const Problem p = chute(30);
  TransientOptions opt;
  opt.t_end = 1.0;
  opt.max_steps = 5;
  if (GetParam() == "expm") {
    // expm reaches t_end in one contour sum here (no stepping): the limit holds,
    // and its refusal under max_steps is tested in test_expm.cpp.
    EXPECT_LE(integrate(p, bump(p), GetParam(), opt).counters.steps, opt.max_steps);
    return;
  }
  try {
    integrate(p, bump(p), GetParam(), opt);
    FAIL() << GetParam() << " finished in 5 steps";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(GetParam(), 0), 0u) << e.what();
  }
}
