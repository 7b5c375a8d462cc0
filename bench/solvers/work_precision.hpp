#pragma once
// Work–precision and spatial-convergence bench of the transient back ends
// (header-only; target segflux_bench_solvers, used by cli/bench_solvers.cpp and
// tests/solvers). What it measures, for every back end × scene × N × tolerance:
//
//   kind "long":  t_end = scene.t_long (≥ 40 relaxation times): error against
//                 the steady state of the same discretisation (solve_steady,
//                 exact to ~1e-15 here), i.e. how well the method lands on it;
//   kind "short": t_end = scene.t_short (the profile is half-way):
//                 error      = against a converged solution on a grid
//                              ref_factor× finer, cvode at rtol 1e-11, averaged
//                              onto the coarse cells (space + time error);
//                 error_time = against cvode at rtol 1e-11 on the same grid
//                              (the time-integration error alone).
// Errors are relative L1, Σ|c − c_ref| h / Σ|c_ref| h. Wall time is the
// minimum over `repeats` runs. Spatial convergence: the steady error against
// the continuous analytic profile (exact cell averages) and the short-time
// error against the fine reference, with the measured orders log2(e_N/e_2N).
//
// Scenes (synthetic until flux/ scenes land; domain [0, 1], D0 = 1, mass 1,
// well-mixed start c0 = 1):
//   chute         γ̇ ∝ √(1 − z) (Bagnold): D = √(1 − z), w = D·Q'(z) with
//                 Q = q(z + z²/2)/1.5 (w/D grows towards the surface, as the
//                 pressure falls); rise to the surface. Steady c ∝ e^Q; its
//                 cell averages by 16-point Gauss–Legendre per cell (exact to
//                 round-off), and the SG steady state is 2nd order here.
//   plane_shear   uniform layer: w = q, D = 1 (w/D constant: the SG steady
//                 state equals the exact cell averages, error ~1e-16)
//   vertical_chute plug |z − ½| < 0.2 (γ̇ = 0), γ̇ ∝ distance to it outside:
//                 s = max(0, |z − ½| − 0.2)/0.3, D = s, w = q s sign(z − ½): to the walls
//                 (w/D = ±q per region: exact steady state as for plane_shear)
// with q = 10, named like the scenes:: types they mimic. Real scenes:
// cli/bench_solvers.cpp builds Scenes from scenes::build_scene (--scenes flux); without an analytic profile the steady
// convergence column uses the SG steady state on the reference grid.
//
// relaxation_time(p): 1/(π² D̄/L² + w̄²/(4D̄)) with D̄, w̄ the face means — the
// decay time of the slowest mode for constant coefficients, used to set
// t_short = 0.5 τ and t_long = 200 τ for scenes without hand-chosen times.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "segflux/solvers/steady.hpp"
#include "segflux/solvers/transient.hpp"

