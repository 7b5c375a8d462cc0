// Physics validation of the DEM experiments (Guillard, Forterre & Pouliquen
// 2016, §2–3). Built twice: the smoke version (label validation, small cells and
// short runs, < 60 s in total) and the full version (labels validation;slow,
// SEGFLUX_DEM_FULL = 1: the paper's 40 d cell and long runs).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "segflux/dem/experiment.hpp"
#include "segflux/dem/profiles.hpp"
#include "segflux/dem/stats.hpp"

#ifndef SEGFLUX_DEM_FULL
#define SEGFLUX_DEM_FULL 0
#endif

using namespace segflux::dem;
namespace fs = std::filesystem;

namespace {
constexpr bool kFull = SEGFLUX_DEM_FULL != 0;

RunResult run(const std::string& name, const std::string& text) {
  const ExperimentConfig cfg = parse_experiment(text, name + ".toml");
  RunOptions o;
  o.out_dir = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "dem" / (std::string(kFull ? "full_" : "smoke_") + name);
  fs::remove_all(o.out_dir);
  o.progress = kFull;
  const RunResult r = run_experiment(cfg, text, o);
  std::printf("[%s] %ld particles, %.0f steps, %.1f s wall, strain %.1f\n", name.c_str(),
              static_cast<long>(r.values.at("particles")), r.values.at("steps"), r.values.at("wall_s"),
              r.values.at("strain"));
  return r;
}

std::string cell(double width, long particles, double P0, double V, double gx, double gz) {
  return "[cell]\nwidth_d = " + std::to_string(width) + "\nparticles = " + std::to_string(particles) +
         "\nP0 = " + std::to_string(P0) + "\nV = " + std::to_string(V) + "\ngravity = [" + std::to_string(gx) + ", " +
         std::to_string(gz) + "]\n";
}

// steady_min covers the spin-up of the velocity profile: ≈ 25 strains at I ≈ 0.06 in
// the 40 d cell (measured ≈ 200 at I = 0.17, ∝ I² (h/d)²), a few in the 20 d cell.
std::string run_table(double steady_min, double steady_max, double measure) {
  return "[run]\nsteady_min = " + std::to_string(steady_min) + "\nsteady_max = " +
         std::to_string(steady_max) + "\nmeasure_strain = " + std::to_string(measure) + "\nsample_strain = 0.02\n";
}
}  // namespace

TEST(DemValidation, PlaneShearAtZeroGravityHasLinearVelocityAndUniformStress) {
  const std::string text = "experiment = \"rheology\"\nseed = 3\n" +
                           (kFull ? cell(40, 1700, 1600, 2.5, 0, 0) + run_table(30, 60, 30)
                                  : cell(20, 420, 1600, 1.25, 0, 0) + run_table(3, 6, 6));
  const RunResult r = run("shear_g0", text);
  const fs::path h5 = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "dem" / (std::string(kFull ? "full_" : "smoke_") + "shear_g0");
  ASSERT_TRUE(fs::exists(h5 / "run.h5"));
  // the momentum balance along z: the pressure inside equals the wall pressure
  EXPECT_NEAR(r.values.at("P_bulk"), r.values.at("P_wall"), 0.05 * r.values.at("P_wall"));
  // top and bottom walls carry the same shear stress (no body force)
  EXPECT_NEAR(r.values.at("mu_bulk"), r.values.at("mu_wall"), 0.1 * r.values.at("mu_wall"));
  EXPECT_GT(r.values.at("phi"), 0.74);
  EXPECT_LT(r.values.at("phi"), 0.84);
}

