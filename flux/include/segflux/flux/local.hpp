#pragma once
// Cell-by-cell evaluation of the segregation law from local state: what a
// continuum code (or a scene of ours) calls at each point.
//
//   I      = γ̇ d / √(P/ρ)
//   F_seg  = −(π d_c²/4)[F(μ,R) ∂P/∂z + G(μ,R) ∂|τ|/∂z]       (GFP 2016 eq. 3.3)
//   F_net  = F_seg + m_c g_z,   m_c = ρ π d_c²/4
//   w      = F_net γ̇ / (C_d(I,R) μ P)                         (drag/drag.hpp)
//   D      = a(I) γ̇ d²
// A term whose gradient is exactly zero does not look up its table, so a state
// without a shear-stress gradient needs no G table. γ̇ = 0 (plug) gives w = D = 0
// and does not evaluate F, G (the law is not valid there); F_seg is then NaN.
#include "segflux/laws/law_set.hpp"

namespace segflux::flux {

struct Grain {
  double d = 1.5e-3;    ///< bulk mean diameter [m]
  double dc = 6.0e-3;   ///< intruder (large grain) diameter [m]
  double rho = 2500.0;  ///< grain density [kg/m³]
  double ratio() const { return dc / d; }
};

struct LocalState {
  double mu = 0;          ///< |τ|/P
  double P = 0;           ///< [Pa], > 0
  double dPdz = 0;        ///< [Pa/m]
  double dabstau_dz = 0;  ///< [Pa/m]
  double gammadot = 0;    ///< |γ̇| [1/s], ≥ 0
  double gz = 0;          ///< gravity along z [m/s²] (negative: towards −z)
};

struct LocalFlux {
  double I = 0, F = 0, G = 0;
  double F_pressure = 0, F_shear = 0, F_seg = 0;  ///< [N]
  double F_net = 0;  ///< [N]
  double w = 0;      ///< [m/s]
  double D = 0;      ///< [m²/s]
};

/// Throws laws::OutOfRangeError (μ or I outside a table under OutOfRange::error)
/// and std::runtime_error naming a missing table. Thread-safe on a shared LawSet.
LocalFlux evaluate_local(const laws::LawSet& laws, const Grain& grain, const LocalState& s,
                         laws::OutOfRange policy = laws::OutOfRange::error);

}  // namespace segflux::flux
