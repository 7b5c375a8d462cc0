// "dopri5" and "rosenbrock4": Boost.Odeint back ends.
//
// dopri5: runge_kutta_dopri5 (5(4), FSAL) in odeint's controlled stepper, on
//   std::vector<double>. Explicit: its real stability interval is about
//   [−3.3, 0], so it needs dt ≲ 3.3/ρ(A) (ρ by Gershgorin), of the order of
//   the forward-Euler limit dz²/(2D); it refuses when that needs more than
//   max_steps steps (or more than max_wall_s at the measured cost per step).
// rosenbrock4: odeint's 4th-order L-stable Rosenbrock method (Shampine's
//   parameters) in its controller, with the analytic Jacobian A. odeint's
//   rosenbrock4 needs ublas vector/matrix types and factors a dense N×N matrix
//   each step, so it refuses above TransientOptions::rosenbrock4_max_cells.
// odeint exceptions (step-size adjustment failures) become SolverError.
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <exception>
#include <string>

#include "backend.hpp"

namespace segflux::solvers::detail {

namespace odeint = boost::numeric::odeint;

namespace {

// Controlled stepping loop shared by both: try_step until t_end, counting
// accepted and rejected steps, with the wall-time / max_steps guards.
template <class Try>
void controlled_loop(const char* method, double h, const TransientOptions& opt, Counters& k,
                     Monitor& mon, Try&& try_step) {
  double t = 0.0;
  try {
    while (t < opt.t_end) {
      mon.tick(t);
      mon.check_steps(k.steps + k.failed_steps, t);
      mon.project(t);
      double dt = std::min(h, opt.t_end - t);
      const bool last = (dt == opt.t_end - t);
      const double t_before = t;
      if (try_step(t, dt) == odeint::success) {
        ++k.steps;
        if (last) t = opt.t_end;  // exact end (t + dt may round below t_end)
        h = dt;                   // the controller's proposal for the next step
      } else {
        ++k.failed_steps;
        h = dt;
        if (!(h > 0) || t_before + h == t_before)
          throw SolverError(std::string(method) + ": step size underflow at t = " + std::to_string(t));
      }
    }
  } catch (const SolverError&) {
    throw;
  } catch (const std::exception& e) {
    throw SolverError(std::string(method) + ": odeint failed at t = " + std::to_string(t) + ": " +
                      e.what());
  }
}

double initial_step(const Tridiag& a, const std::vector<double>& c, const TransientOptions& opt,
                    double order) {
  if (opt.h0 > 0) return opt.h0;
  std::vector<double> f(c.size()), zero(c.size(), 0.0);
  a.apply(c.data(), f.data());
  const double nc = wrms(c, c, zero, opt.rtol, opt.atol), nf = wrms(f, c, zero, opt.rtol, opt.atol);
  return (nf > 0) ? 0.5 * std::pow(opt.rtol, 1.0 / order) * nc / nf : opt.t_end;
}

}  // namespace

void run_dopri5(const Problem& p, const Tridiag& a, std::vector<double>& c,
                const TransientOptions& opt, Counters& k, Monitor& mon) {
  const ExplicitLimits lim = explicit_limits(p, a);
  const double dt_stable = (lim.lambda_max > 0) ? 3.3 / lim.lambda_max : INFINITY;
  // Cost: 6 stages of a tridiagonal product plus odeint's vector algebra,
  // ~20 ns per cell and step plus ~0.5 µs overhead (bench machine, 2026).
  refuse_if_hopeless("dopri5", p, lim, dt_stable, 5e-7 + 2e-8 * static_cast<double>(c.size()), opt,
                     mon);
  using State = std::vector<double>;
  auto stepper = odeint::make_controlled(opt.atol, opt.rtol, odeint::runge_kutta_dopri5<State>());
  auto sys = [&](const State& x, State& dxdt, double) {
    a.apply(x.data(), dxdt.data());
    ++k.rhs_evals;
  };
  State dxdt(c.size());
  sys(c, dxdt, 0.0);
  controlled_loop("dopri5", std::min(initial_step(a, c, opt, 5.0), dt_stable), opt, k, mon,
                  [&](double& t, double& dt) { return stepper.try_step(sys, c, dxdt, t, dt); });
}

void run_rosenbrock4(const Problem&, const Tridiag& a, std::vector<double>& c,
                     const TransientOptions& opt, Counters& k, Monitor& mon) {
  const std::size_t n = c.size();
  if (n > opt.rosenbrock4_max_cells)
    throw SolverError("rosenbrock4: N = " + std::to_string(n) +
                      " cells exceeds rosenbrock4_max_cells = " +
                      std::to_string(opt.rosenbrock4_max_cells) +
                      " (odeint's rosenbrock4 factors a dense N x N matrix each step: O(N^3)); "
                      "use method \"implicit\" or \"cvode\"");
  using Vec = boost::numeric::ublas::vector<double>;
  using Mat = boost::numeric::ublas::matrix<double>;
  auto sys = [&](const Vec& x, Vec& dxdt, double) {
    a.apply(&x[0], &dxdt[0]);
    ++k.rhs_evals;
  };
  auto jac = [&](const Vec&, Mat& J, const double&, Vec& dfdt) {
    J.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0) J(i, i - 1) = a.lo[i];
      J(i, i) = a.di[i];
      if (i + 1 < n) J(i, i + 1) = a.up[i];
      dfdt[i] = 0.0;  // autonomous
    }
    ++k.jac_evals;
  };
  auto stepper = odeint::make_controlled<odeint::rosenbrock4<double>>(opt.atol, opt.rtol);
  Vec x(n);
  std::copy(c.begin(), c.end(), x.begin());
  controlled_loop("rosenbrock4", initial_step(a, c, opt, 4.0), opt, k, mon, [&](double& t, double& dt) {
    const auto r = stepper.try_step(std::make_pair(sys, jac), x, t, dt);
    k.linear_solves += 4;  // one LU, four stage solves per attempt
    return r;
  });
  std::copy(x.begin(), x.end(), c.begin());
}

}  // namespace segflux::solvers::detail
