// Seed ensembles, one point per trapped intruder, balance gradients with the local
// solid fraction and the R = 1 check, on synthetic runs built in memory (no files).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "segflux/calibrate/calibrate.hpp"

using namespace segflux::calibrate;
namespace dem = segflux::dem;
namespace laws = segflux::laws;

namespace {
constexpr double kD = 1.5e-3, kRho = 2500, kG = 7.5, kPhi = 0.8;
double area(double R) { return std::numbers::pi * std::pow(R * kD, 2) / 4; }

struct Intruder {
  double mu, F;        // F (or G) the point should give
  double rel_err = 0.02;  // in-run error of F_seg, relative
  double phi_local = NAN;
};

// A segregation run with vertical (theta 0) or horizontal (theta 90) gravity whose
// measured gradients are ρφg: F_seg = −A F ∂P/∂z (vertical), −A G ∂|τ|/∂z (horizontal).
RunRecord seg_run(const std::string& name, int seed, int theta, double R, const std::vector<Intruder>& in,
                  double P0 = 1000) {
  RunRecord r;
  r.name = name, r.dir = name, r.ratio = R, r.d = kD, r.rho = kRho;
  r.gx = theta == 90 ? kG : 0.0, r.gz = theta == 0 ? -kG : 0.0;
  dem::SegregationSummary s;
  s.phi = kPhi, s.phi_err = 0.002;
  for (const auto& i : in) {
    dem::IntruderMeasure m;
    m.mu = i.mu, m.mu_err = 0.002, m.I = 0.05, m.I_err = 0.001, m.z_mean_over_h = 0.5;
    m.dPdz = kRho * kPhi * r.gz, m.dPdz_err = 0;
    m.dtaudz = kRho * kPhi * r.gx, m.dtaudz_err = 0;
    const double grad = theta == 0 ? m.dPdz : m.dtaudz;
    m.F_seg_spring = -area(R) * i.F * grad;
    m.F_seg_spring_err = i.rel_err * std::fabs(m.F_seg_spring);
    m.phi_local = i.phi_local, m.phi_local_err = 0.001;
    s.intruders.push_back(m);
  }
  const auto& f = s.intruders.front();
  s.mu = f.mu, s.mu_err = f.mu_err, s.I = f.I, s.I_err = f.I_err, s.z_mean_over_h = f.z_mean_over_h;
  s.F_seg_spring = f.F_seg_spring, s.F_seg_spring_err = f.F_seg_spring_err;
  s.dPdz = f.dPdz, s.dtaudz = f.dtaudz, s.dPdz_err = s.dtaudz_err = 0;
  s.config = toml::table{{"seed", seed},
                         {"threads", 1},
                         {"cell", toml::table{{"P0", P0}, {"gravity", toml::array{r.gx, r.gz}}}},
                         {"intruder", toml::table{{"diameter_d", R}}}};
  r.summary = s;
  return r;
}
double F4(double mu) { return 2.4 + 0.73 * std::exp(-(mu - 0.28) / 0.051); }
}  // namespace

TEST(Ensemble, StatsByHand) {
  // group a: 1, 3 (σ 1): mean 2, χ² 2, 1 dof; group b: 2, 2, 5: mean 3, χ² 6, 2 dof; c: alone, ignored
  const EnsembleStats s = ensemble_stats({{"a", 1, 1}, {"a", 3, 1}, {"b", 2, 1}, {"b", 2, 1}, {"b", 5, 1}, {"c", 9, 1}});
  EXPECT_EQ(s.groups, 2);
  EXPECT_EQ(s.members, 5);
  EXPECT_EQ(s.dof, 3);
  EXPECT_NEAR(s.chi2, 8.0, 1e-12);
  EXPECT_NEAR(s.r, std::sqrt(8.0 / 3.0), 1e-12);
  EXPECT_NEAR(s.r_err, std::sqrt(8.0 / 3.0) / std::sqrt(6.0), 1e-12);
  // scatter below the errors: never deflated
  const EnsembleStats t = ensemble_stats({{"a", 1, 10}, {"a", 1.1, 10}});
  EXPECT_DOUBLE_EQ(t.r, 1.0);
  EXPECT_EQ(ensemble_stats({{"a", 1, 1}}).dof, 0);
}