TEST(DemValidation, ProfilesOfPlaneShearAreLinearAndUniformInTheBulk) {
  // Same cell as above, read back from its profiles through the statistics module.
  const std::string text = "experiment = \"rheology\"\nseed = 4\n" +
                           (kFull ? cell(40, 1700, 1600, 2.5, 0, 0) + run_table(30, 60, 30)
                                  : cell(20, 420, 1600, 1.25, 0, 0) + run_table(3, 6, 6));
  const ExperimentConfig cfg = parse_experiment(text, "profiles.toml");
  RunOptions o;
  o.out_dir = fs::path(SEGFLUX_BINARY_DIR) / "tests" / "dem" / (std::string(kFull ? "full_" : "smoke_") + "profiles_g0");
  fs::remove_all(o.out_dir);
  o.progress = kFull;
  const RunResult r = run_experiment(cfg, text, o);
  const double d = cfg.cell.d, V = cfg.V;
  const double gdot = r.values.at("gamma_dot"), gdot_err = r.values.at("gamma_dot_err");
  // linear velocity profile in the bulk: the fitted shear rate is well determined
  // (10 %) and not far from the global one V/h (walls slip a little)
  EXPECT_LT(gdot_err, 0.1 * gdot);
  EXPECT_GT(gdot, 0.6 * V / r.values.at("gap"));
  EXPECT_LT(gdot, 1.1 * V / r.values.at("gap"));
  (void)d;
}

TEST(DemValidation, SegregationForceVanishesWithoutGravity) {
  // The trap is stiff (k/k_n = 1e-3, inside fig. 1c's k-independent range) so that it
  // relaxes in about a strain (≈ C_d μ P / k). The force on the intruder still wanders
  // on longer times (the two halves of one run differ by several of its own standard
  // errors), so the error of the mean comes from independent seeds: the ensemble's
  // standard error s/√n, not the runs' own error bars.
  const int n = kFull ? 3 : 6;
  std::vector<double> fs_, fc;
  for (int seed = 1; seed <= n; ++seed) {
    const std::string text = "experiment = \"segregation\"\nseed = " + std::to_string(seed) + "\n" +
                             (kFull ? cell(40, 1700, 1600, 2.5, 0, 0) + run_table(30, 60, 100)
                                    : cell(20, 420, 1600, 1.25, 0, 0) + run_table(3, 6, 12)) +
                             "[intruder]\ndiameter_d = " + (kFull ? "4" : "3") + "\nz0 = 0.5\nk = 810\n";
    const RunResult r = run("segregation_g0_seed" + std::to_string(seed), text);
    fs_.push_back(r.values.at("F_seg_spring"));
    fc.push_back(r.values.at("F_seg_contact"));
    std::printf("seed %d: F_seg_spring = %.4g ± %.2g N, F_seg_contact = %.4g ± %.2g N (own errors)\n", seed, fs_.back(),
                r.values.at("F_seg_spring_err"), fc.back(), r.values.at("F_seg_contact_err"));
  }
  auto mean_se = [](const std::vector<double>& v) {
    double m = 0, s2 = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    for (double x : v) s2 += (x - m) * (x - m) / static_cast<double>(v.size() - 1);
    return std::pair{m, std::sqrt(s2 / static_cast<double>(v.size()))};
  };
  const auto [ms, ss] = mean_se(fs_);
  const auto [mc, sc] = mean_se(fc);
  std::printf("ensemble of %d seeds: F_seg_spring = %.4g ± %.2g N, F_seg_contact = %.4g ± %.2g N\n", n, ms, ss, mc, sc);
  ASSERT_TRUE(std::isfinite(ss) && ss > 0);
  EXPECT_LT(std::fabs(ms), 2 * ss);
  EXPECT_LT(std::fabs(mc), 2 * sc);
}

#if SEGFLUX_DEM_FULL
namespace {
// The paper's fig. 1c point: P0 = 1900 Pa, g = 7.5 m/s² down, d_c = 4 d. V = 4 m/s puts
// μ ≈ 0.4 at the intruder. The trap centre is placed so that, if F_seg = 2 m_c g (the
// paper), the intruder's equilibrium k (z̄ − z0) = F_seg − m_c g sits at 0.76 h:
// z0/h = 0.76 − m_c g / (k h), h ≈ 43 d. The trap relaxes over ≈ C_d μ P / k ≈ 4·850/k
// strains (measured: intruder_tau_int_strain = 2.4 at k = 810 N/m), so the steady phase
// lasts ≥ 3 and the measurement ≥ 12 relaxation times; and ≥ 60 strains, the spin-up of
// the velocity profile at I ≈ 0.08.
std::string fig1c(double k, int seed, double steady, double measure) {
  const double weight = 2500 * 3.14159265 * 36e-6 / 4 * 7.5, h = 43 * 1.5e-3;
  const double z0 = 0.76 - weight / (k * h);
  return "experiment = \"segregation\"\nseed = " + std::to_string(seed) + "\n" + cell(40, 1700, 1900, 4.0, 0, -7.5) +
         "[run]\nsteady_min = " + std::to_string(steady) + "\nsteady_max = " + std::to_string(steady + 40) +
         "\nmeasure_strain = " + std::to_string(measure) + "\nsample_strain = 0.02\n" +
         "[intruder]\ndiameter_d = 4\nz0 = " + std::to_string(z0) + "\nk = " + std::to_string(k) + "\n";
}
}  // namespace

