#pragma once
// The 1D advection–diffusion problem the solvers see. They know nothing of grains:
//
//   ∂c/∂t + ∂J/∂z = 0,  J = c w − D ∂c/∂z,  J = 0 at z = faces.front() and faces.back().
//
// Finite volumes: N cells between N+1 faces (non-uniform allowed); c is the cell
// average; w and D are given at the N−1 interior faces. The face flux is the
// Scharfetter–Gummel (exponentially fitted) flux (docs/numerics.md, "Finite volumes and
// the Scharfetter–Gummel flux"):
//   J_{i+1/2} = (D/Δ)[B(−Pe) c_i − B(Pe) c_{i+1}],  B(x) = x/(eˣ−1),  Pe = wΔ/D,
// Δ = distance between the cell centres; D = w = 0 gives J = 0 (a plug face).
#include <cstddef>
#include <vector>

namespace segflux::solvers {

struct Problem {
  std::vector<double> faces;  ///< N+1 strictly increasing face positions [m]
  std::vector<double> w;      ///< N−1 interior-face velocities [m/s]
  std::vector<double> D;      ///< N−1 interior-face diffusivities [m²/s], ≥ 0

  std::size_t cells() const { return faces.size() - 1; }
  std::vector<double> centres() const;
  std::vector<double> widths() const;
  /// Throws std::invalid_argument naming the array, index and value
  /// (NaN, D < 0, w ≠ 0 where D = 0 is allowed: pure upwind face).
  void validate() const;
};

/// B(x) = x/(eˣ − 1), stable at 0 (series) and for |x| large (no overflow).
double bernoulli(double x) noexcept;

/// SG face flux between cells with values cl (left) and cr (right) across a
/// face with velocity w, diffusivity D and centre distance dz.
double sg_flux(double w, double D, double dz, double cl, double cr) noexcept;

/// The two non-negative weights of the SG flux, J = a·c_left − b·c_right:
///   a = (D/dz) B(−Pe),  b = (D/dz) B(Pe),  so a − b = w and a/b = e^Pe.
/// D = 0 (or Pe overflowing) gives first-order upwind, a = max(w,0), b = max(−w,0);
/// D = w = 0 gives a = b = 0 (a plug face: no exchange).
struct SgWeights {
  double a = 0.0;
  double b = 0.0;
};
SgWeights sg_weights(double w, double D, double dz) noexcept;

/// Σ c_i Δz_i.
double mass(const Problem& p, const std::vector<double>& c);

}  // namespace segflux::solvers
