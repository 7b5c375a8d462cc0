#include "operator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace segflux::solvers::detail {

void Tridiag::apply(const double* x, double* y) const {
  const std::size_t n = size();
  double left = 0.0;  // J_{−1/2} = 0: zero-flux wall
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double right = fa[i] * x[i] - fb[i] * x[i + 1];
    y[i] = (left - right) * inv_h[i];
    left = right;
  }
  y[n - 1] = left * inv_h[n - 1];
}

Tridiag build_operator(const Problem& p, Part part) {
  const std::size_t n = p.cells();
  Tridiag t;
  t.lo.assign(n, 0.0);
  t.di.assign(n, 0.0);
  t.up.assign(n, 0.0);
  t.fa.assign(n, 0.0);
  t.fb.assign(n, 0.0);
  t.inv_h.resize(n);
  for (std::size_t i = 0; i < n; ++i) t.inv_h[i] = 1.0 / (p.faces[i + 1] - p.faces[i]);
  for (std::size_t f = 0; f + 1 < n; ++f) {
    const double hl = p.faces[f + 1] - p.faces[f], hr = p.faces[f + 2] - p.faces[f + 1];
    SgWeights s = sg_weights(p.w[f], p.D[f], 0.5 * (hl + hr));
    const double m = std::min(s.a, s.b);
    if (part == Part::advection) {
      s.a -= m;
      s.b -= m;
    } else if (part == Part::diffusion) {
      s.a = s.b = m;
    }
    t.fa[f] = s.a;
    t.fb[f] = s.b;
    // Face f takes a·c_f out of cell f and b·c_{f+1} out of cell f+1.
    t.di[f] -= s.a / hl;
    t.up[f] = s.b / hl;
    t.lo[f + 1] = s.a / hr;
    t.di[f + 1] -= s.b / hr;
  }
  return t;
}

void ShiftedSolver::factor(double g) {
  const std::size_t n = a_.size();
  g_ = g;
  // Forward elimination of M = I − gA: m_i = 1 − g di_i, l_i = −g lo_i, u_i = −g up_i.
  double piv = 1.0 - g * a_.di[0];
  dinv_[0] = 1.0 / piv;
  cp_[0] = (n > 1) ? -g * a_.up[0] * dinv_[0] : 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    piv = (1.0 - g * a_.di[i]) - (-g * a_.lo[i]) * cp_[i - 1];
    dinv_[i] = 1.0 / piv;
    cp_[i] = (i + 1 < n) ? -g * a_.up[i] * dinv_[i] : 0.0;
  }
}

void ShiftedSolver::solve(const double* r, double* x) const {
  const std::size_t n = a_.size();
  x[0] = r[0] * dinv_[0];
  for (std::size_t i = 1; i < n; ++i) x[i] = (r[i] + g_ * a_.lo[i] * x[i - 1]) * dinv_[i];
  for (std::size_t i = n - 1; i-- > 0;) x[i] -= cp_[i] * x[i + 1];
}

ExplicitLimits explicit_limits(const Problem& p, const Tridiag& a) {
  ExplicitLimits l;
  l.dt_diffusion = l.dt_cfl = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f + 1 < p.cells(); ++f) {
    const double dz = 0.5 * (p.faces[f + 2] - p.faces[f]);
    if (p.D[f] > 0) {
      const double t = dz * dz / (2 * p.D[f]);
      if (t < l.dt_diffusion) {
        l.dt_diffusion = t;
        l.face_diffusion = f;
      }
    }
    if (p.w[f] != 0) {
      const double t = dz / std::fabs(p.w[f]);
      if (t < l.dt_cfl) {
        l.dt_cfl = t;
        l.face_cfl = f;
      }
    }
  }
  for (std::size_t i = 0; i < a.size(); ++i)
    l.lambda_max = std::max(l.lambda_max, std::fabs(a.di[i]) + a.lo[i] + a.up[i]);
  return l;
}

}  // namespace segflux::solvers::detail