TEST(DemValidation, Fig1cPointGivesAboutTwiceTheWeightByBothEstimators) {
  const RunResult r = run("fig1c", fig1c(70, 1, 150, 600));  // the paper's k = 70 N/m
  const double W = r.values.at("weight");
  const double fs_ = r.values.at("F_seg_spring"), es = r.values.at("F_seg_spring_err");
  const double fc = r.values.at("F_seg_contact"), ec = r.values.at("F_seg_contact_err");
  std::printf("fig1c: F_spring/W = %.3f ± %.3f, F_contact/W = %.3f ± %.3f, mu = %.3f, z/h = %.3f, tau_int(z) = %.3g\n",
              fs_ / W, es / W, fc / W, ec / W, r.values.at("mu"), r.values.at("z_mean_over_h"),
              r.values.at("intruder_tau_int_strain"));
  EXPECT_GT(fs_ / W, 1.5);
  EXPECT_LT(fs_ / W, 2.5);
  EXPECT_LT(std::fabs(fs_ - fc), 2 * std::hypot(es, ec));
  EXPECT_TRUE(r.flags.at("intruder_settled"));
}

// Trap stiffness, k/k_n = 1e-3 … 1e-5 (the paper's fig. 1c range), at the fig. 1c
// parameters (P0 = 1900 Pa, g = 7.5 m/s² down, d_c = 4 d, V = 4 m/s) with the intruder
// at mid-gap (μ ≈ 0.36 there): a soft trap lets the intruder wander by several d and
// settle where its own F_seg puts it, and near a plate (z/h = 0.76 is 10 d below the top
// one) F_seg also changes with height, which would mix height with k. Every trap centre
// is placed for an expected F_seg of 1.06 N, so each intruder settles near 0.5 h if its
// force is that: the weighted mean of this suite's first run at 1e-3, 1e-4, 3e-5
// (1.149 ± 0.12, 0.925 ± 0.080, 1.088 ± 0.049 N, z/h = 0.45–0.50). That run placed the
// traps for 1.15 N (seed 5 at k = 70 and 810 N/m); 9 % too much for k = 8.1 N/m, whose
// intruder then settled 8 d low, at z/h = 0.295 (1.049 N, μ = 0.33): a soft trap needs
// its expected force to within k·(the height tolerated), 0.05 N at 1e-5. The intruder
// starts at 0.5 h (intruder.start), which saves the soft trap's transient of
// ≈ C_d μ P / k strains (≈ 450 at 1e-5). Each stiffness is one ctest case (the longest
// ≈ 1 h on a core) writing its summary; SegregationForceDoesNotDependOnTrapStiffness
// compares them (its ctest fixture runs them first).
namespace {
struct StiffnessCase {
  double ratio, steady, measure;
};
constexpr double kKn = 8.1e5, kFguess = 1.06;

fs::path stiffness_dir(double ratio) {
  char b[32];
  std::snprintf(b, sizeof b, "full_trap_k%.0e", ratio);
  return fs::path(SEGFLUX_BINARY_DIR) / "tests" / "dem" / b;
}

void run_stiffness(const StiffnessCase& k) {
  const double kk = k.ratio * kKn, weight = 2500 * 3.14159265 * 36e-6 / 4 * 7.5, h = 43 * 1.5e-3;
  const double z0 = 0.5 - (kFguess - weight) / (kk * h);
  const std::string text = "experiment = \"segregation\"\nseed = 2\n" + cell(40, 1700, 1900, 4.0, 0, -7.5) +
                           "[run]\nsteady_min = " + std::to_string(k.steady) + "\nsteady_max = " +
                           std::to_string(k.steady + 40) + "\nmeasure_strain = " + std::to_string(k.measure) +
                           "\nsample_strain = 0.02\n[intruder]\ndiameter_d = 4\nz0 = " + std::to_string(z0) +
                           "\nstart = 0.5\nk = " + std::to_string(kk) + "\n";
  const fs::path dir = stiffness_dir(k.ratio);
  const std::string name = dir.filename().string().substr(5);  // run() adds "full_"
  const RunResult r = run(name, text);
  std::printf("k/kn = %g: F_seg = %.4g ± %.2g N (contact %.4g ± %.2g; errors reliable: %d), halves differ by "
              "%.3g ± %.2g N, z/h = %.3f, mu = %.3f, tau_int(z) = %.3g strains\n",
              k.ratio, r.values.at("F_seg_spring"), r.values.at("F_seg_spring_err"), r.values.at("F_seg_contact"),
              r.values.at("F_seg_contact_err"), static_cast<int>(r.flags.at("F_seg_spring_err_reliable")),
              r.values.at("F_seg_halves_diff"), r.values.at("F_seg_halves_diff_err"), r.values.at("z_mean_over_h"),
              r.values.at("mu"), r.values.at("intruder_tau_int_strain"));
  EXPECT_TRUE(r.flags.at("intruder_settled")) << k.ratio;
  // the comparison is at mid-gap only if the intruder stayed there (≥ 13 d from the plates)
  EXPECT_GT(r.values.at("z_mean_over_h"), 0.3);
  EXPECT_LT(r.values.at("z_mean_over_h"), 0.7);
  EXPECT_LT(std::fabs(r.values.at("F_seg_spring") - r.values.at("F_seg_contact")),
            2 * std::hypot(r.values.at("F_seg_spring_err"), r.values.at("F_seg_contact_err")));
}
}  // namespace

