// propagate_uncertainty: the Monte Carlo against the delta method on the default scene,
// against a closed form with one error source, its reproducibility (seed, threads), and
// failures counted.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "segflux/scenes/uncertainty.hpp"

using namespace segflux;

namespace {

// The built-in default scene of `segflux predict` (cli/predict.cpp): the paper's shear cell.
scenes::SceneSpec default_scene() {
  scenes::SceneSpec s;
  s.grain = {1.5e-3, 6.0e-3, 2500.0};
  s.params = scenes::PlaneShear{0.06, 1600.0, 2.5, 0.0, -7.5};
  s.cells = 200;
  return s;
}

// examples/scenes/chute.toml: 22°, h = 20 d, R = 4, 60 cells.
scenes::SceneSpec chute(double theta_deg) {
  scenes::SceneSpec s;
  s.grain = {1.5e-3, 6.0e-3, 2500.0};
  s.params = scenes::Chute{0.03, theta_deg, 9.81};
  s.cells = 60;
  return s;
}

std::vector<double> uniform(const scenes::SceneSpec& s) { return std::vector<double>(s.cells, 1.0); }

double Phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

// Φ⁻¹ by bisection (tests only).
double Phi_inv(double p) {
  double a = -10, b = 10;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (Phi(m) < p ? a : b) = m;
  }
  return 0.5 * (a + b);
}

}  // namespace

// The law with every error scaled by `f` (standard errors × f, covariances × f²).
laws::LawSet scaled_errors(laws::LawSet law, double f) {
  for (double& c : law.rheology.covariance) c *= f * f;
  for (double* e : {&law.rheology.mu_c_err, &law.rheology.b_err, &law.rheology.mu_2_err, &law.rheology.I_0_err,
                    &law.rheology.phi_c_err, &law.rheology.a_phi_err})
    *e *= f;
  for (auto& fit : law.fits)
    for (double& c : fit.covariance) c *= f * f;
  for (std::optional<laws::Table>* t : {&law.F, &law.G, &law.drag, &law.diffusivity}) {
    if (!*t) continue;
    std::vector<double> se = (*t)->stderrs();
    for (double& e : se) e *= f;
    *t = laws::Table((*t)->name(), (*t)->x_name(), (*t)->x(), (*t)->ratios(), (*t)->values(), se, (*t)->counts(),
                     (*t)->ratio_interpolation(), (*t)->ratio_independent());
  }
  return law;
}

// (i) The default scene. The delta method is the small-error limit of the Monte Carlo, so
// with the default law's errors scaled down to a tenth the two sds of ln(c_top/c_bottom)
// (and of z_cm) agree within the MC's own sampling error: the sd of a sample sd of n normal
// values is ≈ sd/√(2n) (2.2 % at n = 1000), 4 of them; the neglected second order is
// ~ (σ/value)² of the drag nodes (up to 0.59 in the default law, so ≈ 0.3 % at a tenth).
TEST(Uncertainty, MonteCarloAgreesWithDeltaOnDefaultScene) {
  const auto spec = default_scene();
  scenes::UncertaintyOptions o;
  o.samples = 1000;
  const laws::LawSet law = scaled_errors(laws::default_law_set(), 0.1);
  const auto u = scenes::propagate_uncertainty(spec, law, uniform(spec), o);
  ASSERT_EQ(u.sources.size(), 19u);  // the default law's 21 less G's 2: the cell has no d|tau|/dz
  EXPECT_EQ(u.ratio_name, "c_top_over_c_bottom");
  EXPECT_EQ(u.failed, 0) << u.first_failure;
  ASSERT_TRUE(u.delta_ok) << u.delta_failure;
  const int n = u.samples - u.failed;
  EXPECT_NEAR(u.log_ratio.sd, u.delta_log_ratio.sd, 4.0 * u.log_ratio.sd / std::sqrt(2.0 * n));
  EXPECT_NEAR(u.z_cm.sd, u.delta_z_cm.sd, 4.0 * u.z_cm.sd / std::sqrt(2.0 * n));
  // The MC median of a near-linear output is the base within its sampling error,
  // sd·√(π/2)/√n for the median of n normal values; 4 of them.
  EXPECT_NEAR(u.log_ratio.p50, u.delta_log_ratio.base, 4.0 * u.log_ratio.sd * std::sqrt(std::numbers::pi / 2 / n));
  EXPECT_TRUE(u.delta_log_ratio.agree) << u.delta_log_ratio.reason;
  EXPECT_DOUBLE_EQ(std::log(u.base_ratio), u.delta_log_ratio.base);  // the base is the unperturbed law's
  // the bands are ordered and the base ratio lies inside the 90 % band
  for (std::size_t i = 0; i < u.c_p05.size(); ++i) {
    EXPECT_LE(u.c_p05[i], u.c_p16[i]);
    EXPECT_LE(u.c_p16[i], u.c_p50[i]);
    EXPECT_LE(u.c_p50[i], u.c_p84[i]);
    EXPECT_LE(u.c_p84[i], u.c_p95[i]);
  }
  EXPECT_GT(u.base_ratio, u.ratio.p05);
  EXPECT_LT(u.base_ratio, u.ratio.p95);
  ASSERT_EQ(u.delta_log_ratio.dominant.size(), 5u);
  double share = 0;
  for (const auto& d : u.delta_log_ratio.dominant) share += d.share;
  EXPECT_LE(share, 1.0 + 1e-12);
  EXPECT_GT(u.sample_wall_s, 0.0);
  // The delta method is linear in the errors: a tenth of the errors, a tenth of its sd.
  const auto full = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), {2, 1, {}, 0});
  ASSERT_TRUE(full.delta_ok) << full.delta_failure;
  EXPECT_NEAR(u.delta_log_ratio.sd, 0.1 * full.delta_log_ratio.sd, 1e-3 * u.delta_log_ratio.sd);
}

