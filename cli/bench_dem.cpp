// `segflux bench dem [-o DIR] [--quick]`: statistical error of the DEM
// measurements against their cost (issue 4, "Error against run time").
//
// Two DEM experiments run in-process through the dem library (one thread):
//   segregation  the paper's fig. 1c point (GFP 2016): P0 = 1900 Pa, g = −7.5 m/s² e_z,
//                d_c = 4 d, trap k = 810 N/m (k/k_n = 1e-3: relaxes in ≈ 4 strains, the
//                paper's 70 N/m in ≈ 50), V = 4 m/s (μ ≈ 0.42 at the intruder;
//                examples/dem/segregation_fig1c.toml is the same point with k = 70 N/m);
//   rheology     one g = 0 point of μ(I): the dense reference cell, P0 = 1600 Pa, V = 2.5 m/s.
// From each run's measurement time series (DIR/<name>/run.h5, /series), for
// growing prefixes of n = n_min·2^(j/2) samples, the mean and its standard
// error — the same estimator as the DEM summary, dem/stats.hpp conservative_mean:
// the larger of Flyvbjerg–Petersen blocking (Jonsson's plateau) and Sokal's τ_int — of
//   F_seg_spring   k (z_k − z0) − m_c g_z          (the DEM's F_seg_spring, dem/README.md)
//   F_seg_contact  Σ contact F_z on the intruder
//   mu             ⟨|τ_top|⟩/⟨P_top⟩, error of the mean of q_k = |τ_k| − μ P_k over ⟨P⟩
//                  (the ratio estimator of the DEM summary)
// The CPU time of a prefix is its share of the measurement:
//   cpu_s = prefix strain × (CPU of the run / steps) × (steps per strain = gap/(V Δt)),
// i.e. the cost of the steps that produced the prefix at the run's mean cost per
// step; the equilibration before the measurement (compaction, shear to steady
// state) is not included and is printed separately.
// Writes DIR/dem_error_vs_cost.csv (quantity, strain, cpu_s, mean, stderr,
// samples, blocks, reliable) and DIR/dem_error_vs_cost.png (log–log stderr vs
// cpu_s with the 1/√t line), drawn by bench/dem_cost/plot_dem_cost.py with
// /usr/bin/python3. Prints, per quantity, the final error, the fitted exponent
// of stderr ∝ cpu^p over the reliable prefixes (1/√t: p = −1/2) and the CPU
// time a 1 % error would need at that rate.
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <H5Cpp.h>

#include "commands.hpp"
#include "segflux/common/h5.hpp"
#include "segflux/common/output.hpp"
#include "segflux/dem/experiment.hpp"
#include "segflux/dem/stats.hpp"

