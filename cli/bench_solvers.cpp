// `segflux bench solvers [-o DIR] [--quick]`: work–precision of the five
// transient back ends and the spatial convergence of the SG discretisation.
// Writes DIR/work_precision.csv, DIR/convergence.csv, DIR/summary.txt and
// DIR/work_precision.png (drawn by bench/solvers/plot_work_precision.py with
// /usr/bin/python3). What is measured and against which reference:
// bench/solvers/work_precision.hpp.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "segflux/common/format.hpp"
#include "segflux/laws/law_set.hpp"
#include "segflux/scenes/scene.hpp"
#include "cost.hpp"
#include "work_precision.hpp"

namespace segflux::cli {

namespace {

namespace fs = std::filesystem;

struct BenchSolversOptions {
  std::string out = "bench-solvers";
  bool quick = false;
  bool no_plot = false;
  bool verbose = false;
  std::string plot_script;
  std::size_t headline_n = 200;
  std::string scenes = "flux";
  bool cost = false;
  std::string export_dir;
};

// The three analytic scene types with their default parameters and the
// built-in law (R = 4), as bench Scenes named like in a scene file
// (scenes::scene_kind): make(N) = build_scene(...).problem.
std::vector<bench::Scene> flux_scenes() {
  std::vector<bench::Scene> out;
  for (const scenes::SceneParams& params :
       {scenes::SceneParams{scenes::Chute{}}, scenes::SceneParams{scenes::PlaneShear{}},
        scenes::SceneParams{scenes::VerticalChute{}}}) {
    bench::Scene sc;
    sc.name = scenes::scene_kind(params);
    sc.make = [params](std::size_t n) {
      scenes::SceneSpec spec;
      spec.params = params;
      spec.cells = static_cast<int>(n);
      // the solvers are measured, not the law: where a scene leaves the default law's
      // measured range (the vertical chute's walls) it is evaluated at the edge
      spec.policy = laws::OutOfRange::clamp;
      return scenes::build_scene(spec, laws::default_law_set()).problem;
    };
    const double tau = bench::relaxation_time(sc.make(200));
    sc.t_short = 0.5 * tau;
    sc.t_long = 200 * tau;  // 50 τ left a 1e-9 plateau: 1/τ overestimates the slowest decay rate ~2.5×
    out.push_back(sc);
  }
  return out;
}


// Write through a temporary file and rename, so a failed run leaves no
// complete-looking file behind.
void write_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error("bench solvers: cannot write " + tmp.string());
    f << text;
    if (!f) throw std::runtime_error("bench solvers: error writing " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::string wp_csv(const std::vector<bench::Row>& rows) {
  std::ostringstream os;
  os << "method,scene,N,tolerance,error,wall_s,steps,rhs_evals,jac_evals,"
        "kind,t_end,atol,error_time,failed_steps,mass_drift,raw_mass_drift,raw_min_c,status,"
        "linear_solves,nonlinear_iterations,factorizations\n";
  for (const auto& r : rows)
    os << r.method << ',' << r.scene << ',' << r.n << ',' << common::sig6(r.rtol) << ',' << common::sig6(r.error)
       << ',' << common::sig6(r.wall_s) << ',' << r.steps << ',' << r.rhs_evals << ',' << r.jac_evals << ','
       << r.kind << ',' << common::sig6(r.t_end) << ',' << common::sig6(r.atol) << ',' << common::sig6(r.error_time) << ','
       << r.failed_steps << ',' << common::sig6(r.mass_drift) << ',' << common::sig6(r.raw_mass_drift) << ','
       << common::sig6(r.min_c) << ',' << r.status << ',' << r.linear_solves << ',' << r.nonlinear_iterations
       << ',' << r.factorizations << '\n';
  return os.str();
}

fs::path plot_script(const BenchSolversOptions& o) {
  if (!o.plot_script.empty()) return o.plot_script;
  if (const char* src = std::getenv("SEGFLUX_SOURCE_DIR"))
    return fs::path(src) / "bench/solvers/plot_work_precision.py";
  // This file is compiled from <source>/cli/bench_solvers.cpp (CMake passes absolute paths).
  return fs::path(SEGFLUX_SOURCE_DIR) / "bench/solvers/plot_work_precision.py";
}

// Fastest successful run of each method under a condition, for the headline.
std::string headline(const std::vector<bench::Row>& rows, std::size_t n) {
  std::ostringstream os;
  os.precision(3);
  auto best = [&](const std::string& method, const std::string& kind, auto pred) {
    const bench::Row* b = nullptr;
    for (const auto& r : rows)
      if (r.method == method && r.scene == "chute" && r.n == n && r.kind == kind && r.status == "ok" &&
          pred(r) && (!b || r.wall_s < b->wall_s))
        b = &r;
    return b;
  };
  os << "Headline: chute-like scene, N = " << n << " (wall s; steps; \"-\": no such run succeeded)\n";
  os << "  method        rtol=1e-6 long   rtol=1e-6 short  err<=1e-6 long (rtol)  err_time<=1e-6 short (rtol)\n";
  for (const auto& m : solvers::transient_methods()) {
    char line[400];
    auto cell = [](const bench::Row* r, bool with_tol) {
      char b[80];
      if (!r) return std::string("-");
      if (with_tol) std::snprintf(b, sizeof b, "%.2e s (%.0e)", r->wall_s, r->rtol);
      else std::snprintf(b, sizeof b, "%.2e s; %ld", r->wall_s, r->steps);
      return std::string(b);
    };
    auto at6 = [](const bench::Row& r) { return std::fabs(r.rtol - 1e-6) < 1e-12; };
    const auto* a = best(m, "long", at6);
    const auto* b = best(m, "short", at6);
    const auto* c = best(m, "long", [](const bench::Row& r) { return r.error <= 1e-6; });
    const auto* d = best(m, "short", [](const bench::Row& r) { return r.error_time <= 1e-6; });
    std::snprintf(line, sizeof line, "  %-12s  %-16s %-16s %-22s %s\n", m.c_str(), cell(a, false).c_str(),
                  cell(b, false).c_str(), cell(c, true).c_str(), cell(d, true).c_str());
    os << line;
  }
  return os.str();
}

// `--cost`: µs per call and error against the expm reference for the default
// scene (plane_shear: the paper cell of `segflux predict` with no argument) and
// the chute, N = 200, 400, 2000; `--export DIR` also writes the problems for
// bench/solvers/scipy_bdf.py.
void run_cost(const BenchSolversOptions& o) {
  const fs::path dir(o.out);
  fs::create_directories(dir);
  std::vector<bench::Scene> set;
  for (auto& sc : flux_scenes())
    if (sc.name == "plane_shear" || sc.name == "chute") set.push_back(sc);
  bench::CostConfig cfg;
  if (o.quick) {
    cfg.sizes = {50};
    cfg.tolerances = {1e-6, 1e-10};
    cfg.repeats = 1;
  }
  if (!o.export_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.export_dir, ec);
    if (ec || !fs::is_directory(o.export_dir))
      throw std::runtime_error("bench solvers: --export " + o.export_dir + ": cannot create the directory (" +
                               (ec ? ec.message() : std::string("exists and is not a directory")) + ")");
    cfg.export_dir = o.export_dir;
  }
  const auto rows = bench::cost(set, cfg);
  std::ostringstream csv, txt;
  csv << "scene,kind,N,t_end,method,rtol,atol,error,wall_s,steps,linear_solves,nonlinear_iterations,"
         "factorizations,ref_check,status\n";
  for (const auto& r : rows)
    csv << r.scene << ',' << r.kind << ',' << r.n << ',' << common::sig6(r.t_end) << ',' << r.method << ','
        << common::sig6(r.rtol) << ',' << common::sig6(r.atol) << ',' << common::sig6(r.error) << ','
        << common::sig6(r.wall_s) << ',' << r.steps << ',' << r.linear_solves << ',' << r.nonlinear_iterations << ','
        << r.factorizations << ',' << common::sig6(r.ref_check) << ',' << r.status << '\n';
  write_atomic(dir / "cost.csv", csv.str());
  txt << "Cost per call (min of " << cfg.repeats << " runs; us; error = relative L1 against expm at rtol 1e-13,"
      << " itself within ref_check of cvode at rtol 1e-12)\n";
  txt << "  scene        kind   N     method      rtol    error      us/call    steps  us/step  error/rtol\n";
  for (const auto& r : rows) {
    char line[300];
    if (r.status != "ok") {
      std::snprintf(line, sizeof line, "  %-12s %-5s %5zu  %-10s %7.0e  refused\n", r.scene.c_str(), r.kind.c_str(),
                    r.n, r.method.c_str(), r.rtol);
    } else {
      std::snprintf(line, sizeof line, "  %-12s %-5s %5zu  %-10s %7.0e  %9.2e  %9.1f  %6ld  %7.2f  %9.3g\n",
                    r.scene.c_str(), r.kind.c_str(), r.n, r.method.c_str(), r.rtol, r.error, 1e6 * r.wall_s, r.steps,
                    1e6 * r.wall_s / static_cast<double>(std::max(1L, r.steps)), r.error / r.rtol);
    }
    txt << line;
  }
  txt << "  reference check |expm(1e-13) - cvode(1e-12)| (rel L1):";
  for (const auto& r : rows)
    if (r.method == "expm" && r.rtol == cfg.tolerances.front())
      txt << ' ' << r.scene << '/' << r.kind << '/' << r.n << ' ' << common::sig6(r.ref_check);
  txt << '\n';
  // The uncertainty Monte Carlo's budget: 200 transients of the default scene at
  // N = 400 (N = 50 with --quick), and one transient sampled at 50 times.
  for (const auto& sc : set) {
    if (sc.name != "plane_shear") continue;
    const std::size_t n = o.quick ? 50 : 400;
    const solvers::Problem p = sc.make(n);
    const std::vector<double> c0(n, 1.0);
    solvers::TransientOptions to;
    to.t_end = sc.t_short;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 200; ++k) solvers::integrate(p, c0, "expm", to);
    const double mc = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<double> times;
    for (int k = 1; k <= 50; ++k) times.push_back(sc.t_long * k / 50.0);
    const auto t1 = std::chrono::steady_clock::now();
    const auto series = solvers::integrate_at(p, c0, "expm", times, to);
    const double ts = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    txt << "  200 expm transients of the default scene (plane_shear, N = " << n << ", t_short, rtol 1e-6, atol 1e-12): "
        << common::sig6(mc) << " s; one sampled at 50 times to t_long (integrate_at): " << common::sig6(ts)
        << " s\n";
  }
  write_atomic(dir / "cost.txt", txt.str());
  std::cout << txt.str() << "wrote " << (dir / "cost.csv").string() << ", " << (dir / "cost.txt").string() << '\n';
}

void run_bench_solvers(const BenchSolversOptions& o) {
  if (o.cost || !o.export_dir.empty()) return run_cost(o);
  bench::Config cfg;
  if (o.quick) {
    cfg.grid_sizes = {50};
    cfg.tolerances = {1e-4, 1e-7};
    cfg.conv_sizes = {50, 100, 200};
    cfg.ref_factor = 4;
    cfg.repeats = 1;
    cfg.max_wall_s = 2;
  }
  if (o.verbose) cfg.log = [](const std::string& s) { std::cout << "  " << s << '\n'; };
  const fs::path dir(o.out);
  fs::create_directories(dir);
  std::vector<bench::Scene> set;
  if (o.scenes == "flux") set = flux_scenes();
  else if (o.scenes == "synthetic") set = bench::synthetic_scenes();
  else throw std::invalid_argument("bench solvers: --scenes " + o.scenes + ": expected flux or synthetic");
  std::cout << "segflux bench solvers" << (o.quick ? " --quick" : "") << ": " << o.scenes << " scenes";
  for (const auto& s : set) std::cout << ' ' << s.name << " (t_short " << s.t_short << " s, t_long " << s.t_long << " s)";
  std::cout << (o.scenes == "flux" ? "; scenes::build_scene defaults, built-in law R = 4\n"
                                   : "; synthetic w(z), D(z), see bench/solvers/work_precision.hpp\n");

  const auto rows = bench::work_precision(set, cfg);
  write_atomic(dir / "work_precision.csv", wp_csv(rows));
  int refused = 0;
  for (const auto& r : rows) refused += (r.status != "ok");

  std::vector<std::pair<std::string, double>> ref_err;
  const auto conv = bench::convergence(set, cfg, ref_err);
  std::ostringstream cc, table;
  cc << "scene,N,steady_error,steady_order,transient_error,transient_order\n";
  table << "Spatial convergence (relative L1; steady vs "
        << (o.scenes == "synthetic" ? "the analytic profile" : "the SG steady state")
        << " and transient at t_short vs N = " << cfg.conv_sizes.back() * cfg.ref_factor
        << " (cvode rtol 1e-11))\n";
  table << "  scene            N      steady_err  order   transient_err  order\n";
  for (const auto& r : conv) {
    cc << r.scene << ',' << r.n << ',' << common::sig6(r.steady_error) << ',' << common::sig6(r.steady_order) << ','
       << common::sig6(r.transient_error) << ',' << common::sig6(r.transient_order) << '\n';
    char line[200];
    // Below 1e-13 the steady state is exact (w/D constant per region): no order to measure.
    const bool exact = r.steady_error < 1e-13;
    char order[16];
    std::snprintf(order, sizeof order, "%5.2f", r.steady_order);
    std::snprintf(line, sizeof line, "  %-15s %5zu   %10.3e  %5s   %12.3e  %5.2f\n", r.scene.c_str(), r.n,
                  r.steady_error, exact ? "exact" : order, r.transient_error, r.transient_order);
    table << line;
  }
  table << "  error of the fine transient reference itself (|ref(N) - ref(N/2)|/3):";
  for (const auto& [s, e] : ref_err) table << ' ' << s << ' ' << common::sig6(e);
  table << '\n';
  write_atomic(dir / "convergence.csv", cc.str());

  const std::size_t hn = o.quick ? cfg.grid_sizes.front() : o.headline_n;
  const std::string head = headline(rows, hn);
  std::ostringstream summary;
  summary << table.str() << '\n' << head << "\nruns: " << rows.size() << ", refused: " << refused
          << " (status column of work_precision.csv)\n";
  write_atomic(dir / "summary.txt", summary.str());
  std::cout << summary.str();

  if (!o.no_plot) {
    const fs::path script = plot_script(o);
    if (!fs::exists(script))
      throw std::runtime_error("bench solvers: plot script " + script.string() +
                               " not found (pass --plot-script PATH, set SEGFLUX_SOURCE_DIR, or use --no-plot)");
    const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" +
                            (dir / "work_precision.csv").string() + "' '" +
                            (dir / "work_precision.png").string() + "' --n " + std::to_string(hn);
    const int rc = std::system(cmd.c_str());
    if (rc != 0)
      throw std::runtime_error("bench solvers: plotting failed (exit status " + std::to_string(rc) + ") running: " +
                               cmd + " (needs python3-matplotlib for /usr/bin/python3)");
    std::cout << "wrote " << (dir / "work_precision.png").string() << '\n';
  }
  std::cout << "wrote " << (dir / "work_precision.csv").string() << ", " << (dir / "convergence.csv").string()
            << ", " << (dir / "summary.txt").string() << '\n';
}

}  // namespace