// With the default law's own errors the drag nodes' log-normal errors (σ/C_d up to 0.59) make
// ln(c_top/c_bottom) visibly non-linear in ξ; the MC and the delta method still agree in the
// sense of DeltaOutput::agree (within 20 %), and the default scene's wall cells sit at the
// lower edge of the drag table's I range, so under out_of_range = "error" some samples fail
// (counted), none under "clamp".
TEST(Uncertainty, DefaultLawOnDefaultScene) {
  auto spec = default_scene();
  scenes::UncertaintyOptions o;
  o.samples = 300;
  // The cells at the plates sit at I ≈ 0.0068, the drag table's first node: a perturbed
  // rheology moves some just below it. Under out_of_range = error those samples are
  // re-evaluated clamped and counted; under clamp they are not counted. Same band either way.
  const auto u = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_EQ(u.failed, 0) << u.first_failure;
  EXPECT_GT(u.clamped, 0);
  EXPECT_NE(u.first_clamped.find("table drag: I = "), std::string::npos) << u.first_clamped;
  spec.policy = laws::OutOfRange::clamp;
  const auto c = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_EQ(c.failed, 0) << c.first_failure;
  EXPECT_EQ(c.clamped, 0);
  EXPECT_EQ(c.c_p50, u.c_p50);
  ASSERT_TRUE(c.delta_ok) << c.delta_failure;
  EXPECT_LT(std::abs(c.log_ratio.sd / c.delta_log_ratio.sd - 1.0), 0.2) << c.delta_log_ratio.reason;
  EXPECT_EQ(c.p_enriched, 1.0);  // the paper cell's large grains rise under every sampled law
}

