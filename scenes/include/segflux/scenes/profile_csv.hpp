#pragma once
// A user profile from another code: a CSV file with a header row naming the
// columns z, P, tau, gammadot and optionally phi (any order, each once), one
// node per row, SI units (m, Pa, Pa, 1/s, –). Blank lines and lines starting
// with '#' are skipped. Requirements, each violation an error naming
// file:line, the column and the value: at least 3 rows; every value a finite
// number; z strictly increasing; P > 0; 0 < phi ≤ 1; gammadot never of the
// opposite sign of tau (γ̇ = du/dz has the sign of τ = σ_xz).
#include <string>

#include "segflux/scenes/scene.hpp"

namespace segflux::scenes {

/// Throws std::runtime_error "file:line: ..." (file unreadable, bad header,
/// wrong number of fields, bad value). The returned profile has gz = 0.
UserProfile read_profile_csv(const std::string& path);

}  // namespace segflux::scenes
