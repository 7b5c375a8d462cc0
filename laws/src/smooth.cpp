// Smooth fits of F(μ) and G(μ) at one size ratio (forms in smooth.hpp).
//
// Gradients (∂y/∂p_k, with u = x − x_ref):
//   gfp_exp    y = p0 + p1 e,  e = exp(−u/p2):   [1, e, p1 e u/p2²]
//   linear     y = p0 + p1 u:                    [1, u]
//   quadratic  y = p0 + p1 u + p2 u²:            [1, u, u²]
// Standard error by the delta method, σ_y(x) = √(gᵀ C g), C the fit's covariance
// (already Birge-scaled); exact for the linear and quadratic forms (y is linear in
// p), first order in the errors for gfp_exp.
#include "segflux/laws/smooth.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace segflux::laws {
namespace {

std::string num(double v) {  // shortest text that reads back as v
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Relative tolerance of the covariance's symmetry: a matrix computed as
// (JᵀWJ)⁻¹ is symmetric to a few ulps of its largest element; written and read
// back through HDF5 it is exact.
constexpr double kSymmetryTol = 1e-9;

}  // namespace

std::string to_string(SmoothForm f) {
  switch (f) {
    case SmoothForm::gfp_exp: return "gfp_exp";
    case SmoothForm::linear: return "linear";
    case SmoothForm::quadratic: return "quadratic";
  }
  return "unknown(" + std::to_string(static_cast<int>(f)) + ")";
}

SmoothForm smooth_form_from_string(const std::string& s) {
  if (s == "gfp_exp") return SmoothForm::gfp_exp;
  if (s == "linear") return SmoothForm::linear;
  if (s == "quadratic") return SmoothForm::quadratic;
  throw std::invalid_argument("unknown smooth form \"" + s + "\" (known: gfp_exp, linear, quadratic)");
}

const std::vector<std::string>& smooth_param_names(SmoothForm f) {
  // gfp_exp: y_inf = F∞ (or −G∞), amplitude = A (or −B), lambda = λ (or λ'), GFP 2016 §3.
  static const std::vector<std::string> exp_names = {"y_inf", "amplitude", "lambda"};
  static const std::vector<std::string> lin_names = {"y_ref", "slope"};
  static const std::vector<std::string> quad_names = {"y_ref", "slope", "curvature"};
  switch (f) {
    case SmoothForm::gfp_exp: return exp_names;
    case SmoothForm::linear: return lin_names;
    case SmoothForm::quadratic: return quad_names;
  }
  throw std::invalid_argument("smooth form " + std::to_string(static_cast<int>(f)) + " is unknown");
}

namespace {

void check_params(const SmoothFit& f) {
  const std::size_t np = smooth_param_names(f.form).size();
  if (f.params.size() != np)
    throw std::invalid_argument("smooth fit " + f.table + " at R = " + num(f.ratio) + " (" + to_string(f.form) +
                                "): " + std::to_string(f.params.size()) + " parameters, the form has " +
                                std::to_string(np));
}

}  // namespace

double smooth_eval(SmoothForm f, double x_ref, const std::vector<double>& p, double x) {
  const double u = x - x_ref;
  switch (f) {
    case SmoothForm::gfp_exp: return p[0] + p[1] * std::exp(-u / p[2]);
    case SmoothForm::linear: return p[0] + p[1] * u;
    case SmoothForm::quadratic: return p[0] + u * (p[1] + u * p[2]);
  }
  throw std::invalid_argument("smooth fit: unknown form");
}

std::vector<double> smooth_gradient(SmoothForm f, double x_ref, const std::vector<double>& p, double x) {
  const double u = x - x_ref;
  switch (f) {
    case SmoothForm::gfp_exp: {
      const double e = std::exp(-u / p[2]);
      return {1.0, e, p[1] * e * u / (p[2] * p[2])};
    }
    case SmoothForm::linear: return {1.0, u};
    case SmoothForm::quadratic: return {1.0, u, u * u};
  }
  throw std::invalid_argument("smooth fit: unknown form");
}

double smooth_slope(SmoothForm f, double x_ref, const std::vector<double>& p, double x) {
  const double u = x - x_ref;
  switch (f) {
    case SmoothForm::gfp_exp: return -p[1] / p[2] * std::exp(-u / p[2]);
    case SmoothForm::linear: return p[1];
    case SmoothForm::quadratic: return p[1] + 2 * p[2] * u;
  }
  throw std::invalid_argument("smooth fit: unknown form");
}

double SmoothFit::eval(double x) const {
  check_params(*this);
  return smooth_eval(form, x_ref, params, x);
}

std::vector<double> SmoothFit::gradient(double x) const {
  check_params(*this);
  return smooth_gradient(form, x_ref, params, x);
}

double SmoothFit::stderr_at(double x) const {
  const std::vector<double> g = gradient(x);
  const std::size_t n = g.size();
  if (covariance.size() != n * n)
    throw std::invalid_argument("smooth fit " + table + " at R = " + num(ratio) + " (" + to_string(form) +
                                "): covariance has " + std::to_string(covariance.size()) + " entries, expected " +
                                std::to_string(n) + " x " + std::to_string(n));
  double v = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) v += g[i] * covariance[i * n + j] * g[j];
  // A positive semi-definite C gives v >= 0; round-off of nearly singular C may
  // leave a tiny negative residue, which is zero variance.
  return std::sqrt(v > 0.0 ? v : 0.0);
}

