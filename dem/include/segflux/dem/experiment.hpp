#pragma once
// DEM experiments of Guillard, Forterre & Pouliquen (2016) §2, driven by a TOML
// experiment file (documented in dem/README.md):
//
//   rheology     g = 0 (or any g) plane shear: μ = |τ|/P and φ against I, profiles
//   segregation  trapped intruder, F = −k (z − z0): F_seg by both estimators
//                  F_seg_spring  = k (z̄ − z0) − m_c g_z      (g_z the z component)
//                  F_seg_contact = ⟨Σ contact forces on the intruder along z⟩
//                with P, |τ|, μ, ∂P/∂z, ∂|τ|/∂z at z̄ measured away from it
//   drag         intruder pulled along z by a constant force F in a g = 0 shear:
//                  ξ = F / ⟨v_z − v_z,bulk⟩,  C_d = ξ γ̇ / (μ P)   (2D: ξ in kg/s)
//   diffusion    mean squared displacement of bulk grains along z:
//                  D = [MSD(Δ2) − MSD(Δ1)] / (2 (Δ2 − Δ1)),  a = D / (γ̇ d²)
//
// Phases: build → compaction under P0 (V = 0) → shear until steady (the plate
// height and the wall shear stress stop drifting, tested over sliding windows)
// → measurement. Each phase can be checkpointed and resumed bit-for-bit.
#include <filesystem>
#include <limits>
#include <map>
#include <string>

#include "segflux/dem/build.hpp"
#include "segflux/dem/system.hpp"

namespace segflux::dem {

enum class ExperimentKind { rheology, segregation, drag, diffusion };

struct ExperimentConfig {
  ExperimentKind kind = ExperimentKind::rheology;
  std::string kind_name = "rheology";
  unsigned long long seed = 1;
  CellSpec cell;
  ContactParams contact;
  double P0 = 1600, V = 2.5, gx = 0, gz = 0;
  double dt_fraction = 0.02;     ///< Δt = dt_fraction · t_c(lightest pair)
  double skin_d = 0.3;           ///< Verlet skin in units of d
  int sort_every = 8;            ///< reorder the disks by cell every this many neighbour builds (0: never)
  double max_overlap = 0.3;      ///< blow-up threshold on δ / d_min of the pair (an impact at 7 m/s reaches ~0.25)
  IntruderMode intruder_mode = IntruderMode::none;
  double trap_k = 70;            ///< [N/m]
  double z0_frac = 0.5;          ///< trap centre (or drag start) as a fraction of the gap
  /// trap only: the height (fraction of the gap) where the intruder is built and held,
  /// weight compensated, until the shear starts; NaN: built at mid-packing, held by the
  /// trap itself (centre z0), sagging by m_c g / k
  double start_frac = std::numeric_limits<double>::quiet_NaN();
  /// trap only: a position clamp. From the shear's start the trap centre moves by
  /// dz0/dγ = (hold·h − z̄_intruder)/hold_strain (an integral controller on the height), so
  /// the intruder's mean height stays at hold·h while its motion faster than hold_strain
  /// is set by k alone; F_seg_spring uses the centre of each sample. NaN: a fixed centre.
  double hold_frac = std::numeric_limits<double>::quiet_NaN();
  double hold_strain = std::numeric_limits<double>::quiet_NaN();  ///< the clamp's time, in strains
  double pull_force = 0;         ///< drag: constant force along z [N]
  double drag_stop_frac = 0.8;   ///< drag: stop when the intruder reaches this fraction of the gap
  // run control (strains are γ = ∫ V/h dt)
  double steady_window = 1.0, steady_min = 2.0, steady_max = 20.0;
  double ramp_strain = 0.2;        ///< the plate velocity ramps from 0 to V over this strain
  double steady_tol_gap_d = 0.05;  ///< allowed drift of the gap over the test span, in d
  double steady_tol_tau = 0.03;    ///< allowed relative drift of the wall shear stress
  double measure_strain = 10;
  double sample_strain = 0.02;
  long compact_max_steps = 2000000;
  double compact_plate_vmax = 0.25;  ///< [m/s] cap on the plate speed during compaction only
  // measurements
  double bin_width_d = 1.0, fit_half_width_d = 6.0, wall_skip_d = 3.0, exclusion_margin_d = 1.5;
  double msd_lag1 = 0.5, msd_lag2 = 2.0;  ///< diffusion lags, in strain
};

/// Parse an experiment file; errors name file:line and key (segflux::common rules).
ExperimentConfig load_experiment(const std::string& path);
ExperimentConfig parse_experiment(const std::string& text, const std::string& name);

struct RunOptions {
  std::filesystem::path out_dir = "dem-out";
  int threads = 1;
  double checkpoint_every = 0;  ///< strain between checkpoints (0: none)
  bool resume = false;          ///< continue from out_dir/checkpoint.bin
  bool progress = true;         ///< progress lines on stderr
  long stop_after_steps = 0;    ///< testing: stop (as if killed) once this many steps are done, after a checkpoint
};

/// Summary values (the keys of summary.toml).
struct RunResult {
  std::map<std::string, double> values;
  std::map<std::string, std::string> text;
  std::map<std::string, bool> flags;
  bool stopped_early = false;  ///< stop_after_steps reached
};

/// Run an experiment; writes out_dir/run.h5 and out_dir/summary.toml (atomically).
/// The source text of the experiment file is stored with the outputs and in checkpoints.
RunResult run_experiment(const ExperimentConfig& cfg, const std::string& source_text, const RunOptions& opt);

/// FNV-1a checksum of the dynamic state (positions, velocities, springs): for
/// bit-for-bit comparisons of trajectories.
std::string state_checksum(const System& s);

}  // namespace segflux::dem
