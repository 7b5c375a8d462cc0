#pragma once
// Cost bench of the transient back ends (header-only, used by `segflux bench
// solvers --cost`): in-solver wall time per call against the error at t_end, on
// given scenes and grid sizes, and the problems themselves as text for the scipy
// comparison (bench/solvers/scipy_bdf.py reads them).
//
// Reference: "expm" at rtol = 1e-13, atol = 1e-16 (its coarse rule alone meets
// that; the returned fine rule is ~1e-15), checked against CVODE at rtol 1e-12
// (their difference is reported as ref_check). Errors: relative L1 (rel_l1).
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "work_precision.hpp"

namespace segflux::bench {

struct CostRow {
  std::string scene, method, kind;
  std::size_t n = 0;
  double t_end = 0, rtol = 0, atol = 0, error = NAN, wall_s = NAN, ref_check = NAN;
  long steps = 0, linear_solves = 0, nonlinear_iterations = 0, factorizations = 0;
  std::string status = "ok";
};

struct CostConfig {
  std::vector<std::size_t> sizes{200, 400, 2000};
  std::vector<double> tolerances{1e-4, 1e-6, 1e-8, 1e-10, 1e-12};
  double atol_factor = 1e-3;  ///< atol = atol_factor · rtol, as the work–precision bench
  int repeats = 5;            ///< wall time = minimum over repeats
  std::string export_dir;     ///< if not empty: DIR/<scene>_<kind>_<N>.txt
};

/// The methods of the cost table: every back end except rosenbrock4 (dense) and
/// dopri5/arkode-imex (explicit: refused or slow on these grids), plus CVODE
/// with its band linear solver ("cvode-band", the path before the tridiagonal one).
inline std::vector<std::string> cost_methods() { return {"expm", "cvode", "cvode-band", "implicit"}; }

inline void export_problem(const std::string& path, const Problem& p, const std::vector<double>& c0,
                           double t_end, const std::vector<double>& ref) {
  std::ofstream f(path);
  f.precision(17);
  auto line = [&](const char* name, const std::vector<double>& v) {
    f << name;
    for (double x : v) f << ' ' << x;
    f << '\n';
  };
  f << "t_end " << t_end << '\n';
  line("faces", p.faces);
  line("w", p.w);
  line("D", p.D);
  line("c0", c0);
  line("reference", ref);
}

inline std::vector<CostRow> cost(const std::vector<Scene>& scenes, const CostConfig& cfg) {
  std::vector<CostRow> rows;
  for (const Scene& sc : scenes)
    for (std::size_t n : cfg.sizes)
      for (const char* kind : {"short", "long"}) {
        const Problem p = sc.make(n);
        const std::vector<double> c0(n, 1.0);
        const double t_end = std::string(kind) == "long" ? sc.t_long : sc.t_short;
        solvers::TransientOptions ro;
        ro.t_end = t_end;
        ro.rtol = 1e-13;
        ro.atol = 1e-16;
        const auto ref = solvers::integrate(p, c0, "expm", ro).c;
        ro.rtol = 1e-12;
        ro.atol = 1e-15;
        const double check = rel_l1(p, solvers::integrate(p, c0, "cvode", ro).c, ref);
        if (!cfg.export_dir.empty())
          export_problem(cfg.export_dir + "/" + sc.name + "_" + kind + "_" + std::to_string(n) + ".txt", p, c0,
                         t_end, ref);
        for (const std::string& m : cost_methods())
          for (double tol : cfg.tolerances) {
            CostRow r;
            r.scene = sc.name;
            r.method = m;
            r.kind = kind;
            r.n = n;
            r.t_end = t_end;
            r.rtol = tol;
            r.atol = cfg.atol_factor * tol;
            r.ref_check = check;
            solvers::TransientOptions o;
            o.t_end = t_end;
            o.rtol = tol;
            o.atol = r.atol;
            o.max_wall_s = 20;
            o.cvode_band = (m == "cvode-band");
            const std::string method = (m == "cvode-band") ? "cvode" : m;
            try {
              solvers::TransientResult res;
              double best = INFINITY;
              for (int k = 0; k < cfg.repeats; ++k) {
                res = solvers::integrate(p, c0, method, o);
                best = std::min(best, res.wall_s);
                if (res.wall_s > 0.5) break;
              }
              r.wall_s = best;
              r.error = rel_l1(p, res.c, ref);
              r.steps = res.counters.steps;
              r.linear_solves = res.counters.linear_solves;
              r.nonlinear_iterations = res.counters.nonlinear_iterations;
              r.factorizations = res.counters.factorizations;
            } catch (const solvers::SolverError& e) {
              r.status = "refused";
            }
            rows.push_back(r);
          }
      }
  return rows;
}

}  // namespace segflux::bench
