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
#include <algorithm>
#include <random>
#include <vector>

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
  /// Several intruders (of diameter dc_d): their start positions, x as fractions of the
  /// width and heights as fractions of the loose packing; empty: one at (½, intruder_height).
  std::vector<double> intruder_x, intruder_heights;
  std::size_t intruder_count() const { return dc_d > 0 ? std::max<std::size_t>(1, intruder_x.size()) : 0; }
  void validate() const;
};

/// Bottom wall, loose packing, top wall (and the intruders), in that order of indices
/// except the intruders, which come last (in their order). Deterministic for a given rng state.
Particles build_cell(const CellSpec& spec, std::mt19937_64& rng);

/// What a cell will be, known before it is built (for refusals up front).
struct CellEstimate {
  double wall_disks = 0;   ///< both walls (≈ 2 L / d: rows of touching disks of mean diameter d)
  double disks = 0;        ///< wall disks + particles + the intruder
  double gap_d = 0;        ///< compacted gap ≈ (N ⟨π d_i²/4⟩ + π d_c²/4) / (φ L), φ = kPackingFraction, in d
  double cells = 0;        ///< neighbour cells over the loose packing (cell size 2 r_max + skin)
  double bytes = 0;        ///< memory: kBytesPerDisk (+ kBytesPerDiskThread per thread) × disks + kBytesPerCell × cells
  static constexpr double kPackingFraction = 0.8;  // a sheared dense 2D packing: φ = 0.75–0.82 (dem/README.md)
  // Particles (11 doubles, id, kind ≈ 100 B), the engine's per-disk arrays (build
  // positions, 1/m, index maps ≈ 50 B), the half neighbour list with its springs, its
  // per-thread rows and the springs carried over a rebuild (≈ 6 pairs per disk of
  // ≈ 50 B each) and the driver's per-disk records: an upper estimate, not a count
  static constexpr double kBytesPerDisk = 512, kBytesPerDiskThread = 24, kBytesPerCell = 12;
};
CellEstimate estimate_cell(const CellSpec& spec, double skin_d, int threads);

/// Effective mass of the lightest free pair (two of the smallest disks): the
/// pair with the shortest collision time for a given k_n.
double lightest_pair_meff(const CellSpec& spec);

}  // namespace segflux::dem
