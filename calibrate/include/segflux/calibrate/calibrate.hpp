#pragma once
// From finished DEM runs to a law file (GFP 2016 §3):
//   rheology runs with g = 0 and I_min < I < I_max  → μ(I), φ(I)   (fits.hpp)
//   segregation, vertical gravity (g_x = 0)        → F(μ, R) = −F_seg / ((π d_c²/4) ∂P/∂z)
//   segregation, horizontal gravity (g_z = 0)      → G(μ, R) = −F_seg / ((π d_c²/4) ∂|τ|/∂z)
//   segregation, inclined gravity                  → additivity check of eq. (3.3) (fig. 5)
//   segregation, g = 0                             → reported (F_seg should be 0)
//   drag                                           → C_d(I, R)
//   diffusion                                      → a(I)
// A segregation run gives one point per trapped intruder (SegregationSummary::
// intruders; the flat fields for older summaries), each with its own z̄, μ, I,
// gradients and F_seg. Points whose intruder sits where μ < μ_c are discarded, as
// the paper does (μ_c of the fitted rheology). μ, ∂P/∂z, ∂|τ|/∂z are the DEM's
// values at the intruder's mean height, measured away from it (summary.toml).
// Points that differ only by the seed form ensembles whose scatter inflates the
// errors of their kind (fits.hpp, "Seed ensembles"); F and G at each size ratio are
// fitted by smooth forms (smooth_fit.hpp) and the tables sampled from the chosen
// fits; R = 1 points are a check of the exact constraints F = 1/φ, G = 0.
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "segflux/calibrate/campaign.hpp"
#include "segflux/calibrate/fits.hpp"
#include "segflux/calibrate/smooth_fit.hpp"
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
  /// RUN_DIR/experiment.toml, the table the campaign gave the DEM (empty when absent):
  /// seed ensembles are grouped by it (the [config] also records the DEM's defaults,
  /// which change with its version), else by the summary's [config]
  toml::table spec;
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

/// One point of a segregation run: one per trapped intruder.
struct SegPoint {
  std::size_t run = 0;   ///< index into the runs given
  int intruder = -1;     ///< index in SegregationSummary::intruders; −1: the flat fields (older summary)
  GravityKind kind = GravityKind::none;
  std::string role, status;  ///< as RunUse
  double mu = NAN, mu_err = NAN, I = NAN, I_err = NAN, z_over_h = NAN, ratio = NAN;
  double dPdz = NAN, dPdz_err = NAN, dtaudz = NAN, dtaudz_err = NAN;  ///< measured at z̄
  double F_seg = NAN, F_seg_err = NAN;  ///< error × the kind's ensemble factor r
  double F_seg_err_run = NAN;           ///< the in-run error
  double grad = NAN, grad_err = NAN;    ///< the gradient F or G was divided by
  std::string phi_used;                 ///< gradients = "balance": local | bulk (else empty)
  double scaled = NAN, scaled_err = NAN, scaled_err_run = NAN;
  std::string group;                    ///< ensemble_key
  bool in_ensemble = false;             ///< counted in its kind's ensemble statistics
};

/// Seed-ensemble statistics of one kind of segregation point (vertical, horizontal,
/// none, inclined gravity): of the scaled F or G (vertical, horizontal) and of F_seg.
struct EnsembleReport {
  EnsembleStats scaled, F_seg;
  double r = 1;        ///< factor applied to the kind's errors
  std::string source;  ///< "measured" | "largest measured r (no seed groups of this kind)" | "none measured"
};

/// A binned node (as the tables were before the smooth fits), for LAWS.nodes.csv.
struct NodeRow {
  std::string table;
  double ratio, x, x_lo, x_hi, value, err;  ///< err = max(internal, external)
  int count;
  bool fitted;  ///< the row's ratio has a chosen smooth fit
};

/// An R = 1 point against the exact constraints F = 1/φ(μ), G = 0.
struct UnitRatioCheck {
  std::string run, table;
  int intruder;
  double mu, measured, err, expected, expected_err, pull;  ///< pull = (measured − expected)/√(err² + expected_err²)
};

struct AdditivityRow {
  std::string run, kind, status;
  double theta_deg, g, mu, ratio, F_seg, F_seg_err, F_th, F_th_err, pressure_term, shear_term;
};

struct CalibrationResult {
  laws::LawSet laws;
  std::optional<RheologyFit> rheology;
  std::string rheology_mu_column = "mu";  ///< summary key the μ(I) fit used (mu | mu_bulk)
  std::vector<RunUse> uses;  ///< parallel to the runs given (a segregation run: its first point)
  std::vector<SegPoint> points;  ///< every segregation point
  std::map<std::string, EnsembleReport> ensemble;  ///< by kind: vertical | horizontal | none | inclined
  std::vector<NodeRow> nodes;
  std::vector<UnitRatioCheck> unit_ratio;
  std::vector<AdditivityRow> additivity;
  std::map<std::string, int> table_points;  ///< runs behind each table
  std::vector<std::string> notes;
};

/// Fit everything the runs allow. Provenance is left to the caller.
CalibrationResult calibrate_runs(const std::vector<RunRecord>& runs, const FitOptions& fit);

/// F(μ, 1) = 1/φ(μ) of the rheology and its standard error from the rheology's
/// covariance (its *_err as independent when the covariance is empty), delta method.
ScaledForce unit_ratio_F(const laws::Rheology& r, double mu);

/// LAWS.h5 plus, next to it, LAWS.runs.csv (one row per run, per point for
/// segregation runs), LAWS.additivity.csv, LAWS.nodes.csv (binned nodes) and
/// LAWS.fit.toml (fit parameters, χ², ensembles, smooth fits, R = 1 check, notes).
/// Paths: sibling_path().
void write_outputs(const std::filesystem::path& laws_file, const CalibrationResult& res,
                   const std::vector<RunRecord>& runs);
/// "out/laws.h5", "runs.csv" → "out/laws.runs.csv"
std::filesystem::path sibling_path(const std::filesystem::path& laws_file, const std::string& suffix);

}  // namespace segflux::calibrate