TEST(Ensemble, GroupMeanTakesTheLargerError) {
  const GroupMean g = group_mean({1, 3}, {1, 1});
  EXPECT_NEAR(g.mean, 2.0, 1e-12);
  EXPECT_NEAR(g.err_internal, 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(g.err_external, 1.0, 1e-12);  // √(Σw(y−ȳ)²/((n−1)Σw)) = √(2/2)
  EXPECT_NEAR(g.err, 1.0, 1e-12);
  const GroupMean h = group_mean({1, 1.01}, {1, 1});
  EXPECT_NEAR(h.err, 1 / std::sqrt(2.0), 1e-12);  // internal wins
}

TEST(Ensemble, KeyIgnoresSeedAndThreadsOnly) {
  const toml::table a{{"seed", 1}, {"threads", 2}, {"cell", toml::table{{"P0", 1000}}}};
  const toml::table b{{"seed", 7}, {"threads", 1}, {"cell", toml::table{{"P0", 1000}}}};
  const toml::table c{{"seed", 1}, {"threads", 2}, {"cell", toml::table{{"P0", 1900}}}};
  EXPECT_EQ(ensemble_key(a, 0), ensemble_key(b, 0));
  EXPECT_NE(ensemble_key(a, 0), ensemble_key(c, 0));
  EXPECT_NE(ensemble_key(a, 0), ensemble_key(a, 1));
}

// Two seeds of one run with two trapped intruders each: 4 points, 2 groups. Intruder 0
// scatters (2.5, 2.7 with σ = 0.05: χ² = 8), intruder 1 agrees (χ² = 0): r = √(8/2) = 2.
// Horizontal gravity has no seed group: it gets the largest measured r, flagged.
TEST(Ensemble, InflatesErrorsPerKindAndTreatsIntrudersAsPoints) {
  std::vector<RunRecord> runs;
  const double e = 0.05 / 2.5;  // relative error giving σ_F = 0.05 at F = 2.5
  runs.push_back(seg_run("a", 1, 0, 4, {{0.35, 2.5, e}, {0.40, 3.0, 0.05 / 3.0}}));
  runs.push_back(seg_run("b", 2, 0, 4, {{0.35, 2.7, 0.05 / 2.7}, {0.40, 3.0, 0.05 / 3.0}}));
  runs.push_back(seg_run("h", 1, 90, 4, {{0.35, -3.0, 0.02}}));
  FitOptions fo;
  const CalibrationResult res = calibrate_runs(runs, fo);
  ASSERT_EQ(res.points.size(), 5u);
  const EnsembleReport& v = res.ensemble.at("vertical");
  EXPECT_EQ(v.scaled.groups, 2);
  EXPECT_EQ(v.scaled.dof, 2);
  EXPECT_NEAR(v.scaled.chi2, 8.0, 1e-9);
  EXPECT_NEAR(v.r, 2.0, 1e-9);
  EXPECT_EQ(v.source, "measured");
  const EnsembleReport& h = res.ensemble.at("horizontal");
  EXPECT_NEAR(h.r, 2.0, 1e-9);
  EXPECT_NE(h.source.find("largest measured"), std::string::npos);
  bool flagged = false;
  for (const auto& n : res.notes) flagged |= n.find("horizontal gravity: no seed group") != std::string::npos;
  EXPECT_TRUE(flagged);
  for (const auto& p : res.points) {
    EXPECT_GE(p.intruder, 0);
    EXPECT_NEAR(p.scaled_err, 2.0 * p.scaled_err_run, 1e-12 * p.scaled_err);
    EXPECT_NEAR(p.F_seg_err, 2.0 * p.F_seg_err_run, 1e-12 * p.F_seg_err);
  }
  EXPECT_NEAR(res.points[0].scaled_err_run, 0.05, 1e-9);
  EXPECT_NEAR(res.points[1].mu, 0.40, 1e-12);  // the second intruder's own μ
  // the binned node of [0.34, 0.36) holds both seeds of intruder 0: mean with max(internal, external)
  bool node = false;
  for (const auto& n : res.nodes)
    if (n.table == "F" && n.x_lo < 0.35 && n.x_hi > 0.35) {
      node = true;
      EXPECT_EQ(n.count, 2);
      EXPECT_NEAR(n.value, 2.6, 1e-9);
      // σ = 2 × 0.05: internal 0.1/√2 < external √(Σw(y−ȳ)²/((n−1)Σw)) = 0.1
      EXPECT_NEAR(n.err, 0.1, 1e-9);
    }
  EXPECT_TRUE(node);
  // 4 F points at R = 4: the line only (> 2 + 1 points); 1 G point: no form, no G table, said so
  ASSERT_TRUE(res.laws.F);
  ASSERT_EQ(res.laws.fits.size(), 1u);
  EXPECT_EQ(res.laws.fits[0].form, laws::SmoothForm::linear);
  EXPECT_EQ(res.laws.fits[0].points, 4);
  EXPECT_FALSE(res.laws.G);
  EXPECT_NE(res.laws.provisional_parts.find("G absent (no size ratio has enough points"), std::string::npos)
      << res.laws.provisional_parts;
}

TEST(Ensemble, BalanceGradientsUseTheLocalSolidFraction) {
  std::vector<RunRecord> runs{seg_run("a", 1, 0, 4, {{0.35, 2.5, 0.02, 0.75}, {0.40, 3.0, 0.02}})};
  FitOptions fo;
  fo.gradients = Gradients::balance;
  const CalibrationResult res = calibrate_runs(runs, fo);
  ASSERT_EQ(res.points.size(), 2u);
  EXPECT_EQ(res.points[0].phi_used, "local");
  EXPECT_NEAR(res.points[0].grad, kRho * 0.75 * -kG, 1e-9);
  EXPECT_NEAR(res.points[0].scaled, 2.5 * kPhi / 0.75, 1e-9);  // F_seg was made with φ = 0.8
  EXPECT_EQ(res.points[1].phi_used, "bulk");
  EXPECT_NEAR(res.points[1].grad, kRho * kPhi * -kG, 1e-9);
}

// Six points along F4 at R = 4 (fitted) and one R = 1 point exactly at 1/φ(μ) (checked,
// not fitted); with ratio_interpolation = log the table gains the exact R = 1 row.
TEST(Ensemble, UnitRatioIsACheckAndAnExactRow) {
  std::vector<RunRecord> runs;
  int k = 0;
  for (double mu : {0.30, 0.32, 0.34, 0.36, 0.38, 0.40})
    runs.push_back(seg_run("f" + std::to_string(k), 1, 0, 4, {{mu, F4(mu), 0.02}}, 500 + 100 * k)), ++k;
  const laws::Rheology rh = laws::paper_law_set().rheology;  // no rheology runs: the built-in one
  const double mu1 = 0.33;
  runs.push_back(seg_run("unit", 1, 0, 1, {{mu1, 1 / rh.phi_of_mu(mu1) + 0.05, 0.02}}));
  FitOptions fo;
  fo.ratio_interpolation = laws::RatioInterpolation::log;
  const CalibrationResult res = calibrate_runs(runs, fo);
  ASSERT_EQ(res.unit_ratio.size(), 1u);
  const UnitRatioCheck& c = res.unit_ratio[0];
  EXPECT_NEAR(c.measured - c.expected, 0.05, 1e-9);
  EXPECT_NEAR(c.pull, 0.05 / std::hypot(c.err, c.expected_err), 1e-9);
  for (const auto& f : res.laws.fits) EXPECT_DOUBLE_EQ(f.ratio, 4.0);  // R = 1 is not fitted
  ASSERT_TRUE(res.laws.F);
  const laws::Table& F = *res.laws.F;
  ASSERT_EQ(F.ratios().size(), 2u);
  EXPECT_DOUBLE_EQ(F.ratios()[0], 1.0);
  const std::size_t nx = F.x().size();
  for (std::size_t i = 0; i < nx; ++i) {
    EXPECT_NEAR(F.values()[i], 1 / rh.phi_of_mu(F.x()[i]), 1e-12);
    EXPECT_EQ(F.counts()[i], 0);
    EXPECT_NEAR(F.values()[nx + i], F4(F.x()[i]), 1e-6);  // the chosen fit of exact data
  }
  EXPECT_NEAR(F.x_min(), 0.30, 1e-12);
  EXPECT_NEAR(F.x_max(), 0.40, 1e-12);
  EXPECT_TRUE(res.laws.exact_unit_ratio);
}

TEST(UnitRatioF, DeltaMethodByHand) {
  laws::Rheology r;  // linear: φ(μ) = φ_c − a_φ (μ − μ_c)/b
  r.mu_c = 0.28, r.b = 1.1, r.phi_c = 0.82, r.a_phi = 0.31;
  r.mu_c_err = 0.01, r.b_err = 0.1, r.phi_c_err = 0.002, r.a_phi_err = 0.03;
  const double mu = 0.4, u = mu - r.mu_c, phi = r.phi_c - r.a_phi * u / r.b;
  const double g[4] = {r.a_phi / r.b, r.a_phi * u / (r.b * r.b), 1.0, -u / r.b};  // ∂φ/∂(μ_c, b, φ_c, a_φ)
  const double s[4] = {r.mu_c_err, r.b_err, r.phi_c_err, r.a_phi_err};
  double var = 0;
  for (int k = 0; k < 4; ++k) var += std::pow(g[k] * s[k] / (phi * phi), 2);
  const ScaledForce F = unit_ratio_F(r, mu);  // empty covariance: independent errors
  EXPECT_NEAR(F.value, 1 / phi, 1e-12);
  EXPECT_NEAR(F.err, std::sqrt(var), 1e-6 * std::sqrt(var));
  // with a covariance: a correlation between φ_c and a_φ enters as 2 g_φc g_aφ cov
  r.covariance.assign(36, 0.0);
  const int at[4] = {0, 1, 4, 5};
  for (int k = 0; k < 4; ++k) r.covariance[7 * at[k]] = s[k] * s[k];
  const double cov = -0.5 * s[2] * s[3];
  r.covariance[6 * 4 + 5] = r.covariance[6 * 5 + 4] = cov;
  const double var2 = var + 2 * g[2] * g[3] * cov / std::pow(phi, 4);
  EXPECT_NEAR(unit_ratio_F(r, mu).err, std::sqrt(var2), 1e-6 * std::sqrt(var2));
}

// A point in a plug (μ < μ_c) is no repeat of a flowing state: two seeds of it that
// disagree wildly against their tiny in-run errors must not inflate the kind's errors.
TEST(Ensemble, PlugPointsStayOutOfTheEnsemble) {
  std::vector<RunRecord> runs;
  runs.push_back(seg_run("a", 1, 0, 4, {{0.35, 2.5, 0.05 / 2.5}}));
  runs.push_back(seg_run("b", 2, 0, 4, {{0.35, 2.7, 0.05 / 2.7}}));
  // the same pair in a plug (μ = 0.20 < μ_c = 0.28 of the fallback): 1.0 against 3.0, ±0.02
  runs.push_back(seg_run("p", 1, 0, 4, {{0.20, 1.0, 0.02}}, 2000));
  runs.push_back(seg_run("q", 2, 0, 4, {{0.20, 3.0, 0.02 / 3.0}}, 2000));
  FitOptions fo;
  const CalibrationResult res = calibrate_runs(runs, fo);
  const EnsembleReport& v = res.ensemble.at("vertical");
  EXPECT_EQ(v.scaled.groups, 1);
  EXPECT_NEAR(v.scaled.chi2, 8.0, 1e-9);  // ((2.5 − 2.6)² + (2.7 − 2.6)²) / 0.05²
  EXPECT_NEAR(v.r, std::sqrt(8.0), 1e-9);  // one group, one dof
}
