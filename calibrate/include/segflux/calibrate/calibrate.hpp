#pragma once
// From finished DEM runs to a law file (GFP 2016 §3):
//   rheology runs with g = 0 and I_min < I < I_max  → μ(I), φ(I)   (fits.hpp)
//   segregation, vertical gravity (g_x = 0)        → F(μ, R) = −F_seg / ((π d_c²/4) ∂P/∂z)
//   segregation, horizontal gravity (g_z = 0)      → G(μ, R) = −F_seg / ((π d_c²/4) ∂|τ|/∂z)
//   segregation, inclined gravity                  → additivity check of eq. (3.3) (fig. 5)
//   segregation, g = 0                             → reported (F_seg should be 0)
//   drag                                           → C_d(I, R)
//   diffusion                                      → a(I)
// F and G runs whose intruder sits where μ < μ_c are discarded, as the paper
// does (μ_c of the fitted rheology). μ, ∂P/∂z, ∂|τ|/∂z are the DEM's values at
// the intruder's mean height, measured away from it (summary.toml).
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "segflux/calibrate/campaign.hpp"
#include "segflux/calibrate/fits.hpp"
#include "segflux/dem/summary.hpp"
#include "segflux/laws/law_set.hpp"

namespace segflux::calibrate {

enum class GravityKind { none, vertical, horizontal, inclined };
std::string to_string(GravityKind k);
GravityKind classify_gravity(double gx, double gz, double g_zero);

/// One finished run, from RUN_DIR/summary.toml (and its `config` table).
struct RunRecord {
  std::string name, sweep;
  std::filesystem::path dir;
  dem::Summary summary;    ///< the DEM's summary (segflux/dem/summary.hpp)
  // from the summary's [config]
  double gx = 0, gz = 0;   ///< gravity [m/s²]
  double ratio = 0;        ///< d_c/d (0: no intruder)
  double d = 1.5e-3;       ///< mean diameter [m]
  double rho = 2500;       ///< grain density [kg/m³]
  double P0 = NAN, V = NAN;
  const dem::FlowSummary& flow() const { return dem::flow(summary); }
  std::string experiment() const { return std::string(dem::experiment_name(summary)); }
  /// The kind's summary, or null for a run of another kind.
  template <class S>
  const S* as() const {
    return std::get_if<S>(&summary);
  }
};

/// Throws std::runtime_error naming the file and key when summary.toml is
/// unreadable or lacks a required key for its experiment.
RunRecord read_run(const std::filesystem::path& dir, const std::string& name = "", const std::string& sweep = "");

/// Per-run derived quantities (for the runs CSV and the figures).
struct RunUse {
  std::string role;    ///< rheology | F | G | additivity | zero-g | drag | diffusion | unused
  std::string status;  ///< "used" or why not
  double scaled = NAN, scaled_err = NAN;  ///< F or G of this run
  double F_seg = NAN, F_seg_err = NAN;    ///< with the chosen estimator
  double grad = NAN, grad_err = NAN;      ///< the stress gradient F or G was divided by
};

struct AdditivityRow {
  std::string run, kind, status;
  double theta_deg, g, mu, ratio, F_seg, F_seg_err, F_th, F_th_err, pressure_term, shear_term;
};

struct CalibrationResult {
  laws::LawSet laws;
  std::optional<RheologyFit> rheology;
  std::string rheology_mu_column = "mu";  ///< summary key the μ(I) fit used (mu | mu_bulk)
  std::vector<RunUse> uses;  ///< parallel to the runs given
  std::vector<AdditivityRow> additivity;
  std::map<std::string, int> table_points;  ///< runs behind each table
  std::vector<std::string> notes;
};

/// Fit everything the runs allow. Provenance is left to the caller.
CalibrationResult calibrate_runs(const std::vector<RunRecord>& runs, const FitOptions& fit);

/// LAWS.h5 plus, next to it, LAWS.runs.csv, LAWS.additivity.csv and
/// LAWS.fit.toml (fit parameters, χ², counts, notes). Paths: sibling_path().
void write_outputs(const std::filesystem::path& laws_file, const CalibrationResult& res,
                   const std::vector<RunRecord>& runs);
/// "out/laws.h5", "runs.csv" → "out/laws.runs.csv"
std::filesystem::path sibling_path(const std::filesystem::path& laws_file, const std::string& suffix);

}  // namespace segflux::calibrate
