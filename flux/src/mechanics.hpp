#pragma once
// Internal: the mechanical fields of a scene on the half grid z_k = z_0 + k L/(2N),
// k = 0..2N (even k: faces, odd k: cell centres), before the segregation law is
// applied (scene.cpp). One builder per scene type (mechanics.cpp, profile.cpp).
#include <string>
#include <utility>
#include <vector>

#include "segflux/flux/scene.hpp"

namespace segflux::flux::detail {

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

Mechanics plane_shear(const PlaneShear& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics chute(const Chute& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics vertical_chute(const VerticalChute& s, const Grain& g, const laws::Rheology& rh, int cells);
Mechanics profile(const UserProfile& s, const Grain& g, const laws::Rheology& rh, int cells);

std::string num(double v);  // shortest round-trip text of v, for messages

}  // namespace segflux::flux::detail
