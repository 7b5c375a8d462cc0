// Table: PCHIP in x along each R row, `none` or `log` in R (see table.hpp).
//
// Node derivatives follow Fritsch & Carlson, SIAM J. Numer. Anal. 17, 238 (1980)
// with the weighted-harmonic-mean interior formula of Fritsch & Butland, SIAM J.
// Sci. Stat. Comput. 5, 300 (1984) and the shape-preserving three-point end
// formula (as in Moler, "Numerical Computing with MATLAB", §3.6):
//   δ_k = (y_{k+1} − y_k)/h_k,
//   d_k = 0 if δ_{k−1} δ_k ≤ 0, else (w1 + w2)/(w1/δ_{k−1} + w2/δ_k),
//         w1 = 2h_k + h_{k−1}, w2 = h_k + 2h_{k−1};
//   d_0 = ((2h_0 + h_1)δ_0 − h_0 δ_1)/(h_0 + h_1), set to 0 if its sign differs
//         from δ_0, limited to 3δ_0 if δ_0 and δ_1 differ in sign (same at the end).
// These derivatives satisfy the Fritsch–Carlson monotonicity region (α, β ≤ 3),
// so monotone data give a monotone interpolant with no overshoot, and linear
// data are reproduced exactly (all δ equal ⇒ all d equal δ).
// On [x_i, x_{i+1}] with t = (x − x_i)/h the Hermite cubic is stored as
//   p(t) = y_i + t h d_i + t² (3Δ − 2h d_i − h d_{i+1}) + t³ (−2Δ + h d_i + h d_{i+1}),
// Δ = y_{i+1} − y_i, so that evaluation is one Horner polynomial.
#include "segflux/laws/table.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace segflux::laws {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s;
}

// Relative tolerance for "R is this calibrated row": d_c/d computed from two
// diameters (6e-3/1.5e-3) is not exactly 4.
constexpr double kRatioTol = 1e-9;
// A grid is treated as uniform when every node is within this fraction of the
// step of x_0 + i h; the resulting shift in t is below 1e-11 (negligible).
constexpr double kUniformTol = 1e-11;
/// The largest |value| a table of dimensionless law coefficients may hold.
constexpr double kMaxCoefficient = 1e6;

double sgn(double v) { return (v > 0.0) - (v < 0.0); }

void pchip_slopes(const double* x, const double* y, std::size_t n, double* d) {
  if (n == 2) {
    d[0] = d[1] = (y[1] - y[0]) / (x[1] - x[0]);
    return;
  }
  std::vector<double> h(n - 1), del(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = x[k + 1] - x[k];
    del[k] = (y[k + 1] - y[k]) / h[k];
  }
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (del[k - 1] * del[k] <= 0.0) {
      d[k] = 0.0;
    } else {
      const double w1 = 2.0 * h[k] + h[k - 1], w2 = h[k] + 2.0 * h[k - 1];
      d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
    }
  }
  auto end = [](double h0, double h1, double d0, double d1) {
    double s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if (sgn(s) != sgn(d0)) s = 0.0;
    else if (sgn(d0) != sgn(d1) && std::abs(s) > 3.0 * std::abs(d0)) s = 3.0 * d0;
    return s;
  };
  d[0] = end(h[0], h[1], del[0], del[1]);
  d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
}

}  // namespace

std::string to_string(OutOfRange p) { return p == OutOfRange::clamp ? "clamp" : "error"; }

OutOfRange out_of_range_from_string(const std::string& s) {
  if (s == "error") return OutOfRange::error;
  if (s == "clamp") return OutOfRange::clamp;
  throw std::invalid_argument("unknown out-of-range policy \"" + s + "\" (known: error, clamp)");
}

std::string to_string(RatioInterpolation r) { return r == RatioInterpolation::log ? "log" : "none"; }

RatioInterpolation ratio_interpolation_from_string(const std::string& s) {
  if (s == "none") return RatioInterpolation::none;
  if (s == "log") return RatioInterpolation::log;
  throw std::invalid_argument("unknown ratio interpolation \"" + s + "\" (known: none, log)");
}

