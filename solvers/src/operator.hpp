#pragma once
// The semi-discrete SG operator dc/dt = A c as three diagonals, shared by all
// transient back ends (internal to solvers/).
//
// With J_{i+1/2} = a_i c_i − b_i c_{i+1} (problem.hpp) and cell widths h_i,
//   dc_i/dt = −(J_{i+1/2} − J_{i−1/2})/h_i
//           = [a_{i−1} c_{i−1} − (a_i + b_{i−1}) c_i + b_i c_{i+1}] / h_i,
// so lo_i = a_{i−1}/h_i ≥ 0, up_i = b_i/h_i ≥ 0, di_i = −(a_i + b_{i−1})/h_i, and
// Σ_i h_i (A c)_i = 0 term by term: every linear one-step or multistep method
// conserves the discrete mass Σ h_i c_i up to round-off.
#include <cstddef>
#include <vector>

#include "segflux/solvers/problem.hpp"

namespace segflux::solvers::detail {

struct Tridiag {
  std::vector<double> lo, di, up;  ///< lo[0] and up[n−1] are 0
  std::vector<double> fa, fb;      ///< face weights: J_f = fa_f x_f − fb_f x_{f+1}
  std::vector<double> inv_h;       ///< 1/h_i
  std::size_t size() const { return di.size(); }
  /// y = A x in flux form, y_i = (J_{i−1} − J_i)/h_i: each face flux is computed
  /// once and enters both its cells, so Σ h_i y_i telescopes to round-off of y
  /// even when D/Δz² is 1e10 and the fluxes cancel (the row form would not).
  void apply(const double* x, double* y) const;
};

/// Which part of the SG flux to keep: the whole, its upwind-advection part
/// (a − m, b − m with m = min(a, b)), or the remaining symmetric diffusion
/// (m, m; m = (D/Δ)·B(|Pe|) ≥ 0). The two parts add up to the whole exactly.
enum class Part { whole, advection, diffusion };

Tridiag build_operator(const Problem& p, Part part = Part::whole);

/// Solves (I − g·A) x = r by the Thomas algorithm. I − gA (g ≥ 0) is an
/// M-matrix whose columns, weighted by h, are diagonally dominant, so
/// elimination without pivoting is stable. factor() once per g, then solve().
class ShiftedSolver {
 public:
  explicit ShiftedSolver(const Tridiag& a) : a_(a), cp_(a.size()), dinv_(a.size()) {}
  void factor(double g);
  void solve(const double* r, double* x) const;
  double shift() const { return g_; }

 private:
  const Tridiag& a_;
  std::vector<double> cp_, dinv_;
  double g_ = -1.0;
};

/// Stability numbers of the explicit methods.
struct ExplicitLimits {
  double dt_diffusion = 0;  ///< min over faces of Δz²/(2D) (∞ if no diffusion)
  double dt_cfl = 0;        ///< min over faces of Δz/|w| (∞ if no advection)
  double lambda_max = 0;    ///< Gershgorin bound on the spectral radius of A
  std::size_t face_diffusion = 0, face_cfl = 0;  ///< where the minima sit
};
ExplicitLimits explicit_limits(const Problem& p, const Tridiag& a);

}  // namespace segflux::solvers::detail
