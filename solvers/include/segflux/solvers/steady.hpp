#pragma once
// Steady state of the zero-flux problem: J = 0 at every face, so
//   ln c_{i+1} − ln c_i = ln B(−Pe) − ln B(Pe) = Pe  (exactly, for the SG flux),
// marched in log space and normalised with log-sum-exp: no overflow at any
// Péclet number. A plug face (D = w = 0) decouples its neighbours; each
// connected flowing region keeps the mass the initial profile gave it, and the
// cells of a plug keep their initial concentration.
#include <vector>

#include "segflux/solvers/problem.hpp"

namespace segflux::solvers {

struct SteadyResult {
  std::vector<double> c;      ///< cell concentrations (may underflow to 0)
  std::vector<double> log_c;  ///< ln c, finite wherever the region has mass
  int regions = 1;            ///< connected flowing regions (> 1 when a plug cuts the domain)
  double wall_s = 0.0;
};

/// c0: the initial profile (its mass per connected region is kept).
SteadyResult solve_steady(const Problem& p, const std::vector<double>& c0);

}  // namespace segflux::solvers
