#pragma once
// What every transient back end shares (internal to solvers/): the wall-clock
// guard and progress throttle, the weighted RMS norm, the refusal of explicit
// methods, and the final bookkeeping of TransientResult.
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "operator.hpp"
#include "segflux/solvers/transient.hpp"

namespace segflux::solvers::detail {

class Monitor {
 public:
  Monitor(std::string method, const TransientOptions& opt)
      : method_(std::move(method)), opt_(opt), start_(clock::now()), last_(start_) {}
  /// Throws SolverError when max_wall_s is exceeded; calls progress at most every 0.1 s.
  void tick(double t) {
    const auto now = clock::now();
    const double wall = std::chrono::duration<double>(now - start_).count();
    if (wall > opt_.max_wall_s)
      throw SolverError(method_ + ": wall time " + std::to_string(wall) + " s exceeds max_wall_s = " +
                        std::to_string(opt_.max_wall_s) + " s at t = " + std::to_string(t) +
                        " of t_end = " + std::to_string(opt_.t_end) +
                        (method_ == "implicit" || method_ == "cvode"
                             ? std::string()
                             : "; for a stiff problem use method \"implicit\" or \"cvode\""));
    if (opt_.progress && std::chrono::duration<double>(now - last_).count() >= 0.1) {
      last_ = now;
      opt_.progress(t, opt_.t_end);
    }
  }
  /// For a method whose step is capped by a stability limit (explicit parts),
  /// the wall time to t_end can be extrapolated linearly: after 0.25 s, refuse
  /// when the projection exceeds max_wall_s. `limits` names the limits.
  void set_explicit(std::string limits) {
    explicit_ = true;
    limits_ = std::move(limits);
  }
  void project(double t) const {
    if (!explicit_ || !(t > 0)) return;
    const double wall = elapsed();
    if (wall < 0.25) return;
    const double projected = wall * opt_.t_end / t;
    if (projected > opt_.max_wall_s)
      throw SolverError(method_ + ": refusing: after " + std::to_string(wall) + " s at t = " +
                        std::to_string(t) + " the run to t_end = " + std::to_string(opt_.t_end) +
                        " would take ~" + std::to_string(projected) + " s > max_wall_s = " +
                        std::to_string(opt_.max_wall_s) + " s; " + limits_ +
                        "; use method \"implicit\" or \"cvode\"");
  }
  void check_steps(long steps, double t) const {
    if (steps > opt_.max_steps)
      throw SolverError(method_ + ": max_steps = " + std::to_string(opt_.max_steps) +
                        " reached at t = " + std::to_string(t) + " of t_end = " +
                        std::to_string(opt_.t_end));
  }
  double elapsed() const { return std::chrono::duration<double>(clock::now() - start_).count(); }

 private:
  using clock = std::chrono::steady_clock;
  std::string method_;
  const TransientOptions& opt_;
  clock::time_point start_, last_;
  bool explicit_ = false;
  std::string limits_;
};

/// "the explicit stability limit is dt <= dz^2/(2D) = … and the advective CFL dt <= dz/|w| = …"
std::string limits_text(const Problem& p, const ExplicitLimits& lim);

/// SUNDIALS-style weighted RMS norm of e with weights 1/(atol + rtol·max(|a|, |b|)).
inline double wrms(const std::vector<double>& e, const std::vector<double>& a,
                   const std::vector<double>& b, double rtol, double atol) {
  double s = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const double q = e[i] / (atol + rtol * std::max(std::fabs(a[i]), std::fabs(b[i])));
    s += q * q;
  }
  return std::sqrt(s / static_cast<double>(e.size()));
}

/// Refuses (SolverError) when an explicit method would need more than
/// max_steps steps, or an estimated wall time beyond max_wall_s, to reach
/// t_end. dt_stable: the method's stable step for this operator.
void refuse_if_hopeless(const std::string& method, const Problem& p, const ExplicitLimits& lim,
                        double dt_stable, double seconds_per_step, const TransientOptions& opt,
                        Monitor& mon);

// Back ends (implicit.cpp, sundials.cpp, odeint.cpp, expm.cpp): integrate c in place
// from 0 to opt.t_end and fill the counters.
void run_implicit(const Problem& p, const Tridiag& a, std::vector<double>& c,
                  const TransientOptions& opt, Counters& k, Monitor& mon);
void run_cvode(const Problem& p, const Tridiag& a, std::vector<double>& c,
               const TransientOptions& opt, Counters& k, Monitor& mon);
void run_arkode_imex(const Problem& p, std::vector<double>& c, const TransientOptions& opt,
                     Counters& k, Monitor& mon);
void run_dopri5(const Problem& p, const Tridiag& a, std::vector<double>& c,
                const TransientOptions& opt, Counters& k, Monitor& mon);
void run_expm(const Problem& p, const Tridiag& a, std::vector<double>& c, const TransientOptions& opt,
              Counters& k, Monitor& mon);
void run_rosenbrock4(const Problem& p, const Tridiag& a, std::vector<double>& c,
                     const TransientOptions& opt, Counters& k, Monitor& mon);

}  // namespace segflux::solvers::detail