namespace segflux::cli {

namespace {

namespace fs = std::filesystem;

struct BenchDemOptions {
  std::string out = "bench-dem";
  bool quick = false;
  bool no_plot = false;
  bool quiet = false;
  int threads = 1;
  std::string plot_script;
  std::string segregation_file, rheology_file;  // override the built-in experiments
};

// The experiments, as TOML text (stored with the outputs by the dem library).
// Full: the paper's cell (40 d wide, 1700 grains). Quick: a 12 d × ~13 d cell of
// 150 grains and a few strains — statistics only for checking the pipeline.
std::string segregation_text(bool quick) {
  std::ostringstream t;
  t << "# segflux bench dem: the fig. 1c point of GFP 2016" << (quick ? " (quick: tiny cell)" : "") << "\n"
    << "experiment = \"segregation\"\nseed = 1\n[cell]\n"
    << (quick ? "width_d = 12\nparticles = 150\n" : "width_d = 40\nparticles = 1700\n")
    << "P0 = 1900\nV = 4.0\ngravity = [0.0, -7.5]\n"
    << "[intruder]\ndiameter_d = 4\nmode = \"trap\"\nk = 810\nz0 = " << (quick ? "0.6" : "0.7") << "\n"
    << "[run]\n"
    << (quick ? "steady_window = 0.5\nsteady_min = 1\nsteady_max = 3\nmeasure_strain = 20\nsample_strain = 0.01\n"
              : "steady_min = 60\nsteady_max = 100\nmeasure_strain = 400\nsample_strain = 0.02\n");
  return t.str();
}

std::string rheology_text(bool quick) {
  std::ostringstream t;
  t << "# segflux bench dem: one rheology point (g = 0)" << (quick ? " (quick: tiny cell)" : "") << "\n"
    << "experiment = \"rheology\"\nseed = 1\n[cell]\n"
    << (quick ? "width_d = 12\nparticles = 150\n" : "width_d = 40\nparticles = 1700\n")
    << "P0 = 1600\nV = 2.5\n[run]\n"
    << (quick ? "steady_window = 0.5\nsteady_min = 1\nsteady_max = 3\nmeasure_strain = 20\nsample_strain = 0.01\n"
              : "steady_min = 2\nsteady_max = 40\nmeasure_strain = 100\nsample_strain = 0.02\n");
  return t.str();
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Run {
  std::string name;
  dem::ExperimentConfig cfg;
  dem::RunResult result;
  double cpu_s = 0;          // CPU of the whole run (this process, all threads)
  double cpu_per_strain = 0; // measurement: CPU per unit strain
  double equilibration_cpu_s = 0;
  double meas_start = 0;     // strain at which the measurement starts
  fs::path h5;
};

Run run_one(const std::string& name, const std::string& file, const std::string& builtin,
            const BenchDemOptions& o) {
  Run run;
  run.name = name;
  std::string text = builtin;
  if (!file.empty()) {
    std::ifstream f(file);
    if (!f) throw std::runtime_error("bench dem: cannot open the " + name + " experiment file " + file);
    std::stringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  run.cfg = dem::parse_experiment(text, file.empty() ? "bench dem built-in " + name + " experiment" : file);
  dem::RunOptions opt;
  opt.out_dir = fs::path(o.out) / name;
  opt.threads = o.threads;
  opt.progress = !o.quiet;
  const double c0 = cpu_seconds();
  run.result = dem::run_experiment(run.cfg, text, opt);
  run.cpu_s = cpu_seconds() - c0;
  run.h5 = opt.out_dir / "run.h5";
  const dem::FlowSummary& f = dem::flow(run.result.summary);
  const double steps = static_cast<double>(f.steps), measured = f.measure_strain;
  run.meas_start = f.strain - measured;
  const double steps_per_strain = f.gap / (run.cfg.load.V * f.dt);
  run.cpu_per_strain = run.cpu_s / steps * steps_per_strain;
  run.equilibration_cpu_s = std::max(0.0, run.cpu_s - run.cpu_per_strain * measured);
  return run;
}

struct Row {
  std::string quantity;
  double strain, cpu_s, mean, stderr_;
  long samples, blocks;
  bool reliable;
};

// Prefix lengths n_min·2^(j/2), and the whole series.
std::vector<std::size_t> prefixes(std::size_t n, std::size_t n_min) {
  std::vector<std::size_t> p;
  for (int j = 0;; ++j) {
    const auto k = static_cast<std::size_t>(std::lround(static_cast<double>(n_min) * std::pow(2.0, 0.5 * j)));
    if (k >= n) break;
    if (p.empty() || k > p.back()) p.push_back(k);
  }
  p.push_back(n);
  return p;
}

void check_series(const std::vector<double>& v, std::size_t n, const std::string& what, const fs::path& h5) {
  if (v.size() != n)
    throw std::runtime_error("bench dem: " + h5.string() + ": /series/" + what + " has " + std::to_string(v.size()) +
                             " samples, /series/strain has " + std::to_string(n));
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw std::runtime_error("bench dem: " + h5.string() + ": /series/" + what + "[" + std::to_string(i) +
                               "] = " + std::to_string(v[i]) + " is not finite");
}

// F_seg by both estimators (segregation run) or μ (rheology run), per prefix.
void add_rows(const Run& run, std::size_t n_min, std::vector<Row>& rows) {
  H5::H5File f(run.h5.string(), H5F_ACC_RDONLY);
  const H5::Group s = f.openGroup("series");
  const std::vector<double> strain = common::h5::read_dataset(s, "strain");
  const std::size_t n = strain.size();
  if (n < 2 * n_min)
    throw std::runtime_error("bench dem: " + run.h5.string() + ": only " + std::to_string(n) +
                             " samples in /series (need at least " + std::to_string(2 * n_min) + ")");
  check_series(strain, n, "strain", run.h5);
  auto emit = [&](const std::string& q, std::size_t k, const dem::MeanError& m, double mean, double err) {
    const double st = strain[k - 1] - run.meas_start;
    rows.push_back({q, st, st * run.cpu_per_strain, mean, err, static_cast<long>(k), m.blocks, m.reliable});
  };
  if (const auto* seg = std::get_if<dem::SegregationSummary>(&run.result.summary)) {
    const double trap_k = std::get<dem::SegregationConfig>(run.cfg.kind).intruder.trap_k();
    const std::vector<double> z = common::h5::read_dataset(s, "intruder_z");
    const std::vector<double> fz = common::h5::read_dataset(s, "intruder_contact_fz");
    check_series(z, n, "intruder_z", run.h5);
    check_series(fz, n, "intruder_contact_fz", run.h5);
    std::vector<double> spring(n);
    for (std::size_t i = 0; i < n; ++i) spring[i] = trap_k * (z[i] - seg->z0) + seg->weight;  // weight = −m_c g_z
    for (std::size_t k : prefixes(n, n_min)) {
      const dem::MeanError a = dem::conservative_mean(std::span<const double>(spring.data(), k));
      emit("F_seg_spring", k, a, a.mean, a.stderr_);
      const dem::MeanError b = dem::conservative_mean(std::span<const double>(fz.data(), k));
      emit("F_seg_contact", k, b, b.mean, b.stderr_);
    }
  } else {
    const std::vector<double> tau = common::h5::read_dataset(s, "tau_top");
    const std::vector<double> P = common::h5::read_dataset(s, "P_top");
    check_series(tau, n, "tau_top", run.h5);
    check_series(P, n, "P_top", run.h5);
    for (std::size_t k : prefixes(n, n_min)) {
      double ta = 0, pa = 0;
      for (std::size_t i = 0; i < k; ++i) ta += std::fabs(tau[i]), pa += P[i];
      const double mu = ta / pa;
      std::vector<double> q(k);
      for (std::size_t i = 0; i < k; ++i) q[i] = std::fabs(tau[i]) - mu * P[i];
      const dem::MeanError m = dem::conservative_mean(q);
      emit("mu", k, m, mu, m.stderr_ / (pa / static_cast<double>(k)));
    }
  }
}

// Least-squares slope of ln stderr against ln cpu_s over the reliable rows.
double fitted_exponent(const std::vector<Row>& rows, const std::string& q) {
  std::vector<double> x, y;
  for (const Row& r : rows)
    if (r.quantity == q && r.reliable && r.stderr_ > 0 && r.cpu_s > 0) {
      x.push_back(std::log(r.cpu_s));
      y.push_back(std::log(r.stderr_));
    }
  if (x.size() < 3) return std::nan("");
  return dem::weighted_linear_fit(x, y, {}).slope;
}

fs::path plot_script(const BenchDemOptions& o) {
  if (!o.plot_script.empty()) return o.plot_script;
  if (const char* src = std::getenv("SEGFLUX_SOURCE_DIR")) return fs::path(src) / "bench/dem_cost/plot_dem_cost.py";
  // The source tree this binary was built from.
  return fs::path(SEGFLUX_SOURCE_DIR) / "bench/dem_cost/plot_dem_cost.py";
}

void run_bench(const BenchDemOptions& o) {
  const fs::path dir = o.out;
  fs::create_directories(dir);
  std::cout << "segflux bench dem" << (o.quick ? " --quick" : "") << ": segregation at the fig. 1c point and one "
            << "rheology point, " << o.threads << " thread(s)\n";
  std::vector<Run> runs;
  runs.push_back(run_one("segregation", o.segregation_file, segregation_text(o.quick), o));
  runs.push_back(run_one("rheology", o.rheology_file, rheology_text(o.quick), o));
  const std::size_t n_min = o.quick ? 16 : 32;
  std::vector<Row> rows;
  for (const Run& r : runs) add_rows(r, n_min, rows);

  std::ostringstream csv;
  csv << "quantity,strain,cpu_s,mean,stderr,samples,blocks,reliable\n";
  csv.precision(10);
  for (const Row& r : rows)
    csv << r.quantity << ',' << r.strain << ',' << r.cpu_s << ',' << r.mean << ',' << r.stderr_ << ',' << r.samples
        << ',' << r.blocks << ',' << (r.reliable ? 1 : 0) << '\n';
  common::write_text_atomic(dir / "dem_error_vs_cost.csv", csv.str());

  for (const Run& r : runs) {
    const dem::FlowSummary& f = dem::flow(r.result.summary);
    std::printf("%s: %ld particles, %.0f steps, CPU %.1f s (equilibration %.1f s, measurement %.3g s/strain "
                "over %.1f strain), steady: %s\n",
                r.name.c_str(), f.particles, static_cast<double>(f.steps), r.cpu_s, r.equilibration_cpu_s,
                r.cpu_per_strain, f.measure_strain, f.steady.value_or(false) ? "yes" : "no");
  }
  std::printf("%-14s %10s %10s %14s %12s %8s %10s %14s\n", "quantity", "strain", "cpu_s", "mean", "stderr",
              "rel_err", "exponent", "cpu_s_for_1%");
  for (const std::string q : {"F_seg_spring", "F_seg_contact", "mu"}) {
    const Row* last = nullptr;
    for (const Row& r : rows)
      if (r.quantity == q) last = &r;
    if (last == nullptr) continue;
    const double rel = last->stderr_ / std::fabs(last->mean);
    std::printf("%-14s %10.3g %10.3g %14.6g %12.3g %8.2g %10.3f %14.3g%s\n", q.c_str(), last->strain, last->cpu_s,
                last->mean, last->stderr_, rel, fitted_exponent(rows, q), last->cpu_s * (rel / 0.01) * (rel / 0.01),
                last->reliable ? "" : "  (final error not reliable: too few blocks)");
  }
  std::printf("(exponent: slope of ln stderr vs ln cpu_s over the reliable prefixes; 1/sqrt(t) is -0.5)\n");

  if (!o.no_plot) {
    const fs::path script = plot_script(o);
    if (!fs::exists(script))
      throw std::runtime_error("bench dem: plot script " + script.string() +
                               " not found (pass --plot-script PATH, set SEGFLUX_SOURCE_DIR, or use --no-plot)");
    const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" +
                            (dir / "dem_error_vs_cost.csv").string() + "' '" +
                            (dir / "dem_error_vs_cost.png").string() + "'";
    const int rc = std::system(cmd.c_str());
    if (rc != 0)
      throw std::runtime_error("bench dem: plotting failed (exit status " + std::to_string(rc) + ") running: " + cmd +
                               " (needs python3-matplotlib for /usr/bin/python3)");
    std::cout << "wrote " << (dir / "dem_error_vs_cost.png").string() << '\n';
  }
  std::cout << "wrote " << (dir / "dem_error_vs_cost.csv").string() << " (runs in " << (dir / "segregation").string()
            << ", " << (dir / "rheology").string() << ")\n";
}

}  // namespace

void register_bench_dem(CLI::App& bench) {
  auto o = std::make_shared<BenchDemOptions>();
  auto* cmd = bench.add_subcommand(
      "dem", "Standard error of F_seg (both estimators, fig. 1c point) and of mu against strain and CPU seconds");
  cmd->add_option("-o,--out", o->out, "output directory")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "tiny cell and few strains (under a minute; for CI)");
  cmd->add_flag("--no-plot", o->no_plot, "do not draw dem_error_vs_cost.png");
  cmd->add_flag("-q,--quiet", o->quiet, "no DEM progress lines");
  cmd->add_option("--threads", o->threads, "OpenMP threads of the DEM force loop")->check(CLI::Range(1, 256));
  cmd->add_option("--plot-script", o->plot_script, "path to plot_dem_cost.py");
  cmd->add_option("--segregation", o->segregation_file, "segregation experiment TOML instead of the built-in one")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rheology", o->rheology_file, "rheology experiment TOML instead of the built-in one")
      ->check(CLI::ExistingFile);
  cmd->callback([o] { run_bench(*o); });
}

}  // namespace segflux::cli
