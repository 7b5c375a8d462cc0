#pragma once
// Segregation force on one large intruder in a dense sheared granular flow,
// Guillard, Forterre & Pouliquen, J. Fluid Mech. 807 R1 (2016), eq. (3.3):
//
//   F_seg = −(π d_c²/4) [ F(μ, d_c/d) ∂P/∂z + G(μ, d_c/d) ∂|τ|/∂z ]
//
// 2D, unit depth (docs/units.md "Unit depth"): P and τ are forces per unit length (quoted
// in Pa), so ∂P/∂z is in N/m², π d_c²/4 in m² and F_seg in N. z is the coordinate
// across the shear; F_seg > 0 points to +z. Pure function of local state: no
// table lookup happens here, the caller passes F and G already evaluated.
#include <numbers>

namespace segflux::laws {

struct SegregationForce {
  double pressure_term;  ///< −(π d_c²/4) F ∂P/∂z   [N]
  double shear_term;     ///< −(π d_c²/4) G ∂|τ|/∂z [N]
  double total;          ///< sum of both terms      [N]
};

/// Eq. (3.3) with F and G already evaluated at the local (μ, d_c/d).
/// dc: intruder diameter [m]; dPdz, dabstau_dz: gradients of P and |τ| [Pa/m].
constexpr SegregationForce segregation_force(double F, double G, double dc, double dPdz,
                                             double dabstau_dz) noexcept {
  const double area = std::numbers::pi * dc * dc / 4.0;
  const double p = -area * F * dPdz;
  const double s = -area * G * dabstau_dz;
  return {p, s, p + s};
}

/// Weight of an intruder of the bulk's density, along z: m_c g_z with m_c = ρ π d_c²/4.
constexpr double intruder_weight_z(double rho, double dc, double gz) noexcept {
  return rho * std::numbers::pi * dc * dc / 4.0 * gz;
}

}  // namespace segflux::laws