Table::Table(std::string name, std::string x_name, std::vector<double> x, std::vector<double> ratios,
             std::vector<double> values, std::vector<double> stderrs, std::vector<int> count,
             RatioInterpolation r_interp, bool ratio_independent)
    : name_(std::move(name)), x_name_(std::move(x_name)), x_(std::move(x)), ratios_(std::move(ratios)),
      values_(std::move(values)), stderr_(std::move(stderrs)), count_(std::move(count)),
      r_interp_(r_interp), ratio_independent_(ratio_independent) {
  const std::string who = "table " + name_ + ": ";
  auto fail = [&](const std::string& m) { throw std::invalid_argument(who + m); };
  if (r_interp_ != RatioInterpolation::none && r_interp_ != RatioInterpolation::log)
    fail("unknown ratio interpolation " + std::to_string(static_cast<int>(r_interp_)));
  const std::size_t nx = x_.size(), nr = ratios_.size();
  if (nx < 2) fail(x_name_ + " grid has " + std::to_string(nx) + " node(s), at least 2 are needed");
  for (std::size_t i = 0; i < nx; ++i) {
    if (!std::isfinite(x_[i])) fail(x_name_ + "[" + std::to_string(i) + "] = " + num(x_[i]) + " is not finite");
    if (i > 0 && !(x_[i] > x_[i - 1]))
      fail(x_name_ + "[" + std::to_string(i) + "] = " + num(x_[i]) + " is not greater than " + x_name_ + "[" +
           std::to_string(i - 1) + "] = " + num(x_[i - 1]) + " (the grid must be strictly increasing)");
  }
  if (nr < 1) fail("no size-ratio row");
  for (std::size_t k = 0; k < nr; ++k) {
    if (!std::isfinite(ratios_[k]) || ratios_[k] <= 0.0)
      fail("ratio[" + std::to_string(k) + "] = " + num(ratios_[k]) + " must be finite and > 0");
    if (k > 0 && !(ratios_[k] > ratios_[k - 1]))
      fail("ratio[" + std::to_string(k) + "] = " + num(ratios_[k]) + " is not greater than ratio[" +
           std::to_string(k - 1) + "] = " + num(ratios_[k - 1]) + " (ratios must be strictly increasing)");
  }
  if (ratio_independent_ && nr != 1)
    fail("ratio_independent requires exactly one ratio row, got " + std::to_string(nr));
  const std::size_t n = nr * nx;
  auto check_size = [&](const char* what, std::size_t got) {
    if (got != n)
      fail(std::string(what) + " has " + std::to_string(got) + " entries, expected ratios × " + x_name_ + " = " +
           std::to_string(nr) + " × " + std::to_string(nx) + " = " + std::to_string(n));
  };
  check_size("values", values_.size());
  check_size("stderr", stderr_.size());
  check_size("count", count_.size());
  for (std::size_t j = 0; j < n; ++j) {
    const std::string at = "[ratio " + num(ratios_[j / nx]) + ", " + x_name_ + " " + num(x_[j % nx]) + "]";
    if (!std::isfinite(values_[j])) fail("value" + at + " = " + num(values_[j]) + " is not finite");
    // F, G, C_d and a are dimensionless coefficients of order 0.01–100; a huge finite value
    // (a corrupt or hand-edited file) would otherwise surface far away, as w = inf in a scene
    if (std::abs(values_[j]) > kMaxCoefficient)
      fail("value" + at + " = " + num(values_[j]) + ": |value| > " + num(kMaxCoefficient) +
           " cannot be a dimensionless law coefficient");
    if (!std::isnan(stderr_[j]) && !(stderr_[j] >= 0.0 && std::isfinite(stderr_[j])))
      fail("stderr" + at + " = " + num(stderr_[j]) + " must be >= 0 (or NaN when unknown)");
    if (count_[j] < 0) fail("count" + at + " = " + std::to_string(count_[j]) + " must be >= 0");
  }

  slopes_.resize(n);
  for (std::size_t k = 0; k < nr; ++k) pchip_slopes(x_.data(), values_.data() + k * nx, nx, slopes_.data() + k * nx);
  inv_h_.resize(nx - 1);
  for (std::size_t i = 0; i + 1 < nx; ++i) inv_h_[i] = 1.0 / (x_[i + 1] - x_[i]);
  coef_.resize(nr * (nx - 1) * 4);
  for (std::size_t k = 0; k < nr; ++k)
    for (std::size_t i = 0; i + 1 < nx; ++i) {
      const double h = x_[i + 1] - x_[i];
      const double y0 = values_[k * nx + i], y1 = values_[k * nx + i + 1];
      const double hd0 = h * slopes_[k * nx + i], hd1 = h * slopes_[k * nx + i + 1];
      const double dy = y1 - y0;
      double* c = coef_.data() + (k * (nx - 1) + i) * 4;
      c[0] = y0;
      c[1] = hd0;
      c[2] = 3.0 * dy - 2.0 * hd0 - hd1;
      c[3] = -2.0 * dy + hd0 + hd1;
    }
  const double step = (x_.back() - x_.front()) / static_cast<double>(nx - 1);
  uniform_ = true;
  for (std::size_t i = 0; i < nx && uniform_; ++i)
    uniform_ = std::abs(x_[i] - (x_.front() + static_cast<double>(i) * step)) <= kUniformTol * step;
  inv_step_ = uniform_ ? 1.0 / step : 0.0;
}

void Table::require_positive(const std::string& why) const {
  const std::size_t nx = x_.size();
  for (std::size_t j = 0; j < values_.size(); ++j)
    if (!(values_[j] > 0.0))
      throw std::invalid_argument("table " + name_ + ": value[ratio " + num(ratios_[j / nx]) + ", " + x_name_ + " " +
                                  num(x_[j % nx]) + "] = " + num(values_[j]) + ": " + why);
}