namespace segflux::bench {

using solvers::Problem;

struct Scene {
  std::string name;
  std::function<Problem(std::size_t)> make;  ///< the problem on N uniform cells
  double t_long = 5.0;
  double t_short = 0.05;
  /// Exact cell averages of the continuous steady state on p's cells (empty if unknown).
  std::function<std::vector<double>(const Problem&)> analytic;
};

inline std::vector<double> uniform_faces(std::size_t n) {
  std::vector<double> f(n + 1);
  for (std::size_t i = 0; i <= n; ++i) f[i] = static_cast<double>(i) / static_cast<double>(n);
  return f;
}

inline Problem problem_from(std::size_t n, const std::function<double(double)>& w,
                            const std::function<double(double)>& D) {
  Problem p;
  p.faces = uniform_faces(n);
  for (std::size_t f = 1; f < n; ++f) {
    p.w.push_back(w(p.faces[f]));
    p.D.push_back(D(p.faces[f]));
  }
  return p;
}

/// Cell averages of m·q e^{q(z−a)}/(e^{q(b−a)} − 1) on [a, b] (mass m there).
inline void exp_profile_averages(const Problem& p, double a, double b, double q, double m,
                                 std::vector<double>& out) {
  for (std::size_t i = 0; i < p.cells(); ++i) {
    const double l = p.faces[i], r = p.faces[i + 1];
    if (l < a - 1e-12 || r > b + 1e-12) continue;
    // ∫_l^r of the profile / (r − l), written to avoid overflow for large q.
    const double num = std::exp(q * (l - a)) * std::expm1(q * (r - l));
    out[i] = m * num / std::expm1(q * (b - a)) / (r - l);
  }
}

/// Cell averages of c = e^{Q}/∫e^{Q} (mass 1) by 16-point Gauss–Legendre per cell.
inline std::vector<double> averages_of_exp(const Problem& p, const std::function<double(double)>& Q) {
  // Nodes and weights on [−1, 1] (Abramowitz & Stegun, table 25.4), positive half.
  static const double x[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                              0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                              0.9445750230732326, 0.9894009349916499};
  static const double wt[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                               0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                               0.0622535239386479, 0.0271524594117541};
  const std::size_t n = p.cells();
  std::vector<double> c(n);
  double qmax = -INFINITY;
  for (double f : p.faces) qmax = std::max(qmax, Q(f));
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = 0.5 * (p.faces[i] + p.faces[i + 1]), r = 0.5 * (p.faces[i + 1] - p.faces[i]);
    double s = 0;
    for (int k = 0; k < 8; ++k)
      s += wt[k] * (std::exp(Q(m - r * x[k]) - qmax) + std::exp(Q(m + r * x[k]) - qmax));
    c[i] = 0.5 * s;  // average over the cell of e^{Q − qmax}
    total += c[i] * 2 * r;
  }
  for (double& ci : c) ci /= total;
  return c;
}

inline std::vector<Scene> synthetic_scenes(double q = 10.0) {
  std::vector<Scene> s;
  auto Qc = [q](double z) { return q * (z + 0.5 * z * z) / 1.5; };
  auto dQc = [q](double z) { return q * (1.0 + z) / 1.5; };
  s.push_back({"chute",
               [dQc](std::size_t n) {
                 return problem_from(n, [dQc](double z) { return dQc(z) * std::sqrt(1.0 - z); },
                                     [](double z) { return std::sqrt(1.0 - z); });
               },
               5.0, 0.05, [Qc](const Problem& p) { return averages_of_exp(p, Qc); }});
  s.push_back({"plane_shear",
               [q](std::size_t n) { return problem_from(n, [q](double) { return q; }, [](double) { return 1.0; }); },
               2.0, 0.02,
               [q](const Problem& p) {
                 std::vector<double> c(p.cells(), 0.0);
                 exp_profile_averages(p, 0.0, 1.0, q, 1.0, c);
                 return c;
               }});
  auto sh = [](double z) { return std::max(0.0, std::fabs(z - 0.5) - 0.2) / 0.3; };
  s.push_back({"vertical_chute",
               [q, sh](std::size_t n) {
                 return problem_from(n, [q, sh](double z) { return (z < 0.5 ? -q : q) * sh(z); }, sh);
               },
               5.0, 0.05,
               [q](const Problem& p) {
                 std::vector<double> c(p.cells(), 1.0);  // the plug keeps c0 = 1
                 exp_profile_averages(p, 0.0, 0.3, -q, 0.3, c);
                 exp_profile_averages(p, 0.7, 1.0, q, 0.3, c);
                 return c;
               }});
  return s;
}

inline double relaxation_time(const Problem& p) {
  const double L = p.faces.back() - p.faces.front();
  double Dm = 0, wm = 0;
  for (std::size_t f = 0; f < p.D.size(); ++f) {
    Dm += p.D[f];
    wm += std::fabs(p.w[f]);
  }
  Dm /= static_cast<double>(std::max<std::size_t>(1, p.D.size()));
  wm /= static_cast<double>(std::max<std::size_t>(1, p.w.size()));
  return 1.0 / (M_PI * M_PI * Dm / (L * L) + wm * wm / (4 * Dm));
}

