#pragma once
// Building a shear cell: rough walls of glued disks and a loose packing of
// polydisperse disks between them (compaction happens by running the System
// under P0; see experiment.hpp).
//
// Diameters are uniform in [d(1 − p), d(1 + p)] (p = polydispersity, 0.2 by
// default: the paper's "slight polydispersity of 20 %", §2). A wall is one row
// of disks side by side along x (touching, the last gap spread evenly so that
// the row closes over the period), each centre raised by a random amount in
// [0, roughness·d]: the paper's "random layer of particles glued together".
#include <cstdint>
#include <random>

#include "segflux/dem/system.hpp"

namespace segflux::dem {

struct CellSpec {
  double d = 1.5e-3;          ///< mean diameter [m]
  double polydispersity = 0.2;
  double rho = 2500;          ///< grain density [kg/m³]
  double width_d = 40;        ///< periodic width in units of d
  long particles = 1700;      ///< bulk disks (the intruder is extra)
  double roughness = 0.5;     ///< random z offset of wall disks, in units of d
  double dc_d = 0;            ///< intruder diameter in units of d (0: no intruder)
  double intruder_height = 0.5;  ///< initial intruder height as a fraction of the loose packing
  void validate() const;
};

/// Bottom wall, loose packing, top wall (and the intruder), in that order of indices
/// except the intruder, which comes last. Deterministic for a given rng state.
Particles build_cell(const CellSpec& spec, std::mt19937_64& rng);

/// Effective mass of the lightest free pair (two of the smallest disks): the
/// pair with the shortest collision time for a given k_n.
double lightest_pair_meff(const CellSpec& spec);

}  // namespace segflux::dem