void SmoothFit::validate(const std::string& where) const {
  auto fail = [&](const std::string& field, const std::string& value, const std::string& why) {
    throw std::invalid_argument(where + ": " + field + " = " + value + ": " + why);
  };
  auto finite = [&](const std::string& field, double v) {
    if (!std::isfinite(v)) fail(field, num(v), "must be finite");
  };
  if (table != "F" && table != "G") fail("table", "\"" + table + "\"", "must be \"F\" or \"G\"");
  if (!(ratio > 0.0) || !std::isfinite(ratio)) fail("ratio", num(ratio), "must be finite and > 0");
  if (form != SmoothForm::gfp_exp && form != SmoothForm::linear && form != SmoothForm::quadratic)
    fail("form", std::to_string(static_cast<int>(form)), "is not a smooth form (known: gfp_exp, linear, quadratic)");
  const std::vector<std::string>& names = smooth_param_names(form);
  const std::size_t np = names.size();
  if (params.size() != np)
    fail("params", std::to_string(params.size()) + " values",
         "the form " + to_string(form) + " has " + std::to_string(np) + " parameters");
  for (std::size_t k = 0; k < np; ++k) finite("params[" + std::to_string(k) + "] (" + names[k] + ")", params[k]);
  if (form == SmoothForm::gfp_exp && !(params[2] > 0.0))
    fail("params[2] (lambda)", num(params[2]), "the decay length of gfp_exp must be > 0");
  if (covariance.size() != np * np)
    fail("covariance", std::to_string(covariance.size()) + " values",
         "expected " + std::to_string(np) + " x " + std::to_string(np) + " = " + std::to_string(np * np));
  for (std::size_t i = 0; i < np; ++i)
    for (std::size_t j = 0; j < np; ++j)
      finite("covariance[" + std::to_string(i) + "][" + std::to_string(j) + "]", covariance[i * np + j]);
  for (std::size_t i = 0; i < np; ++i)
    if (covariance[i * np + i] < 0.0)
      fail("covariance[" + std::to_string(i) + "][" + std::to_string(i) + "]", num(covariance[i * np + i]),
           "a variance must be >= 0");
  for (std::size_t i = 0; i < np; ++i)
    for (std::size_t j = i + 1; j < np; ++j) {
      const double a = covariance[i * np + j], b = covariance[j * np + i];
      const double scale = std::sqrt(covariance[i * np + i] * covariance[j * np + j]);
      if (std::abs(a - b) > kSymmetryTol * std::max({std::abs(a), std::abs(b), scale}))
        fail("covariance[" + std::to_string(i) + "][" + std::to_string(j) + "]", num(a),
             "differs from covariance[" + std::to_string(j) + "][" + std::to_string(i) + "] = " + num(b) +
                 " (a covariance is symmetric)");
    }
  finite("x_ref", x_ref);
  finite("x_min", x_min);
  finite("x_max", x_max);
  if (x_min > x_max) fail("x_min", num(x_min), "exceeds x_max = " + num(x_max));
  finite("chi2", chi2);
  if (chi2 < 0.0) fail("chi2", num(chi2), "must be >= 0");
  // points = 0: a fit quoted from a publication (builtin:paper), not fitted here; dof 0
  if (points != 0 && points < static_cast<int>(np))
    fail("points", std::to_string(points),
         "fewer than the form's " + std::to_string(np) + " parameters (0 for a quoted fit)");
  if (points == 0 && dof != 0) fail("dof", std::to_string(dof), "must be 0 for a quoted fit (points = 0)");
  if (points != 0 && dof != points - static_cast<int>(np))
    fail("dof", std::to_string(dof), "must be points - parameters = " + std::to_string(points) + " - " +
                                         std::to_string(np) + " = " + std::to_string(points - static_cast<int>(np)));
  finite("birge", birge);
  if (birge < 1.0) fail("birge", num(birge), "the Birge factor max(1, sqrt(chi2/dof)) is >= 1");
  finite("loo", loo);
  if (loo < 0.0) fail("loo", num(loo), "a mean of squares must be >= 0");
}

}  // namespace segflux::laws
