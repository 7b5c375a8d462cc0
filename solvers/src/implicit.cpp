// "implicit": TR-BDF2 with an embedded error estimate, on the Thomas solve.
//
// TR-BDF2 (Bank et al., IEEE Trans. CAD 4 (1985) 436) written as the
// three-stage ESDIRK of Hosea & Shampine, Appl. Numer. Math. 20 (1996) 21,
// with γ = 2 − √2, d = γ/2, w = √2/4:
//     c = (0, γ, 1),  A = [0 0 0; d d 0; w w d],  b = (w, w, d)  (order 2, L-stable,
//     stiffly accurate: c_{n+1} is the last stage), b̂ = ((1−w)/3, (3w+1)/3, d/3) (order 3).
// For dc/dt = A c both implicit stages solve (I − d h A) Y = r with the same
// tridiagonal matrix (factored once per step size). The local error estimate
// e = h Σ (b_i − b̂_i) f_i is filtered as (I − d h A)^{-1} e (Hosea & Shampine §3)
// so it stays bounded on the stiff modes, and the step is accepted when its
// weighted RMS norm (weights 1/(atol + rtol |c|), as in SUNDIALS) is ≤ 1:
// The step tolerance is 300·rtol^{3/2}, not rtol (tolerance proportionality,
// below), so that the global error follows rtol: error/rtol ≈ 0.8–1.3 from
// rtol = 1e-6 to 1e-10 on the bench's chute and plane-shear scenes
// (`segflux bench solvers --cost`; before: 1.1 at 1e-6 growing to 720 at 1e-12).
// Step-size update h ← h · clamp(0.9 err^{−1/3}, 0.2, 5).
// Mass: each stage is a linear combination of the previous state and of A·(·),
// whose weighted column sums vanish (operator.hpp), so Σ h c is kept to round-off.
// Positivity is not guaranteed (the trapezoidal stage is not positive for
// large steps); see TransientOptions::clip_negative.
#include <algorithm>
#include <cmath>
#include <limits>

#include "backend.hpp"

namespace segflux::solvers::detail {

namespace {
const double kEps = std::numeric_limits<double>::epsilon();
const double kTolScale = 300.0;  // global error ≈ 1.0–1.3 rtol on the chute and plane-shear scenes (bench --cost)
}  // namespace

void run_implicit(const Problem&, const Tridiag& a, std::vector<double>& c,
                  const TransientOptions& opt, Counters& k, Monitor& mon) {
  const std::size_t n = c.size();
  const double gam = 2.0 - std::sqrt(2.0), d = gam / 2.0, w = std::sqrt(2.0) / 4.0;
  const double bh1 = (1.0 - w) / 3.0, bh2 = (3.0 * w + 1.0) / 3.0, bh3 = d / 3.0;
  const double e1 = w - bh1, e2 = w - bh2, e3 = d - bh3;

  std::vector<double> f0(n), y2(n), f2(n), y3(n), f3(n), r(n), est(n);
  ShiftedSolver solver(a);
  a.apply(c.data(), f0.data());
  ++k.rhs_evals;
  k.jac_evals = 1;  // A is the Jacobian, built once

  // Tolerance proportionality (Shampine, Numerical Solution of ODEs, 1994, §9):
  // a local error per step of tol gives a global error ∝ tol^{2/3} for this
  // 2nd-order pair, so the step is controlled with tol = kTolScale·rtol^{3/2}
  // (global error ∝ rtol), floored at 10 ε, below which the estimate is round-off (so at
  // rtol = 1e-12 the global error is ≈ 10–20 rtol).
  const double tol = std::max(std::min(opt.rtol, kTolScale * std::pow(opt.rtol, 1.5)), 10 * kEps);
  const double atol = opt.atol * tol / opt.rtol;
  double h = opt.h0;
  if (!(h > 0)) {
    // Time scale τ = ‖c‖/‖A c‖ in the error weights; a 2nd-order step of
    // τ·rtol^{1/3} has a local error of order rtol.
    std::vector<double> zero(n, 0.0);
    const double nc = wrms(c, c, zero, tol, atol);
    const double nf = wrms(f0, c, zero, tol, atol);
    h = (nf > 0) ? 0.5 * std::cbrt(tol) * nc / nf : opt.t_end;
  }
  double t = 0.0;
  while (t < opt.t_end) {
    mon.tick(t);
    mon.check_steps(k.steps + k.failed_steps, t);
    h = std::min(h, opt.t_end - t);
    // Do not leave a sliver to the end: stretch the step by up to 10 %.
    if (t + 1.1 * h >= opt.t_end) h = opt.t_end - t;
    solver.factor(d * h);
    ++k.factorizations;
    for (std::size_t i = 0; i < n; ++i) r[i] = c[i] + d * h * f0[i];
    solver.solve(r.data(), y2.data());
    a.apply(y2.data(), f2.data());
    for (std::size_t i = 0; i < n; ++i) r[i] = c[i] + w * h * (f0[i] + f2[i]);
    solver.solve(r.data(), y3.data());
    a.apply(y3.data(), f3.data());
    for (std::size_t i = 0; i < n; ++i) r[i] = h * (e1 * f0[i] + e2 * f2[i] + e3 * f3[i]);
    solver.solve(r.data(), est.data());
    k.rhs_evals += 2;
    k.linear_solves += 3;
    const double err = wrms(est, c, y3, tol, atol);
    const bool ok = err <= 1.0 && std::isfinite(err);
    double fac = (err > 0) ? 0.9 * std::pow(err, -1.0 / 3.0) : 5.0;
    if (!std::isfinite(fac)) fac = 0.2;
    if (ok) {
      t = (h == opt.t_end - t) ? opt.t_end : t + h;
      c.swap(y3);
      f0.swap(f3);
      ++k.steps;
      h *= std::clamp(fac, 0.2, 5.0);
    } else {
      ++k.failed_steps;
      h *= std::clamp(fac, 0.2, 0.9);
      if (!(h > 0) || t + h == t) {
        throw SolverError("implicit: step size underflow (h = " + std::to_string(h) +
                          " s) at t = " + std::to_string(t) + "; error norm " +
                          std::to_string(err));
      }
    }
  }
}

}  // namespace segflux::solvers::detail
