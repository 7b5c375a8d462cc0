#pragma once
// Drag on an intruder moving across the flow and self-diffusivity of the bulk.
//   F_d = −ξ v,  ξ = C_d(R, I) · η_eff,  η_eff = μ P / γ̇   (2D: η_eff in kg/s, C_d dimensionless)
//   D   = a(I) γ̇ d²
// C_d and a come from the LawSet's `drag` and `diffusivity` tables. Provisional
// defaults (until the DEM calibrates them; see default_law_set()): C_d = 3π and
// a = 0.04, documented with their sources in laws/law_set.hpp
// (kProvisionalDragCd, kProvisionalDiffusivityA).
#include "segflux/laws/table.hpp"

namespace segflux::drag {

/// ξ = C_d μ P / γ̇ [kg/s]. γ̇ = 0 gives +inf (no flow: the grain cannot move).
constexpr double friction_coefficient(double C_d, double mu, double P, double gammadot) noexcept {
  return gammadot > 0.0 ? C_d * mu * P / gammadot : __builtin_inf();
}

/// D = a γ̇ d² [m²/s].
constexpr double diffusivity(double a, double gammadot, double d) noexcept {
  return a * gammadot * d * d;
}

/// Segregation velocity w = F_net / ξ = F_net γ̇ / (C_d μ P) [m/s]; 0 when γ̇ = 0.
constexpr double segregation_velocity(double F_net, double C_d, double mu, double P,
                                      double gammadot) noexcept {
  return gammadot > 0.0 ? F_net * gammadot / (C_d * mu * P) : 0.0;
}

}  // namespace segflux::drag
