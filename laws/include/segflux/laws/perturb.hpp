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
// What is not modelled, said in README "Uncertainty": correlations between blocks (the
// rheology and F, G are fitted to the same runs), and the interpolation error between nodes.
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
  /// scene that needs it fails on its own). Keeps a copy of `base`.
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
  LawSet base_;
  std::vector<ErrorSource> sources_;
  // (further private members: the implementation's; see perturb.cpp)
};

}  // namespace segflux::laws
