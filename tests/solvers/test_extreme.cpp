// The stiff and extreme cases of issue 4 that concern the solvers. For each:
// no NaN, c ≥ 0, mass drift ≤ 1e-12, and the answer against an independent
// value (the steady solver, which is exact for these problems, or an analytic
// profile). A back end may instead refuse with a SolverError that names the
// limit it hit — never hang, never return garbage.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "helpers.hpp"
#include "segflux/solvers/steady.hpp"
#include "segflux/solvers/transient.hpp"

using namespace segflux::solvers;
using test::make_problem;
using test::uniform_faces;

namespace {

struct Outcome {
  bool refused = false;
  std::string message;
  TransientResult r;
};

Outcome run(const Problem& p, const std::vector<double>& c0, const std::string& m, double t_end,
            double rtol = 1e-8, double atol = 1e-14, double max_wall_s = 3.0) {
  TransientOptions opt;
  opt.t_end = t_end;
  opt.rtol = rtol;
  opt.atol = atol;
  opt.max_wall_s = max_wall_s;  // 3 s keeps the suite fast: slow explicit runs refuse (projected)
  Outcome o;
  try {
    o.r = integrate(p, c0, m, opt);
  } catch (const SolverError& e) {
    o.refused = true;
    o.message = e.what();
  }
  return o;
}

// The common checks; returns the error against the steady state.
double check_against_steady(const Problem& p, const std::vector<double>& c0, const Outcome& o,
                            const std::string& m) {
  EXPECT_TRUE(test::all_finite(o.r.c)) << m;
  EXPECT_GE(o.r.min_c, 0.0) << m;
  EXPECT_LE(o.r.mass_drift, 1e-12) << m;
  // As integrated (before the projection, transient.hpp): round-off ~ eps·(D/Δz²)·Δt.
  EXPECT_LE(o.r.raw_mass_drift, 1e-6) << m;
  const SteadyResult s = solve_steady(p, c0);
  return test::rel_l1(p, o.r.c, s.c);
}

void expect_refusal_names_limit(const Outcome& o, const std::string& m) {
  const bool named = o.message.find("dz^2/(2D)") != std::string::npos ||
                     o.message.find("CFL") != std::string::npos ||
                     o.message.find("rosenbrock4_max_cells") != std::string::npos;
  EXPECT_TRUE(named) << m << ": " << o.message;
  EXPECT_NE(o.message.find("\"implicit\""), std::string::npos) << m << ": " << o.message;
}

}  // namespace

// Pe per cell log-spaced from 1e-8 to 1e8 (w = 1, D_f = Δ/Pe_f), so the
// diffusive time scale spans from 1e-10 to 1e6 of the advective one.
TEST(Extreme, PecletPerCellFrom1e8To1e8) {
  const std::size_t n = 100;
  Problem p = make_problem(uniform_faces(n), [](double) { return 1.0; }, [](double) { return 1.0; });
  for (std::size_t f = 0; f + 1 < n; ++f) {
    const double pe = std::pow(10.0, -8.0 + 16.0 * f / (n - 2));
    p.D[f] = (1.0 / n) / pe;
  }
  const std::vector<double> c0(n, 1.0);
  for (const auto& m : transient_methods()) {
    const Outcome o = run(p, c0, m, 50.0);
    if (o.refused) {
      EXPECT_TRUE(m == "dopri5" || m == "arkode-imex") << m << ": " << o.message;  // explicit parts only
      expect_refusal_names_limit(o, m);
      continue;
    }
    EXPECT_LT(check_against_steady(p, c0, o, m), 1e-6) << m;
  }
}

// Pe across the domain 1e6 (1e3 per cell): the steady profile spans e^{1e6};
// the transient piles everything into the top cells, c ≥ 0, mass kept.
TEST(Extreme, PecletAcrossDomain1e6) {
  const std::size_t n = 1000;
  const double D = 1e-6, w = 1.0;  // Pe per cell = w Δ / D = 1e3
  Problem p = make_problem(uniform_faces(n), [&](double) { return w; }, [&](double) { return D; });
  const std::vector<double> c0(n, 1.0);
  const SteadyResult s = solve_steady(p, c0);
  ASSERT_TRUE(test::all_finite(s.log_c));
  EXPECT_NEAR(s.log_c[n - 1] - s.log_c[0], 1e6 * (1.0 - 1.0 / n), 1e-6);
  for (const std::string m : {"implicit", "cvode", "arkode-imex", "rosenbrock4", "dopri5"}) {
    const Outcome o = run(p, c0, m, 5.0, 1e-7, 1e-14);
    if (o.refused) {
      expect_refusal_names_limit(o, m);
      continue;
    }
    EXPECT_LT(check_against_steady(p, c0, o, m), 1e-5) << m;
  }
}

// Silo plug: D, w → 0 linearly towards a plug in the middle (γ̇ → 0
// smoothly), with w towards the walls, D = w = 0 on the plug faces.
TEST(Extreme, SiloPlugWithShearRateGoingToZero) {
  const std::size_t n = 80;
  auto s = [](double z) { return std::max(0.0, std::fabs(z - 0.5) - 0.1) / 0.4; };
  Problem p = make_problem(uniform_faces(n), [&](double z) { return (z < 0.5 ? -3.0 : 3.0) * s(z); },
                           [&](double z) { return 0.5 * s(z); });
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::sin(7 * z));
  const SteadyResult st = solve_steady(p, c0);
  ASSERT_EQ(st.regions, 2);
  ASSERT_GT(st.isolated_cells, 0);
  for (const auto& m : transient_methods()) {
    const Outcome o = run(p, c0, m, 30.0);
    if (o.refused) {
      expect_refusal_names_limit(o, m);
      continue;
    }
    EXPECT_LT(check_against_steady(p, c0, o, m), 1e-6) << m;
    // The plug cells do not move at all.
    for (std::size_t i = 0; i < n; ++i)
      if (i > 0 && i + 1 < n && p.D[i - 1] == 0 && p.D[i] == 0) {
        EXPECT_NEAR(o.r.c[i], c0[i], 1e-14 * c0[i]) << m << " plug cell " << i;
      }
  }
}