void register_bench_solvers(CLI::App& bench) {
  auto o = std::make_shared<BenchSolversOptions>();
  auto* cmd = bench.add_subcommand(
      "solvers", "Work-precision of the transient back ends and spatial convergence of the SG scheme");
  cmd->add_option("-o,--out", o->out, "output directory")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "small sizes and few tolerances (a few seconds; for CI)");
  cmd->add_flag("--no-plot", o->no_plot, "do not draw work_precision.png");
  cmd->add_flag("-v,--verbose", o->verbose, "print every run");
  cmd->add_option("--plot-script", o->plot_script, "path to plot_work_precision.py");
  cmd->add_option("--scenes", o->scenes, "flux (the analytic scenes of segflux::scenes, default parameters) or synthetic")
      ->check(CLI::IsMember({"flux", "synthetic"}))
      ->capture_default_str();
  cmd->add_flag("--cost", o->cost,
                "only the cost table: us per call and error of expm, cvode (tridiagonal and band), implicit on the "
                "default scene and the chute, N = 200, 400, 2000 (DIR/cost.csv, DIR/cost.txt)");
  cmd->add_option("--export", o->export_dir,
                  "with --cost: also write each problem (faces, w, D, c0, t_end, reference c) as text to this "
                  "directory, for bench/solvers/scipy_bdf.py");
  cmd->add_option("--headline-n", o->headline_n, "grid size of the headline table and the figure")
      ->capture_default_str();
  cmd->callback([o] { run_bench_solvers(*o); });
}

}  // namespace segflux::cli