/// Σ|a − b| h / Σ|b| h over p's cells (relative L1, the norm for a concentration).
inline double rel_l1(const Problem& p, const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double h = p.faces[i + 1] - p.faces[i];
    num += std::fabs(a[i] - b[i]) * h;
    den += std::fabs(b[i]) * h;
  }
  return num / den;
}

/// Average a fine solution (k·N uniform cells) onto N cells.
inline std::vector<double> restrict_to(const std::vector<double>& fine, std::size_t n) {
  const std::size_t k = fine.size() / n;
  std::vector<double> c(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < k; ++j) c[i] += fine[i * k + j];
    c[i] /= static_cast<double>(k);
  }
  return c;
}

struct Row {
  std::string method, scene, kind, status = "ok", message;
  std::size_t n = 0;
  double rtol = 0, atol = 0, t_end = 0;
  double error = NAN, error_time = NAN, wall_s = NAN, mass_drift = NAN, raw_mass_drift = NAN,
         min_c = NAN;
  long steps = 0, rhs_evals = 0, jac_evals = 0, failed_steps = 0;
  long linear_solves = 0, nonlinear_iterations = 0, factorizations = 0;
};

struct ConvRow {
  std::string scene;
  std::size_t n = 0;
  double steady_error = NAN, steady_order = NAN, transient_error = NAN, transient_order = NAN;
};

