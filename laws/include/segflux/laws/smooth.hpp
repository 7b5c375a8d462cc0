#pragma once
// Smooth fits of the scaled segregation forces F(μ) and G(μ) at one size ratio,
// pooled over every run of a campaign (calibrate/), stored in the law file with
// their parameters and full covariance so that a user can propagate the errors.
//
// Forms (x = μ, x_ref a fixed reference, the rheology's μ_c when fitted):
//   gfp_exp    y = p0 + p1 exp(−(x − x_ref)/p2)        GFP 2016 §3: for F, p0 = F∞, p1 = A,
//                                                      p2 = λ; for G, p0 = −G∞, p1 = −B, p2 = λ'
//   linear     y = p0 + p1 (x − x_ref)
//   quadratic  y = p0 + p1 (x − x_ref) + p2 (x − x_ref)²
// The law's F and G tables at that ratio are sampled from the chosen fit over the
// fit's data range [x_min, x_max] (nothing beyond what was measured).
#include <string>
#include <vector>

namespace segflux::laws {

enum class SmoothForm { gfp_exp, linear, quadratic };

std::string to_string(SmoothForm f);
/// Throws std::invalid_argument naming the string and listing the forms.
SmoothForm smooth_form_from_string(const std::string& s);
/// The parameter names of a form, in the order of SmoothFit::params.
const std::vector<std::string>& smooth_param_names(SmoothForm f);

/// The forms themselves, at parameters p (smooth_param_names(f).size() values, not
/// checked: the fitter's inner loop): y(x), ∂y/∂p_k at x, and dy/dx at x.
/// SmoothFit::eval and SmoothFit::gradient are the first two at the fit's own parameters.
double smooth_eval(SmoothForm f, double x_ref, const std::vector<double>& p, double x);
std::vector<double> smooth_gradient(SmoothForm f, double x_ref, const std::vector<double>& p, double x);
double smooth_slope(SmoothForm f, double x_ref, const std::vector<double>& p, double x);

struct SmoothFit {
  std::string table;                ///< "F" or "G"
  double ratio = 0;                 ///< size ratio R = d_c/d of the row it describes
  SmoothForm form = SmoothForm::gfp_exp;
  double x_ref = 0;                 ///< μ_ref of the form
  std::vector<double> params;       ///< smooth_param_names(form).size() values
  std::vector<double> covariance;   ///< row-major np × np, Birge-scaled (see chi2)
  double x_min = 0, x_max = 0;      ///< range of μ of the points fitted
  double chi2 = 0;                  ///< of the points with their (ensemble) errors
  int dof = 0;                      ///< points − parameters
  double birge = 1;                 ///< max(1, √(χ²/dof)), already applied to covariance
  double loo = 0;                   ///< leave-one-out: mean of ((y_i − ŷ_{−i})/σ_i)² over the points
  int points = 0;                   ///< points fitted; 0 for a fit quoted from a publication (dof 0)
  bool chosen = false;              ///< the form the tables were sampled from

  /// y(x); throws std::invalid_argument when params has the wrong size.
  double eval(double x) const;
  /// ∂y/∂p_k at x (the delta method: var y = gᵀ C g).
  std::vector<double> gradient(double x) const;
  /// Standard error of y(x) from the covariance (delta method).
  double stderr_at(double x) const;
  /// Throws std::invalid_argument naming `where`, the field and its value when the fit
  /// is inconsistent (wrong sizes, non-finite numbers, covariance not symmetric or with a
  /// negative diagonal, x_min > x_max, gfp_exp with p2 <= 0).
  void validate(const std::string& where) const;
};

}  // namespace segflux::laws
