#pragma once
// The errors of a law set as independent unit-normal coordinates ξ_k, so that one
// parametrisation serves both the Monte Carlo (ξ ~ N(0, I)) and the linearisation
// (the delta method: var y ≈ Σ_k (∂y/∂ξ_k)², derivatives at ξ = 0).
//
// Sources, each with its own block of coordinates, all blocks independent of each other:
//   rheology     the parameters of the form in use (linear: μ_c, b, φ_c, a_φ; jop: μ_c,
//                μ_2, I_0, φ_c, a_φ) with their covariance (Rheology::covariance, or the
//                standard errors as independent when it is empty): one coordinate per
//                non-zero eigen-direction, θ = θ₀ + Σ_k ξ_k √λ_k v_k;
//   smooth fits  a table row (F or G at one ratio) with a chosen SmoothFit: one
//                coordinate per non-zero eigen-direction of the fit's covariance; the row
//                becomes its base values plus fit(p) − fit(p₀) at its nodes;
//   table nodes  every other node with a finite standard error > 0: one coordinate each
//                (nodes independent, as calibrate measures them); F and G nodes shift by
//                ξ σ; the positive tables (drag C_d, diffusivity a) scale by exp(ξ σ/value)
//                (log-normal, the same σ to first order, never ≤ 0).
// Nodes without an error (NaN or 0 standard error) and parameters with zero variance
// contribute no coordinate. The exact constraints at R = 1 (LawSet::F_at/G_at) follow the
// perturbed rheology by themselves.
//
// A row with a chosen fit takes the fit's coordinates and none of its nodes' (its node
// standard errors are the fit's stderr_at: the same error). The exact R = 1 row of F, when
// the law has exact_unit_ratio, is resampled from the perturbed rheology (G's stays 0).
//
// What is not modelled (docs/uncertainty.md): correlations between blocks (the rheology
// and F, G are fitted to the same runs), and the interpolation error between nodes.
#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "segflux/laws/law_set.hpp"

namespace segflux::laws {

/// One coordinate ξ_k.
struct ErrorSource {
  std::string part;  ///< "rheology", "F", "G", "drag" or "diffusivity"
  std::string name;  ///< e.g. "rheology direction 2", "F R=4 quadratic direction 1", "drag R=4 I=0.0123"
};

class LawPerturbation {
 public:
  /// The coordinates of `base` for the rheology and the tables named in `tables`
  /// ("F", "G", "drag", "diffusivity"; a name whose table is absent is ignored: the
  /// scene that needs it fails on its own; any other name is std::invalid_argument).
  /// Keeps a copy of `base`.
  LawPerturbation(const LawSet& base, const std::vector<std::string>& tables);

  std::size_t size() const { return sources_.size(); }
  const std::vector<ErrorSource>& sources() const { return sources_; }
  const LawSet& base() const { return base_; }

  /// The law at ξ (size() values): at ξ = 0 it evaluates exactly as `base`. Throws
  /// std::invalid_argument when xi has the wrong size, and when the perturbed rheology
  /// is not valid (Rheology::validate's message, prefixed with "perturbed law: ").
  LawSet at(const std::vector<double>& xi) const;
  /// ξ ~ N(0, I) drawn from `rng` (size() standard normals, in order).
  std::vector<double> draw(std::mt19937_64& rng) const;

 private:
  enum class Kind { rheology, fit, node_shift, node_scale };
  /// What coordinate k moves (coordinates_[k] goes with sources_[k]).
  struct Coordinate {
    Kind kind = Kind::rheology;
    std::string table;      ///< fit, node_*: "F", "G", "drag", "diffusivity"
    std::size_t fit = 0;    ///< fit: index into base_.fits
    std::size_t row = 0;    ///< fit, node_*: the ratio row of the table
    std::size_t node = 0;   ///< node_*: index into the table's values
    double sigma = 0;       ///< node_shift: σ; node_scale: σ/value
    std::size_t step = 0;   ///< rheology: index into rheology_steps_; fit: into fit_steps_
  };
  LawSet base_;
  std::vector<ErrorSource> sources_;
  std::vector<Coordinate> coordinates_;
  std::vector<std::vector<double>> rheology_steps_;  ///< √λ_k (S v_k) over mu_c, b, mu_2, I_0, phi_c, a_phi
  std::vector<std::vector<double>> fit_steps_;       ///< √λ_k (S v_k) over the fit's params
};

}  // namespace segflux::laws