struct Config {
  std::vector<std::size_t> grid_sizes{50, 200, 800};
  std::vector<double> tolerances{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
  std::vector<std::size_t> conv_sizes{50, 100, 200, 400, 800, 1600};
  std::size_t ref_factor = 8;  ///< fine reference grid = ref_factor × largest N
  double atol_factor = 1e-3;   ///< atol = atol_factor · rtol (c is O(1))
  int repeats = 3;
  double max_wall_s = 10;
  std::function<void(const std::string&)> log;
};

inline solvers::TransientResult reference_run(const Problem& p, const std::vector<double>& c0,
                                              double t_end) {
  solvers::TransientOptions o;
  o.t_end = t_end;
  o.rtol = 1e-11;
  o.atol = 1e-15;
  return solvers::integrate(p, c0, "cvode", o);
}

/// One timed run; c_out receives the solution when status is "ok".
inline Row run_one(const Problem& p, const std::vector<double>& c0, const std::string& method,
                   double rtol, double t_end, const Config& cfg, std::vector<double>& c_out) {
  Row r;
  r.method = method;
  r.n = p.cells();
  r.rtol = rtol;
  r.atol = cfg.atol_factor * rtol;
  r.t_end = t_end;
  solvers::TransientOptions o;
  o.t_end = t_end;
  o.rtol = rtol;
  o.atol = r.atol;
  o.max_wall_s = cfg.max_wall_s;
  try {
    double best = std::numeric_limits<double>::infinity();
    solvers::TransientResult res;
    for (int k = 0; k < std::max(1, cfg.repeats); ++k) {
      res = solvers::integrate(p, c0, method, o);
      best = std::min(best, res.wall_s);
      if (res.wall_s > 1.0) break;  // long runs: one timing is enough
    }
    r.wall_s = best;
    r.steps = res.counters.steps;
    r.rhs_evals = res.counters.rhs_evals;
    r.jac_evals = res.counters.jac_evals;
    r.failed_steps = res.counters.failed_steps;
    r.linear_solves = res.counters.linear_solves;
    r.nonlinear_iterations = res.counters.nonlinear_iterations;
    r.factorizations = res.counters.factorizations;
    r.mass_drift = res.mass_drift;
    r.raw_mass_drift = res.raw_mass_drift;
    r.min_c = res.raw_min_c;
    c_out = std::move(res.c);
  } catch (const solvers::SolverError& e) {
    r.status = "refused";
    r.message = e.what();
  }
  return r;
}

inline std::vector<Row> work_precision(const std::vector<Scene>& scenes, const Config& cfg) {
  std::vector<Row> rows;
  const std::size_t nmax = *std::max_element(cfg.grid_sizes.begin(), cfg.grid_sizes.end());
  for (const Scene& sc : scenes) {
    // Fine reference for the short runs (its own error is reported by convergence()).
    const Problem pf = sc.make(nmax * cfg.ref_factor);
    const std::vector<double> fine =
        reference_run(pf, std::vector<double>(pf.cells(), 1.0), sc.t_short).c;
    for (std::size_t n : cfg.grid_sizes) {
      const Problem p = sc.make(n);
      const std::vector<double> c0(n, 1.0);
      const std::vector<double> steady = solvers::solve_steady(p, c0).c;
      const std::vector<double> same = reference_run(p, c0, sc.t_short).c;
      const std::vector<double> fine_here = restrict_to(fine, n);
      for (const std::string& m : solvers::transient_methods()) {
        for (double tol : cfg.tolerances) {
          for (const char* kind : {"long", "short"}) {
            const bool lng = std::string(kind) == "long";
            std::vector<double> c;
            Row r = run_one(p, c0, m, tol, lng ? sc.t_long : sc.t_short, cfg, c);
            r.scene = sc.name;
            r.kind = kind;
            if (r.status == "ok") {
              r.error = lng ? rel_l1(p, c, steady) : rel_l1(p, c, fine_here);
              r.error_time = lng ? r.error : rel_l1(p, c, same);
            }
            if (cfg.log) {
              char line[256];
              if (r.status == "ok")
                std::snprintf(line, sizeof line, "%s N=%zu %s rtol=%.0e %s: error %.3e, %.3e s, %ld steps",
                              sc.name.c_str(), n, m.c_str(), tol, kind, r.error, r.wall_s, r.steps);
              else
                std::snprintf(line, sizeof line, "%s N=%zu %s rtol=%.0e %s: refused: %.160s", sc.name.c_str(),
                              n, m.c_str(), tol, kind, r.message.c_str());
              cfg.log(line);
            }
            rows.push_back(r);
          }
        }
      }
    }
  }
  return rows;
}

/// Spatial convergence, and the error of the fine reference itself
/// (estimated as |ref(N_ref) − ref(N_ref/2)| / 3, second order), per scene.
inline std::vector<ConvRow> convergence(const std::vector<Scene>& scenes, const Config& cfg,
                                        std::vector<std::pair<std::string, double>>& ref_error) {
  std::vector<ConvRow> out;
  const std::size_t nmax = *std::max_element(cfg.conv_sizes.begin(), cfg.conv_sizes.end());
  const std::size_t nref = nmax * cfg.ref_factor;
  for (const Scene& sc : scenes) {
    const Problem pf = sc.make(nref), ph = sc.make(nref / 2);
    const auto fine = reference_run(pf, std::vector<double>(nref, 1.0), sc.t_short).c;
    const auto half = reference_run(ph, std::vector<double>(nref / 2, 1.0), sc.t_short).c;
    ref_error.emplace_back(sc.name, rel_l1(ph, restrict_to(fine, nref / 2), half) / 3.0);
    // Without an analytic profile, the steady reference is the SG steady state on the fine grid.
    const std::vector<double> steady_fine =
        sc.analytic ? std::vector<double>{} : solvers::solve_steady(pf, std::vector<double>(nref, 1.0)).c;
    std::vector<ConvRow> rows;
    for (std::size_t n : cfg.conv_sizes) {
      ConvRow r;
      r.scene = sc.name;
      r.n = n;
      const Problem p = sc.make(n);
      const std::vector<double> c0(n, 1.0);
      const auto steady = solvers::solve_steady(p, c0).c;
      if (sc.analytic) r.steady_error = rel_l1(p, steady, sc.analytic(p));
      else r.steady_error = rel_l1(p, steady, restrict_to(steady_fine, n));
      const auto tr = reference_run(p, c0, sc.t_short).c;
      r.transient_error = rel_l1(p, tr, restrict_to(fine, n));
      if (!rows.empty()) {
        r.steady_order = std::log2(rows.back().steady_error / r.steady_error);
        r.transient_order = std::log2(rows.back().transient_error / r.transient_error);
      }
      rows.push_back(r);
    }
    out.insert(out.end(), rows.begin(), rows.end());
  }
  return out;
}

}  // namespace segflux::bench
