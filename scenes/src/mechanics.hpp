#pragma once
// Internal: the mechanical fields of a scene on the half grid z_k = z_0 + k L/(2N),
// k = 0..2N (even k: faces, odd k: cell centres), before the segregation law is
// applied (scene.cpp). One overload of mechanics() per scene type (mechanics.cpp,
// profile.cpp); build_scene calls the one of its SceneParams alternative.
#include <string>
#include <utility>
#include <vector>

#include "segflux/common/format.hpp"
#include "segflux/scenes/scene.hpp"

namespace segflux::scenes::detail {

struct Mechanics {
  std::vector<double> z, P, tau, dPdz, dtaudz, gammadot, phi, u;  // gammadot signed
  double gz = 0.0;  // gravity along z for the intruder's weight
  std::vector<std::pair<std::string, Diagnostic>> diagnostics;
  void resize(std::size_t n) {
    for (auto* v : {&z, &P, &tau, &dPdz, &dtaudz, &gammadot, &phi, &u}) v->assign(n, 0.0);
  }
};

/// The half grid of `cells` cells on [a, b].
std::vector<double> half_grid(double a, double b, int cells);

Mechanics mechanics(const PlaneShear& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics mechanics(const Chute& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics mechanics(const VerticalChute& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics mechanics(const UserProfile& s, const Grain& g, const laws::Rheology& rh, int cells);

using common::num;  // shortest round-trip text of v, for messages

}  // namespace segflux::scenes::detail