// measurement ≥ 12 relaxation times (τ ≈ 4, 50, 150, 450 strains) and ≥ 600 strains
TEST(DemValidation, TrapStiffness1em3) { run_stiffness({1e-3, 100, 600}); }
TEST(DemValidation, TrapStiffness1em4) { run_stiffness({1e-4, 150, 1500}); }
TEST(DemValidation, TrapStiffness3em5) { run_stiffness({3e-5, 250, 2500}); }
TEST(DemValidation, TrapStiffness1em5) { run_stiffness({1e-5, 300, 6000}); }

TEST(DemValidation, SegregationForceDoesNotDependOnTrapStiffness) {
  std::vector<double> lk, f, e;
  for (double ratio : {1e-3, 1e-4, 3e-5, 1e-5}) {
    const fs::path file = stiffness_dir(ratio) / "summary.toml";
    ASSERT_TRUE(fs::exists(file)) << file << " (run the TrapStiffness cases first)";
    const toml::table t = toml::parse_file(file.string());
    lk.push_back(std::log10(ratio));
    f.push_back(t["F_seg_spring"].value_or(NAN));
    e.push_back(t["F_seg_spring_err"].value_or(NAN));
    std::printf("k/kn = %g: F_seg = %.4g ± %.2g N\n", ratio, f.back(), e.back());
  }
  // a constant: χ² of the weighted mean below its 99 % quantile for 3 degrees of freedom
  double sw = 0, swf = 0;
  for (std::size_t i = 0; i < f.size(); ++i) sw += 1 / (e[i] * e[i]), swf += f[i] / (e[i] * e[i]);
  const double fm = swf / sw;
  double chi2 = 0;
  for (std::size_t i = 0; i < f.size(); ++i) chi2 += (f[i] - fm) * (f[i] - fm) / (e[i] * e[i]);
  // and no trend: the slope of F against log10(k/k_n) is zero within 2 standard errors
  const LinearFit fit = weighted_linear_fit(lk, f, e);
  std::printf("weighted mean %.4g ± %.2g N, chi2 = %.2f (3 dof), slope %.3g ± %.2g N per decade of k\n", fm,
              1 / std::sqrt(sw), chi2, fit.slope, fit.slope_err);
  EXPECT_LT(chi2, 11.34);
  EXPECT_LT(std::fabs(fit.slope), 2 * fit.slope_err);
}
#endif
