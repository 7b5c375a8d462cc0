#pragma once
// Steady state of the zero-flux problem: J = 0 at every face, so
//   ln c_{i+1} − ln c_i = ln B(−Pe) − ln B(Pe) = Pe  (exactly, for the SG flux),
// marched in log space and normalised with log-sum-exp: no overflow at any
// Péclet number. A plug face (D = w = 0) decouples its neighbours; each
// connected flowing region keeps the mass the initial profile gave it, and an
// isolated cell (plug faces on both sides) keeps its initial concentration. A cell
// with one plug face and one flowing face belongs to the flowing region, even
// where its centre is in a plug (γ̇ = 0 there, the scenes' `plug_centres`).
//
// A pure-advection face (D = 0, w ≠ 0) has Pe = ±∞: the zero-flux steady state
// empties the side the face drains (J = w·c_upwind = 0 forces c_upwind = 0, and
// every cell linked to it by finite-Pe faces with it). Such faces cut a region
// into sub-segments; a sub-segment fed from both sides (or by a wall) is a
// sink and holds the region's mass; a drained sub-segment hands its initial
// mass on in the direction it drains, a sub-segment drained on both sides (a
// source) gives half to each side. That half/half split is a convention: the
// steady equations alone do not fix it (a transient run does). Emptied cells
// have c = 0 and log_c = −∞, never NaN.
#include <string>
#include <vector>

#include "segflux/solvers/problem.hpp"

namespace segflux::solvers {

struct SteadyResult {
  std::vector<double> c;      ///< cell concentrations (may underflow to 0)
  std::vector<double> log_c;  ///< ln c, finite wherever the region has mass
  int regions = 1;            ///< connected flowing regions (> 1 when a plug cuts the domain)
  int isolated_cells = 0;     ///< cells with plug faces on both sides (keep c0)
  int drained_faces = 0;      ///< pure-advection faces (D = 0, w ≠ 0)
  double wall_s = 0.0;
  /// Human-readable statement of what fixed the answer (initial mass per region,
  /// source split), for the CLI to print and write; empty when the steady state is unique.
  std::string note;
};

/// c0: the initial profile (its mass per connected region is kept).
SteadyResult solve_steady(const Problem& p, const std::vector<double>& c0);

}  // namespace segflux::solvers