void Table::resolve_ratio(double ratio, OutOfRange policy, int& lo, int& hi, double& w_hi) const {
  if (x_.empty()) throw std::logic_error("table: evaluating an empty (default-constructed) table");
  hi = -1;
  w_hi = 0.0;
  lo = 0;
  if (ratio_independent_) return;  // one row, R ignored
  if (!(ratio > 0.0) || !std::isfinite(ratio))
    throw OutOfRangeError("table " + name_ + ": size ratio R = " + num(ratio) + " must be finite and > 0");
  const int nr = static_cast<int>(ratios_.size());
  for (int k = 0; k < nr; ++k)
    if (std::abs(ratio - ratios_[k]) <= kRatioTol * ratios_[k]) {
      lo = k;
      return;
    }
  // The ratio is never clamped, under either policy: a law calibrated at R = 4
  // says nothing of R = 1 or R = 8, and borrowing the nearest row would be silent.
  (void)policy;
  if (ratio < ratios_.front() || ratio > ratios_.back())
    throw OutOfRangeError("table " + name_ + ": size ratio R = " + num(ratio) +
                          " is outside the calibrated ratios [" + num(ratios_.front()) + ", " +
                          num(ratios_.back()) + "] (calibrated: " + list(ratios_) +
                          "; the ratio is never clamped: policy 'clamp' applies to " + x_name_ + " only)");
  if (r_interp_ == RatioInterpolation::none)
    throw OutOfRangeError("table " + name_ + ": size ratio R = " + num(ratio) +
                          " is not calibrated (calibrated ratios: " + list(ratios_) +
                          "; ratio interpolation 'none' does not interpolate between them, and the ratio is "
                          "never clamped)");
  int k = 0;
  while (ratios_[k + 1] < ratio) ++k;
  lo = k;
  hi = k + 1;
  w_hi = std::log(ratio / ratios_[k]) / std::log(ratios_[k + 1] / ratios_[k]);
}

void Table::check_x(double x, double ratio, OutOfRange policy) const {
  if (std::isnan(x))
    throw OutOfRangeError("table " + name_ + ": " + x_name_ + " is NaN (R = " + num(ratio) + ")");
  if (policy == OutOfRange::error && (x < x_.front() || x > x_.back()))
    throw OutOfRangeError("table " + name_ + ": " + x_name_ + " = " + num(x) + " is outside the calibrated range [" +
                          num(x_.front()) + ", " + num(x_.back()) + "]" +
                          (ratio_independent_ ? std::string() : " at R = " + num(ratio)) +
                          " (policy 'error', use 'clamp' to evaluate at the edge)");
}

TableRow Table::at_ratio(double ratio, OutOfRange policy) const {
  int lo, hi;
  double w;
  resolve_ratio(ratio, policy, lo, hi, w);
  const std::size_t ni = x_.size() - 1;
  TableRow r;
  r.x_ = x_.data();
  r.inv_h_ = inv_h_.data();
  r.c_lo_ = coef_.data() + static_cast<std::size_t>(lo) * ni * 4;
  r.c_hi_ = hi >= 0 ? coef_.data() + static_cast<std::size_t>(hi) * ni * 4 : nullptr;
  r.w_hi_ = w;
  r.x_min_ = x_.front();
  r.x_max_ = x_.back();
  r.inv_step_ = inv_step_;
  r.n_intervals_ = static_cast<int>(ni);
  r.uniform_ = uniform_;
  return r;
}

double Table::operator()(double x, double ratio, OutOfRange policy) const {
  const TableRow r = at_ratio(ratio, policy);
  check_x(x, ratio, policy);
  return r.eval_clamped(x);
}

double Table::stderr_at(double x, double ratio, OutOfRange policy) const {
  int lo, hi;
  double w;
  resolve_ratio(ratio, policy, lo, hi, w);
  check_x(x, ratio, policy);
  const double xc = std::clamp(x, x_.front(), x_.back());
  const std::size_t nx = x_.size();
  std::size_t i = static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), xc) - x_.begin());
  i = std::min(i == 0 ? 0 : i - 1, nx - 2);
  const double t = (xc - x_[i]) * inv_h_[i];
  auto row = [&](int k) {
    const double* s = stderr_.data() + static_cast<std::size_t>(k) * nx;
    if (t == 0.0) return s[i];  // at a node, a NaN neighbour must not leak in
    if (t == 1.0) return s[i + 1];
    return (1.0 - t) * s[i] + t * s[i + 1];
  };
  const double v = row(lo);
  return hi < 0 ? v : (1.0 - w) * v + w * row(hi);
}

bool Table::covers_ratio(double ratio) const {
  if (x_.empty()) return false;
  if (ratio_independent_) return true;
  if (!(ratio > 0.0) || !std::isfinite(ratio)) return false;
  for (double r : ratios_)
    if (std::abs(ratio - r) <= kRatioTol * r) return true;
  return r_interp_ == RatioInterpolation::log && ratio > ratios_.front() && ratio < ratios_.back();
}

}  // namespace segflux::laws