// A jump of D by 1e4 (and of w) in the middle: the steady state is
// piecewise exponential, ln c slope w/D on each side.
TEST(Extreme, JumpInCoefficients) {
  const std::size_t n = 64;
  Problem p = make_problem(uniform_faces(n), [](double z) { return z < 0.5 ? 0.5 : 5e-4; },
                           [](double z) { return z < 0.5 ? 1.0 : 1e-4; });
  const std::vector<double> c0(n, 1.0);
  const SteadyResult st = solve_steady(p, c0);
  const double h = 1.0 / n;
  EXPECT_NEAR(st.log_c[10] - st.log_c[9], 0.5 * h, 1e-14);
  EXPECT_NEAR(st.log_c[50] - st.log_c[49], 5.0 * h, 1e-13);
  for (const auto& m : transient_methods()) {
    const Outcome o = run(p, c0, m, 3e4);
    if (o.refused) {
      expect_refusal_names_limit(o, m);
      continue;
    }
    EXPECT_LT(check_against_steady(p, c0, o, m), 1e-6) << m;
  }
}

// N = 4: every method, long time.
TEST(Extreme, VeryCoarseGrid) {
  const Problem p = make_problem(uniform_faces(4), [](double) { return 3.0; }, [](double) { return 1.0; });
  const std::vector<double> c0{4.0, 0.0, 0.0, 0.0};
  for (const auto& m : transient_methods()) {
    const Outcome o = run(p, c0, m, 40.0);
    ASSERT_FALSE(o.refused) << m << ": " << o.message;
    EXPECT_LT(check_against_steady(p, c0, o, m), 1e-7) << m;
  }
}

// N = 1e5: the implicit back ends against each other at t = 0.02 (the
// profile has moved: checked below), rtol 1e-6, so the two independent
// answers must agree to 100·rtol; the explicit ones refuse, rosenbrock4 is dense.
TEST(Extreme, VeryFineGrid) {
  const std::size_t n = 100000;
  const Problem p = make_problem(uniform_faces(n), [](double z) { return 4.0 * std::sqrt(1.0 - z); },
                                 [](double z) { return std::sqrt(1.0 - z); });
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.8 * std::cos(6.0 * z));
  std::vector<std::vector<double>> answers;
  for (const std::string m : {"implicit", "cvode", "dopri5", "rosenbrock4", "arkode-imex"}) {
    const Outcome o = run(p, c0, m, 0.02, 1e-6, 1e-12, 30.0);
    if (o.refused) {
      EXPECT_TRUE(m != "implicit" && m != "cvode") << m << ": " << o.message;
      expect_refusal_names_limit(o, m);
      continue;
    }
    EXPECT_TRUE(test::all_finite(o.r.c)) << m;
    EXPECT_GE(o.r.min_c, 0.0) << m;
    EXPECT_LE(o.r.mass_drift, 1e-12) << m;
    EXPECT_LE(o.r.raw_mass_drift, 1e-6) << m;
    answers.push_back(o.r.c);
  }
  ASSERT_GE(answers.size(), 2u);
  EXPECT_LT(test::rel_l1(p, answers[0], answers[1]), 100 * 1e-6);
  EXPECT_GT(test::rel_l1(p, answers[0], c0), 1e-2);
}

// t → ∞: a very long t_end costs only a few more steps and lands on the
// steady state. The methods with an explicit part cannot get there and must
// refuse, naming their limit.
TEST(Extreme, InfiniteTimeReachesSteadyState) {
  const Problem p = make_problem(uniform_faces(100), [](double z) { return 4.0 * std::sqrt(1.0 - z); },
                                 [](double z) { return std::sqrt(1.0 - z); });
  std::vector<double> c0(100, 1.0);
  for (const auto& m : transient_methods()) {
    const Outcome o = run(p, c0, m, 1e8, 1e-8, 1e-14);
    if (m == "dopri5" || m == "arkode-imex") {
      ASSERT_TRUE(o.refused) << m;
      expect_refusal_names_limit(o, m);
      continue;
    }
    ASSERT_FALSE(o.refused) << m << ": " << o.message;
    EXPECT_TRUE(test::all_finite(o.r.c)) << m;
    EXPECT_GE(o.r.min_c, 0.0) << m;
    EXPECT_LE(o.r.mass_drift, 1e-12) << m;
    // Steps of ~1e7 s make I − γhA nearly singular: the raw round-off drift
    // is ~eps·h·ρ(A) (2e-16 · 1e7 · 4e4 ≈ 1e-4) before the projection.
    EXPECT_LE(o.r.raw_mass_drift, 1e-4) << m;
    const SteadyResult s = solve_steady(p, c0);
    EXPECT_LT(test::rel_l1(p, o.r.c, s.c), 1e-8) << m;
    EXPECT_LT(o.r.counters.steps, 100000) << m;
  }
}