// (ii) One error source, in closed form. A chute has μ = tanθ and so one I = I(tanθ) at
// every point; a drag table with a node at that I whose only error is there (log-normal,
// σ/C_d = s) gives C_d = C_d0 e^{sξ} everywhere, w ∝ 1/C_d, and the steady
// ln c_{i+1} − ln c_i = Pe_i (SG, exactly), so L = ln(c_top/c_bottom) = L₀ e^{−sξ}:
// for L₀ > 0 its q-quantile is L₀ e^{s z_q}, z_q = Φ⁻¹(q).
TEST(Uncertainty, OneLogNormalDragErrorInClosedForm) {
  const auto spec = chute(22.0);
  laws::LawSet law = laws::default_law_set();
  law.rheology.covariance.clear();
  law.rheology.mu_c_err = law.rheology.b_err = law.rheology.phi_c_err = law.rheology.a_phi_err = 0.0;
  law.fits.clear();
  auto no_errors = [](const laws::Table& t) {
    return laws::Table(t.name(), t.x_name(), t.x(), t.ratios(), t.values(),
                       std::vector<double>(t.values().size(), std::nan("")), t.counts(), t.ratio_interpolation(),
                       t.ratio_independent());
  };
  law.F = no_errors(*law.F);
  law.G = no_errors(*law.G);
  law.diffusivity = no_errors(*law.diffusivity);
  const double I_star = law.rheology.I_of_mu(std::tan(22.0 * std::numbers::pi / 180.0));
  const double C0 = 3.0, s = 0.3;
  law.drag = laws::Table("drag", "I", {0.5 * I_star, I_star, 2.0 * I_star}, {4.0}, {C0, C0, C0},
                         {std::nan(""), s * C0, std::nan("")}, {1, 1, 1}, laws::RatioInterpolation::none);
  scenes::UncertaintyOptions o;
  o.samples = 2000;
  const auto u = scenes::propagate_uncertainty(spec, law, uniform(spec), o);
  ASSERT_EQ(u.sources.size(), 1u);
  EXPECT_EQ(u.sources[0].part, "drag");
  EXPECT_EQ(u.failed, 0) << u.first_failure;
  const double L0 = std::log(u.base_ratio);
  ASSERT_GT(L0, 0.0);  // the default law's chute rises (examples/scenes/chute.toml)
  const int n = u.samples;
  const double qs[5] = {0.05, 0.16, 0.50, 0.84, 0.95};
  const double got[5] = {u.ratio.p05, u.ratio.p16, u.ratio.p50, u.ratio.p84, u.ratio.p95};
  for (int i = 0; i < 5; ++i) {
    // the empirical q-quantile lies at a probability within the binomial error √(q(1−q)/n)
    // of q; 4 of them, mapped through the exact quantile function
    const double dq = 4.0 * std::sqrt(qs[i] * (1 - qs[i]) / n);
    const double lo = std::exp(L0 * std::exp(s * Phi_inv(qs[i] - dq)));
    const double hi = std::exp(L0 * std::exp(s * Phi_inv(qs[i] + dq)));
    EXPECT_GE(got[i], lo) << "q = " << qs[i];
    EXPECT_LE(got[i], hi) << "q = " << qs[i];
  }
  EXPECT_EQ(u.p_enriched, 1.0);  // L > 0 for every ξ
  // the delta method: |dL/dξ| = L₀ s at ξ = 0; the central difference's error is
  // (h²/6)s² ≈ 1.5e-6 relative (h = 0.01)
  ASSERT_TRUE(u.delta_ok) << u.delta_failure;
  EXPECT_NEAR(u.delta_log_ratio.sd, L0 * s, 1e-5 * L0 * s);
  // and the MC sd of L: L₀ e^{s²/2} √(e^{s²} − 1) (log-normal), sampling error ≈ sd √((κ−1)/(4n))
  // with the log-normal's kurtosis κ (≈ 4.9 at s = 0.3); 4 of them
  const double es2 = std::exp(s * s);
  const double sd_exact = L0 * std::exp(s * s / 2) * std::sqrt(es2 - 1);
  const double kurt = es2 * es2 * es2 * es2 + 2 * es2 * es2 * es2 + 3 * es2 * es2 - 3;
  EXPECT_NEAR(u.log_ratio.sd, sd_exact, 4.0 * sd_exact * std::sqrt((kurt - 1) / (4.0 * n)));
}

// (iii) Same seed: the same band, bit for bit, on 1 or 2 threads; another seed: another band.
TEST(Uncertainty, ReproducibleForASeedIndependentlyOfThreads) {
  const auto spec = chute(22.0);
  scenes::UncertaintyOptions o;
  o.samples = 40;
  o.seed = 7;
  o.threads = 1;
  const auto a = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  o.threads = 2;
  const auto b = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_EQ(a.threads, 1);
  EXPECT_EQ(b.threads, 2);
  EXPECT_EQ(a.c_p05, b.c_p05);
  EXPECT_EQ(a.c_p16, b.c_p16);
  EXPECT_EQ(a.c_p50, b.c_p50);
  EXPECT_EQ(a.c_p84, b.c_p84);
  EXPECT_EQ(a.c_p95, b.c_p95);
  EXPECT_EQ(a.ratio.mean, b.ratio.mean);
  EXPECT_EQ(a.ratio.sd, b.ratio.sd);
  EXPECT_EQ(a.z_cm.p50, b.z_cm.p50);
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.delta_log_ratio.sd, b.delta_log_ratio.sd);
  o.seed = 8;
  const auto c = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_NE(a.ratio.mean, c.ratio.mean);
  EXPECT_NE(a.c_p50, c.c_p50);
}

