#pragma once
// Smooth fits of F(μ) or G(μ) at one size ratio, pooled over every point of a
// campaign (one point per trapped intruder), into laws::SmoothFit (laws/smooth.hpp):
//
//   gfp_exp    y = p0 + p1 exp(−(x − x_ref)/p2)     (GFP 2016 eqs 3.1–3.2; x_ref = μ_c)
//   linear     y = p0 + p1 (x − x_ref)
//   quadratic  y = p0 + p1 (x − x_ref) + p2 (x − x_ref)²
//
// * Weighted Levenberg–Marquardt (Eigen) on r_i = (y_i − f(x_i))/s_i with the
//   effective variance s_i² = σ_y,i² + f′(x_i)² σ_x,i² (errors on μ), the weights
//   re-evaluated at the fitted slope and the fit repeated until they settle.
//   gfp_exp is solved in ln p2 (p2 > 0), from several starting decay lengths with
//   p0, p1 solved linearly for each; a decay length that runs to the bounds
//   [1e-3, 10] (the data do not determine an exponential) rejects the form.
// * Covariance (JᵀWJ)⁻¹ in the form's own parameters, × χ²/dof when χ²/dof > 1
//   (Birge); a singular JᵀWJ rejects the form.
// * Leave-one-out cross-validation: each point left out in turn, the form refitted
//   on the others (from the full fit), loo = mean of ((y_i − ŷ_{−i})/s_i)².
// * A form is considered only with points > parameters + 1 (so that every
//   leave-one-out fit still has a degree of freedom). The chosen form is the one
//   with the smallest loo (ties, within 1e-9 relative: the fewer parameters).
//
// The forms are evaluated by the laws library (laws::smooth_eval, smooth_gradient,
// smooth_slope; SmoothFit::eval, stderr_at): one definition for the fitter and the
// law file's users.
#include <string>
#include <vector>

#include "segflux/laws/smooth.hpp"

namespace segflux::calibrate {

struct SmoothPoint {
  double x, x_err, y, y_err;  ///< x_err may be 0; y_err must be finite and > 0
  std::string run;
};

/// One form. Returns false (and `why`) when the form is not determined by the points
/// (too few, singular, decay length at a bound, no convergence); `out` is filled
/// (table, ratio left to the caller) when true.
bool fit_smooth_form(const std::vector<SmoothPoint>& pts, laws::SmoothForm form, double x_ref, laws::SmoothFit& out,
                     std::string& why);

struct SmoothChoice {
  std::vector<laws::SmoothFit> fits;  ///< every form that could be fitted; at most one chosen
  int chosen = -1;                    ///< index into fits, −1: no form had enough points
  std::vector<std::string> notes;     ///< forms not considered and why
};

/// Every form, the choice by leave-one-out. Throws std::invalid_argument naming the
/// run of a point with a non-finite value or a non-positive error.
SmoothChoice fit_smooth(const std::vector<SmoothPoint>& pts, double x_ref, const std::string& table, double ratio);

}  // namespace segflux::calibrate
