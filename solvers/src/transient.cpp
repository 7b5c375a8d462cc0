// integrate(): dispatch to the back ends by name, and what they share.
#include "segflux/solvers/transient.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "backend.hpp"
#include "sum.hpp"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace segflux::solvers {

const std::vector<std::string>& transient_methods() {
  static const std::vector<std::string> names{"implicit", "cvode", "arkode-imex", "dopri5",
                                              "rosenbrock4", "expm"};
  return names;
}

namespace detail {

/// Flush-to-zero and denormals-are-zero (x86 MXCSR bits 15 and 6) while a back
/// end runs, restored after. Where a region empties, c falls to 1e-300 and
/// below and products with it become subnormal, ~100× slower per operation
/// on x86: measured, CVODE at N = 2000 on the chute spent 43 % of its time in
/// one weighted-norm loop over such values. Values below 2.2e-308 are far
/// below any atol; the guarantees of integrate() are unchanged.
class FlushSubnormals {
 public:
#if defined(__SSE2__)
  FlushSubnormals() : old_(_mm_getcsr()) { _mm_setcsr(old_ | 0x8040u); }
  ~FlushSubnormals() { _mm_setcsr(old_); }

 private:
  unsigned old_;
#endif
};

std::string limits_text(const Problem& p, const ExplicitLimits& lim) {
  const auto cz = [&](std::size_t f) { return 0.5 * (p.faces[f + 2] - p.faces[f]); };
  std::ostringstream os;
  os.precision(3);
  os << "the explicit stability limit is ";
  if (std::isfinite(lim.dt_diffusion))
    os << "dt <= dz^2/(2D) = " << lim.dt_diffusion << " s (interior face " << lim.face_diffusion
       << ", dz = " << cz(lim.face_diffusion) << " m, D = " << p.D[lim.face_diffusion] << " m^2/s)";
  if (std::isfinite(lim.dt_cfl))
    os << (std::isfinite(lim.dt_diffusion) ? " and " : "") << "the advective CFL dt <= dz/|w| = "
       << lim.dt_cfl << " s (interior face " << lim.face_cfl << ", w = " << p.w[lim.face_cfl]
       << " m/s)";
  return os.str();
}

void refuse_if_hopeless(const std::string& method, const Problem& p, const ExplicitLimits& lim,
                        double dt_stable, double seconds_per_step, const TransientOptions& opt,
                        Monitor& mon) {
  mon.set_explicit(limits_text(p, lim));
  if (!(dt_stable > 0) || std::isinf(dt_stable)) return;
  const double steps = opt.t_end / dt_stable;
  const double wall = steps * seconds_per_step;
  if (steps <= static_cast<double>(opt.max_steps) && wall <= opt.max_wall_s) return;
  std::ostringstream os;
  os.precision(3);
  os << method << ": refusing a stiff problem: " << limits_text(p, lim) << "; stable step of "
     << method << " ~ " << dt_stable << " s, so t_end = " << opt.t_end << " s needs ~" << steps
     << " steps";
  if (steps > static_cast<double>(opt.max_steps)) os << " > max_steps = " << opt.max_steps;
  else os << " (~" << wall << " s > max_wall_s = " << opt.max_wall_s << " s)";
  os << "; use method \"implicit\" or \"cvode\"";
  throw SolverError(os.str());
}

}  // namespace detail

