#include "segflux/calibrate/smooth_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

namespace segflux::calibrate {

using laws::SmoothForm;
using laws::smooth_eval;
using laws::smooth_gradient;
using laws::smooth_slope;

namespace {
std::string num(double v) {
  std::ostringstream os;
  os.precision(8);
  os << v;
  return os.str();
}
// bounds of the decay length p2 of gfp_exp (μ units): below 1e-3 the exponential is
// a step between two points, above 10 a straight line over any μ range measured
const double kLnLmin = std::log(1e-3), kLnLmax = std::log(10.0);
}  // namespace

namespace {
// Internal parameters q: p, except q2 = ln p2 for gfp_exp.
std::vector<double> p_of_q(SmoothForm f, const Eigen::VectorXd& q) {
  std::vector<double> p(q.data(), q.data() + q.size());
  if (f == SmoothForm::gfp_exp) p[2] = std::exp(q[2]);
  return p;
}

struct Solve {
  Eigen::VectorXd q;
  std::vector<double> s;  // effective σ per point
  double chi2 = INFINITY;
  bool at_bound = false;
};

// LM at fixed effective errors s.
double lm(const std::vector<SmoothPoint>& pts, SmoothForm f, double x_ref, const std::vector<double>& s,
          Eigen::VectorXd& q) {
  const int n = static_cast<int>(pts.size()), m = static_cast<int>(q.size());
  auto eval = [&](const Eigen::VectorXd& qq, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    const std::vector<double> p = p_of_q(f, qq);
    r.resize(n);
    if (J) J->resize(n, m);
    for (int i = 0; i < n; ++i) {
      r[i] = (pts[i].y - smooth_eval(f, x_ref, p, pts[i].x)) / s[i];
      if (J) {
        std::vector<double> g = smooth_gradient(f, x_ref, p, pts[i].x);
        if (f == SmoothForm::gfp_exp) g[2] *= p[2];  // ∂/∂ln p2
        for (int k = 0; k < m; ++k) (*J)(i, k) = g[k] / s[i];
      }
    }
  };
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  eval(q, r, &J);
  double chi2 = r.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < 300; ++it) {
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::MatrixXd Ad = A;
    for (int k = 0; k < m; ++k) Ad(k, k) += lambda * std::max(A(k, k), 1e-300);
    const Eigen::VectorXd step = Ad.ldlt().solve(g);
    if (!step.allFinite()) break;
    Eigen::VectorXd qn = q + step;
    if (f == SmoothForm::gfp_exp) qn[2] = std::clamp(qn[2], kLnLmin, kLnLmax);
    Eigen::VectorXd rn;
    eval(qn, rn, nullptr);
    const double c = rn.squaredNorm();
    if (std::isfinite(c) && c <= chi2) {
      const bool converged = chi2 - c <= 1e-13 * (1 + chi2) && step.norm() <= 1e-10 * (1 + q.norm());
      q = qn, chi2 = c, lambda = std::max(lambda * 0.3, 1e-12);
      eval(q, r, &J);
      if (converged) break;
    } else {
      lambda *= 10;
      if (lambda > 1e14) break;
    }
  }
  return chi2;
}

// LM with the effective variance re-evaluated at the fitted slope until it settles.
Solve solve(const std::vector<SmoothPoint>& pts, SmoothForm f, double x_ref, Eigen::VectorXd q) {
  Solve out;
  std::vector<double> s(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) s[i] = pts[i].y_err;
  for (int pass = 0; pass < 12; ++pass) {
    out.chi2 = lm(pts, f, x_ref, s, q);
    const std::vector<double> p = p_of_q(f, q);
    double change = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double sl = smooth_slope(f, x_ref, p, pts[i].x);
      const double ns = std::sqrt(pts[i].y_err * pts[i].y_err + sl * sl * pts[i].x_err * pts[i].x_err);
      change = std::max(change, std::fabs(ns - s[i]) / s[i]);
      s[i] = ns;
    }
    if (change < 1e-10) break;
  }
  // χ² with the final weights
  const std::vector<double> p = p_of_q(f, q);
  out.chi2 = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double r = (pts[i].y - smooth_eval(f, x_ref, p, pts[i].x)) / s[i];
    out.chi2 += r * r;
  }
  out.q = q, out.s = s;
  out.at_bound = f == SmoothForm::gfp_exp && (q[2] <= kLnLmin + 1e-6 || q[2] >= kLnLmax - 1e-6);
  return out;
}

// Starting points: weighted linear least squares in the parameters that enter linearly.
std::vector<Eigen::VectorXd> starts(const std::vector<SmoothPoint>& pts, SmoothForm f, double x_ref) {
  const int n = static_cast<int>(pts.size());
  auto lsq = [&](auto basis, int m) {
    Eigen::MatrixXd X(n, m);
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) {
      const double w = 1.0 / pts[i].y_err;
      for (int k = 0; k < m; ++k) X(i, k) = basis(pts[i].x, k) * w;
      y[i] = pts[i].y * w;
    }
    return Eigen::VectorXd(X.colPivHouseholderQr().solve(y));
  };
  std::vector<Eigen::VectorXd> out;
  if (f == SmoothForm::gfp_exp) {
    for (double L : {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 2.0}) {
      const Eigen::VectorXd c = lsq([&](double x, int k) { return k == 0 ? 1.0 : std::exp(-(x - x_ref) / L); }, 2);
      Eigen::VectorXd q(3);
      q << c[0], c[1], std::log(L);
      if (q.allFinite()) out.push_back(q);
    }
  } else {
    const int m = static_cast<int>(laws::smooth_param_names(f).size());
    out.push_back(lsq([&](double x, int k) { return std::pow(x - x_ref, k); }, m));
  }
  return out;
}
}  // namespace

