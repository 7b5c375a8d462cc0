#pragma once
// Local rheology of the dense 2D disk flow: μ(I), φ(I) and the inverse I(μ).
// I = γ̇ d / √(P/ρ) (docs/units.md "Dimensionless numbers"). Two functional forms:
//   linear (da Cruz et al., Phys. Rev. E 72, 021309, 2005, 2D frictional disks):
//       μ(I) = μ_c + b I,               φ(I) = φ_c − a_phi I
//   jop   (Jop, Forterre & Pouliquen, Nature 441, 2006):
//       μ(I) = μ_c + (μ_2 − μ_c)/(1 + I_0/I),   φ(I) = φ_c − a_phi I
// The built-in provisional fit is `linear` with μ_c = 0.28, φ_c = 0.82 (GFP 2016 §2)
// and b = 1.1, a_phi = 0.31 (da Cruz 2005): it gives φ(0.25) = 0.7425, matching
// the paper's "I < 0.25 ⇔ φ > 0.74". Provisional until the DEM calibrates it.
#include <string>
#include <vector>

namespace segflux::laws {

enum class RheologyForm { linear, jop };

struct Rheology {
  RheologyForm form = RheologyForm::linear;
  double mu_c = 0.28;    ///< quasi-static friction
  double b = 1.1;        ///< linear: dμ/dI
  double mu_2 = 0.0;     ///< jop: limiting friction at large I (must exceed μ_c)
  double I_0 = 0.0;      ///< jop: crossover inertial number
  double phi_c = 0.82;   ///< quasi-static solid fraction
  double a_phi = 0.31;   ///< −dφ/dI
  // Parameter standard errors (0 when unknown, e.g. for the provisional fit).
  double mu_c_err = 0.0, b_err = 0.0, mu_2_err = 0.0, I_0_err = 0.0, phi_c_err = 0.0, a_phi_err = 0.0;
  /// Full parameter covariance, row-major 6 × 6 in the order mu_c, b, mu_2, I_0, phi_c,
  /// a_phi (zero rows/columns for parameters the form does not use); empty when only the
  /// standard errors above are known (then they are taken as independent).
  std::vector<double> covariance;

  /// Throws std::invalid_argument naming the parameter and its value.
  void validate() const;
  double mu(double I) const;       ///< I ≥ 0
  double phi(double I) const;      ///< I ≥ 0
  /// Inverse of μ(I). μ ≤ μ_c gives 0 (no flow: the plug of the local rheology);
  /// for `jop`, μ ≥ μ_2 throws (no inertial number reaches it).
  double I_of_mu(double mu) const;
  /// φ along the flow curve, φ(I(μ)); used for F(μ, 1) = 1/φ(μ).
  double phi_of_mu(double mu) const { return phi(I_of_mu(mu)); }
};

std::string to_string(RheologyForm f);
RheologyForm rheology_form_from_string(const std::string& s);  ///< throws, listing the forms

}  // namespace segflux::laws