TransientResult integrate(const Problem& p, const std::vector<double>& c0,
                          const std::string& method, const TransientOptions& opt) {
  const auto& names = transient_methods();
  if (std::find(names.begin(), names.end(), method) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument("solvers::integrate: unknown method \"" + method +
                                "\"; known: " + list);
  }
  p.validate();
  const std::size_t n = p.cells();
  if (c0.size() != n)
    throw std::invalid_argument("solvers::integrate: c0 has " + std::to_string(c0.size()) +
                                " entries, the problem has " + std::to_string(n) + " cells");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(c0[i]) || c0[i] < 0) {
      std::ostringstream os;
      os << "solvers::integrate: c0[" << i << "] = " << c0[i] << ": must be finite and >= 0";
      throw std::invalid_argument(os.str());
    }
  auto bad_opt = [&](const char* key, double v, const char* why) {
    std::ostringstream os;
    os << "solvers::integrate: TransientOptions." << key << " = " << v << ": " << why;
    throw std::invalid_argument(os.str());
  };
  if (!(opt.t_end >= 0) || !std::isfinite(opt.t_end)) bad_opt("t_end", opt.t_end, "must be finite and >= 0");
  if (!(opt.rtol > 0) || opt.rtol >= 1) bad_opt("rtol", opt.rtol, "must be in (0, 1)");
  if (!(opt.atol > 0) || !std::isfinite(opt.atol)) bad_opt("atol", opt.atol, "must be finite and > 0");
  if (!(opt.max_wall_s > 0)) bad_opt("max_wall_s", opt.max_wall_s, "must be > 0");
  if (opt.max_steps <= 0) bad_opt("max_steps", static_cast<double>(opt.max_steps), "must be > 0");
  if (!(opt.h0 >= 0) || !std::isfinite(opt.h0)) bad_opt("h0", opt.h0, "must be finite and >= 0");

  TransientResult r;
  r.method = method;
  r.c = c0;
  const double m0 = mass(p, c0);
  detail::Monitor mon(method, opt);
  // One cell or t_end = 0: nothing moves (zero-flux walls); no library is called.
  if (n > 1 && opt.t_end > 0) {
    const detail::Tridiag a = detail::build_operator(p);
    const detail::FlushSubnormals ftz;
    if (method == "implicit") detail::run_implicit(p, a, r.c, opt, r.counters, mon);
    else if (method == "cvode") detail::run_cvode(p, a, r.c, opt, r.counters, mon);
    else if (method == "arkode-imex") detail::run_arkode_imex(p, r.c, opt, r.counters, mon);
    else if (method == "dopri5") detail::run_dopri5(p, a, r.c, opt, r.counters, mon);
    else if (method == "rosenbrock4") detail::run_rosenbrock4(p, a, r.c, opt, r.counters, mon);
    else detail::run_expm(p, a, r.c, opt, r.counters, mon);
  }
  r.t_reached = opt.t_end;
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(r.c[i])) {
      std::ostringstream os;
      os << method << ": non-finite c[" << i << "] = " << r.c[i] << " at t_end = " << opt.t_end;
      throw SolverError(os.str());
    }
  r.raw_min_c = *std::min_element(r.c.begin(), r.c.end());
  r.raw_mass_drift = (m0 > 0) ? std::fabs(mass(p, r.c) - m0) / m0 : std::fabs(mass(p, r.c));
  if (opt.clip_negative && r.raw_min_c < 0) {
    detail::NeumaierSum neg;
    for (std::size_t i = 0; i < n; ++i)
      if (r.c[i] < 0) {
        neg.add(-r.c[i] * (p.faces[i + 1] - p.faces[i]));
        r.c[i] = 0.0;
      }
    r.clipped_mass = (m0 > 0) ? neg.value() / m0 : neg.value();
  }
  // Projection onto the linear invariants: each connected region (between
  // plug faces, D = w = 0, where no method moves mass) is rescaled to the
  // mass it had in c0. This removes the round-off drift and the mass added by
  // clipping; the relative change is raw_mass_drift + clipped_mass.
  std::size_t s0 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + 1 < n && !(p.D[i] == 0 && p.w[i] == 0)) continue;
    detail::NeumaierSum before, after;
    for (std::size_t j = s0; j <= i; ++j) {
      const double h = p.faces[j + 1] - p.faces[j];
      before.add(c0[j] * h);
      after.add(r.c[j] * h);
    }
    if (after.value() > 0 && i > s0)
      for (std::size_t j = s0; j <= i; ++j) r.c[j] *= before.value() / after.value();
    s0 = i + 1;
  }
  r.min_c = *std::min_element(r.c.begin(), r.c.end());
  const double m1 = mass(p, r.c);
  r.mass_drift = (m0 > 0) ? std::fabs(m1 - m0) / m0 : std::fabs(m1);
  r.wall_s = mon.elapsed();
  if (opt.progress) opt.progress(opt.t_end, opt.t_end);
  return r;
}

std::vector<TransientResult> integrate_at(const Problem& p, const std::vector<double>& c0,
                                          const std::string& method, const std::vector<double>& times,
                                          const TransientOptions& opt) {
  for (std::size_t k = 0; k < times.size(); ++k)
    if (!(times[k] > (k ? times[k - 1] : 0.0)) || !std::isfinite(times[k])) {
      std::ostringstream os;
      os << "solvers::integrate_at: times[" << k << "] = " << times[k]
         << ": the output times must be finite, > 0 and strictly increasing";
      throw std::invalid_argument(os.str());
    }
  std::vector<TransientResult> out;
  out.reserve(times.size());
  TransientOptions o = opt;
  const std::vector<double>* c = &c0;
  double t = 0.0;
  for (double tk : times) {
    o.t_end = tk - t;
    out.push_back(integrate(p, *c, method, o));
    out.back().t_reached = tk;
    c = &out.back().c;
    t = tk;
  }
  return out;
}

}  // namespace segflux::solvers
