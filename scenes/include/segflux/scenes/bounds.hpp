#pragma once
// The magnitudes no dense granular flow reaches, refused where a scene is read (TOML
// keys in traits.cpp and cli/predict.cpp, profile CSV columns in profile.cpp) so that
// an input such as P0 = 1e308 is named with its key instead of overflowing later
// (P = inf, tau_h = nan). Each bound is orders of magnitude beyond any experiment or
// natural flow, so no valid input comes near one; build_scene still checks every
// built field is finite.
namespace segflux::scenes::bounds {

/// Pressure and shear stress [Pa]: 1e10 Pa = 10 GPa exceeds the crushing strength of
/// any grain (quartz ≈ 1 GPa, steel ≈ 2 GPa); the μ(I) rheology is that of rigid grains.
inline constexpr double stress = 1e10;
/// Lengths of the layer (h, W, |z| of a profile) [m]: 1e4 m = 10 km, deeper than any
/// granular layer (the largest rock avalanches are ~1 km thick).
inline constexpr double length = 1e4;
/// Grain diameters d, d_c [m]: 100 m, larger than any boulder.
inline constexpr double grain_size = 1e2;
/// Grain density [kg/m^3]: 1e5, above the densest element (osmium, 22 600).
inline constexpr double density = 1e5;
/// |gravity| [m/s^2]: 1e5 ≈ 10 000 g, ten times the strongest geotechnical centrifuge.
inline constexpr double gravity = 1e5;
/// Wall velocity V [m/s]: 1e3, above the speed of sound in a granular packing
/// (~100 m/s), where the flow is no longer dense.
inline constexpr double velocity = 1e3;
/// |Shear rate| of a profile [1/s]: 1e6; I = γ̇ d / √(P/ρ) stays inside any law table.
inline constexpr double shear_rate = 1e6;

}  // namespace segflux::scenes::bounds