bool fit_smooth_form(const std::vector<SmoothPoint>& pts, SmoothForm form, double x_ref, laws::SmoothFit& out,
                     std::string& why) {
  const int n = static_cast<int>(pts.size()), m = static_cast<int>(laws::smooth_param_names(form).size());
  if (n < m + 2) {
    why = std::to_string(n) + " point(s), a " + laws::to_string(form) + " fit needs > parameters + 1 = " +
          std::to_string(m + 1);
    return false;
  }
  double x_lo = INFINITY, x_hi = -INFINITY;
  for (const auto& p : pts) x_lo = std::min(x_lo, p.x), x_hi = std::max(x_hi, p.x);
  if (!(x_hi > x_lo)) {
    why = "all points at mu = " + num(x_lo);
    return false;
  }
  Solve best;
  for (const Eigen::VectorXd& q0 : starts(pts, form, x_ref)) {
    Solve s = solve(pts, form, x_ref, q0);
    if (std::isfinite(s.chi2) && s.chi2 < best.chi2) best = s;
  }
  if (!std::isfinite(best.chi2)) {
    why = "no convergence";
    return false;
  }
  const std::vector<double> p = p_of_q(form, best.q);
  if (best.at_bound) {
    why = "the decay length runs to its bound (" + num(p[2]) + "): the points do not determine an exponential";
    return false;
  }
  Eigen::MatrixXd J(n, m);
  for (int i = 0; i < n; ++i) {
    const std::vector<double> g = smooth_gradient(form, x_ref, p, pts[i].x);
    for (int k = 0; k < m; ++k) J(i, k) = g[k] / best.s[i];
  }
  const Eigen::MatrixXd A = J.transpose() * J;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  const double emax = es.eigenvalues().maxCoeff(), emin = es.eigenvalues().minCoeff();
  if (!(emin > 1e-13 * emax)) {
    why = "singular normal matrix (parameters not determined by the points)";
    return false;
  }
  const int dof = n - m;
  const double scale = std::max(1.0, best.chi2 / dof);
  const Eigen::MatrixXd C = A.inverse() * scale;
  out.form = form;
  out.x_ref = x_ref;
  out.params = p;
  out.covariance.assign(C.data(), C.data() + m * m);  // symmetric: storage order does not matter
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) out.covariance[a * m + b] = 0.5 * (C(a, b) + C(b, a));
  out.x_min = x_lo, out.x_max = x_hi;
  out.chi2 = best.chi2, out.dof = dof, out.birge = std::sqrt(scale);
  out.points = n;
  // leave-one-out, each refit started from the full fit
  double loo = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<SmoothPoint> rest;
    rest.reserve(n - 1);
    for (int j = 0; j < n; ++j)
      if (j != i) rest.push_back(pts[j]);
    const Solve s = solve(rest, form, x_ref, best.q);
    const double r = (pts[i].y - smooth_eval(form, x_ref, p_of_q(form, s.q), pts[i].x)) / best.s[i];
    loo += r * r;
  }
  out.loo = loo / n;
  out.chosen = false;
  return true;
}

SmoothChoice fit_smooth(const std::vector<SmoothPoint>& pts, double x_ref, const std::string& table, double ratio) {
  for (const auto& p : pts) {
    if (!(std::isfinite(p.x) && std::isfinite(p.y)))
      throw std::invalid_argument("smooth fit of " + table + " at R = " + num(ratio) + ": run " + p.run + ": point (" +
                                  num(p.x) + ", " + num(p.y) + ") is not finite");
    if (!(std::isfinite(p.y_err) && p.y_err > 0) || !(std::isfinite(p.x_err) && p.x_err >= 0))
      throw std::invalid_argument("smooth fit of " + table + " at R = " + num(ratio) + ": run " + p.run +
                                  ": errors (" + num(p.x_err) + ", " + num(p.y_err) + ") must be finite, y error > 0");
  }
  SmoothChoice c;
  for (SmoothForm f : {SmoothForm::gfp_exp, SmoothForm::linear, SmoothForm::quadratic}) {
    laws::SmoothFit s;
    std::string why;
    if (!fit_smooth_form(pts, f, x_ref, s, why)) {
      c.notes.push_back(table + " at R = " + num(ratio) + ": form " + laws::to_string(f) + " not considered: " + why);
      continue;
    }
    s.table = table, s.ratio = ratio;
    c.fits.push_back(std::move(s));
  }
  for (int k = 0; k < static_cast<int>(c.fits.size()); ++k) {
    if (c.chosen < 0) {
      c.chosen = k;
      continue;
    }
    const auto& a = c.fits[k];
    const auto& b = c.fits[c.chosen];
    const double tol = 1e-9 * std::max(a.loo, b.loo);
    if (a.loo < b.loo - tol ||
        (std::fabs(a.loo - b.loo) <= tol && static_cast<int>(laws::smooth_param_names(a.form).size()) < static_cast<int>(laws::smooth_param_names(b.form).size())))
      c.chosen = k;
  }
  if (c.chosen >= 0) c.fits[c.chosen].chosen = true;
  return c;
}

}  // namespace segflux::calibrate