// (iv) A chute one standard error of μ_c above μ_c: the samples whose μ_c exceeds tanθ have
// no steady flow; they are counted, the first kept with its message. The marginal of μ_c is
// normal with sd mu_c_err, so the failing fraction is 1 − Φ((tanθ − μ_c)/σ).
TEST(Uncertainty, FailuresCountedNearMuC) {
  const laws::LawSet& law = laws::default_law_set();
  const double sigma = std::sqrt(law.rheology.covariance[0]);
  const double tan_theta = law.rheology.mu_c + sigma;
  auto spec = chute(std::atan(tan_theta) * 180.0 / std::numbers::pi);
  spec.policy = laws::OutOfRange::clamp;  // I → 0 near μ_c leaves the drag's calibrated range
  scenes::UncertaintyOptions o;
  o.samples = 1000;
  const auto u = scenes::propagate_uncertainty(spec, law, uniform(spec), o);
  const double p = 1.0 - Phi(1.0);
  // binomial sampling error √(p(1−p)/n); 4 of them
  EXPECT_NEAR(static_cast<double>(u.failed) / u.samples, p, 4.0 * std::sqrt(p * (1 - p) / u.samples));
  ASSERT_GT(u.failed, 0);
  EXPECT_NE(u.first_failure.find("tan(theta)"), std::string::npos) << u.first_failure;
  EXPECT_NE(u.first_failure.find("mu_c"), std::string::npos) << u.first_failure;
  EXPECT_GE(u.first_failure_sample, 0);
  EXPECT_FALSE(u.delta_log_ratio.agree);  // a truncated MC is not the linearisation
  EXPECT_NE(u.delta_log_ratio.reason.find("samples failed"), std::string::npos);
}

TEST(Uncertainty, LawWithoutErrorsGivesNoBand) {
  const auto spec = chute(22.0);
  laws::LawSet law = laws::paper_law_set();  // with its estimated errors removed
  law.rheology.covariance.clear();
  law.rheology.mu_c_err = law.rheology.b_err = law.rheology.phi_c_err = law.rheology.a_phi_err = 0.0;
  law.fits.clear();
  for (std::optional<laws::Table>* slot : {&law.F, &law.G, &law.drag, &law.diffusivity}) {
    const laws::Table& t = **slot;
    *slot = laws::Table(t.name(), t.x_name(), t.x(), t.ratios(), t.values(),
                        std::vector<double>(t.values().size(), std::nan("")), t.counts(), t.ratio_interpolation(),
                        t.ratio_independent());
  }
  const auto u = scenes::propagate_uncertainty(spec, law, uniform(spec), {});
  EXPECT_TRUE(u.sources.empty());
  EXPECT_TRUE(u.c_p50.empty());
  EXPECT_GT(u.base_ratio, 0.0);
}

TEST(Uncertainty, VerticalChuteRatioIsWallOverCentre) {
  scenes::SceneSpec spec;
  spec.params = scenes::VerticalChute{};
  spec.cells = 60;
  spec.policy = laws::OutOfRange::clamp;
  scenes::UncertaintyOptions o;
  o.samples = 10;
  const auto u = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_EQ(u.ratio_name, "c_wall_over_c_centre");
  EXPECT_EQ(u.enriched_name, "p_enriched_walls");
  // z_cm = W/2 by symmetry under every law: a spread of round-off, not a disagreement
  EXPECT_NEAR(u.z_cm.p50, 0.03, 1e-12);
  EXPECT_TRUE(u.delta_z_cm.agree) << u.delta_z_cm.reason;
  EXPECT_NE(u.delta_z_cm.reason.find("round-off"), std::string::npos) << u.delta_z_cm.reason;
}

TEST(Uncertainty, BadInput) {
  const auto spec = chute(22.0);
  scenes::UncertaintyOptions o;
  o.samples = 1;
  EXPECT_THROW(scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o), std::invalid_argument);
  o.samples = 10;
  EXPECT_THROW(scenes::propagate_uncertainty(spec, laws::default_law_set(), std::vector<double>(3, 1.0), o),
               std::invalid_argument);
  o.transient = scenes::UncertaintyTransient{"euler", {}};
  EXPECT_THROW(scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o), std::invalid_argument);
}

TEST(Uncertainty, TransientBandIsOfTheTransient) {
  const auto spec = chute(22.0);
  scenes::UncertaintyOptions o;
  o.samples = 8;
  scenes::UncertaintyTransient t;
  t.method = "implicit";
  t.options.t_end = 1e-3;  // far from steady: the band stays near the uniform start
  o.transient = t;
  const auto u = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_NE(u.quantity.find("transient"), std::string::npos);
  EXPECT_EQ(u.failed, 0) << u.first_failure;
  EXPECT_EQ(u.delta_step, scenes::kDeltaStepTransient);
  o.transient.reset();
  const auto st = scenes::propagate_uncertainty(spec, laws::default_law_set(), uniform(spec), o);
  EXPECT_LT(std::abs(std::log(u.ratio.p50)), std::abs(std::log(st.ratio.p50)));
}
