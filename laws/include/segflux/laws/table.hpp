#pragma once
// A calibrated law table: values on a grid of x (μ for F and G, I for C_d and a)
// and of the size ratio R = d_c/d, each node with its standard error and the
// number of DEM runs behind it.
//
// Interpolation:
//  * in x: monotone piecewise-cubic Hermite (Fritsch–Carlson PCHIP) along each R
//    row — it preserves the monotonicity of the data, so an exponential fit
//    sampled on the grid stays monotone and never overshoots between nodes;
//  * in R: `none` (only calibrated ratios; anything else is an error listing
//    them), or `log` (linear in ln R between adjacent rows). ln R is the natural
//    variable: fig. 6 of GFP 2016 spans 0.5 ≤ R ≤ 10 and R and 1/R play mirror
//    roles for a large or small intruder.
// A table with one R row and `ratio_independent = true` ignores R (e.g. a(I)).
//
// Out of range: x outside [x_min, x_max] is by default an OutOfRangeError naming
// the table, the value and the calibrated range; OutOfRange::clamp evaluates at
// the nearest edge of x instead. The ratio is never clamped: R outside the rows,
// or strictly between two rows under `none`, is an OutOfRangeError under either
// policy, naming the table, R and the calibrated ratios (borrowing the nearest
// row would silently give a law calibrated at another size ratio).
//
// Hot loops: Table::at_ratio(R) resolves the ratio once and returns a TableRow,
// whose inline eval_clamped(x) does no allocation, no virtual call and throws
// nothing; on a uniform x grid (detected at construction) the interval is found
// by one multiplication instead of a binary search. The node derivatives are
// turned into per-interval cubic coefficients at construction, so one
// evaluation is an index computation plus a Horner polynomial (two when
// blending two R rows).
#include <stdexcept>
#include <string>
#include <vector>

namespace segflux::laws {

enum class OutOfRange { error, clamp };
enum class RatioInterpolation { none, log };

struct OutOfRangeError : std::out_of_range {
  using std::out_of_range::out_of_range;
};

std::string to_string(OutOfRange p);
OutOfRange out_of_range_from_string(const std::string& s);            ///< "error" | "clamp"
std::string to_string(RatioInterpolation r);
RatioInterpolation ratio_interpolation_from_string(const std::string& s);  ///< "none" | "log"

class Table;

/// A Table resolved at one size ratio (see Table::at_ratio). Holds pointers into
/// the Table: valid while that Table object lives and is not modified.
class TableRow {
 public:
  /// x inside [x_min, x_max]; false for NaN.
  bool contains(double x) const noexcept { return x >= x_min_ && x <= x_max_; }
  /// Value at x clamped into [x_min, x_max] (NaN is mapped to x_min, so the
  /// caller must check contains() or isnan when it needs the error policy).
  inline double eval_clamped(double x) const noexcept;
  double x_min() const noexcept { return x_min_; }
  double x_max() const noexcept { return x_max_; }

 private:
  friend class Table;
  inline double eval_row(const double* c, int i, double t) const noexcept {
    const double* q = c + 4 * i;
    return q[0] + t * (q[1] + t * (q[2] + t * q[3]));
  }
  const double* x_ = nullptr;      // nodes
  const double* inv_h_ = nullptr;  // 1/(x[i+1] − x[i])
  const double* c_lo_ = nullptr;   // cubic coefficients of the lower (or only) row
  const double* c_hi_ = nullptr;   // upper row when blending in ln R, else nullptr
  double w_hi_ = 0.0;              // weight of the upper row
  double x_min_ = 0.0, x_max_ = 0.0, inv_step_ = 0.0;
  int n_intervals_ = 0;
  bool uniform_ = false;
};

class Table {
 public:
  Table() = default;
  /// x: strictly increasing (≥ 2 nodes); ratios: strictly increasing (≥ 1);
  /// values/stderr/count: row-major [i_ratio * x.size() + i_x]. stderr may be
  /// NaN where unknown. Throws std::invalid_argument naming `name`.
  Table(std::string name, std::string x_name, std::vector<double> x, std::vector<double> ratios,
        std::vector<double> values, std::vector<double> stderr_, std::vector<int> count,
        RatioInterpolation r_interp, bool ratio_independent = false);

  /// Interpolated value at (x, R). Thread-safe (const, no caches).
  double operator()(double x, double ratio, OutOfRange policy = OutOfRange::error) const;
  /// Interpolated standard error (same weights as the value, linear in x).
  double stderr_at(double x, double ratio, OutOfRange policy = OutOfRange::error) const;

  /// Resolve R once for many evaluations in x (hot loops). Throws
  /// OutOfRangeError exactly as operator() does for that R.
  TableRow at_ratio(double ratio, OutOfRange policy = OutOfRange::error) const;

  bool covers_ratio(double ratio) const;  ///< true when R is a row or between rows under `log`
  const std::string& name() const { return name_; }
  const std::string& x_name() const { return x_name_; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& ratios() const { return ratios_; }
  const std::vector<double>& values() const { return values_; }
  const std::vector<double>& stderrs() const { return stderr_; }
  const std::vector<int>& counts() const { return count_; }
  RatioInterpolation ratio_interpolation() const { return r_interp_; }
  bool ratio_independent() const { return ratio_independent_; }
  /// Throws std::invalid_argument "table NAME: value[ratio R, X x] = v: `why`" at the
  /// first node whose value is not > 0 (a law that is positive by its meaning: the
  /// drag coefficient C_d, the diffusivity coefficient a).
  void require_positive(const std::string& why) const;
  double x_min() const { return x_.front(); }
  double x_max() const { return x_.back(); }
  bool uniform_x() const { return uniform_; }  ///< x grid uniform to 1e-11 of the step

 private:
  std::string name_, x_name_;
  std::vector<double> x_, ratios_, values_, stderr_;
  std::vector<int> count_;
  std::vector<double> slopes_;  // PCHIP node derivatives, same layout as values_
  std::vector<double> coef_;    // per row, per interval: c0..c3 of the cubic in t ∈ [0, 1]
  std::vector<double> inv_h_;   // 1/(x[i+1] − x[i])
  bool uniform_ = false;
  double inv_step_ = 0.0;       // (n − 1)/(x_max − x_min) when uniform_
  // Row indices and upper-row weight for R; throws OutOfRangeError.
  void resolve_ratio(double ratio, OutOfRange policy, int& lo, int& hi, double& w_hi) const;
  void check_x(double x, double ratio, OutOfRange policy) const;
  RatioInterpolation r_interp_ = RatioInterpolation::none;
  bool ratio_independent_ = false;
};

inline double TableRow::eval_clamped(double x) const noexcept {
  x = x > x_min_ ? x : x_min_;  // also maps NaN to x_min
  x = x < x_max_ ? x : x_max_;
  int i;
  double t;
  if (uniform_) {
    const double u = (x - x_min_) * inv_step_;
    i = static_cast<int>(u);
    i = i < n_intervals_ - 1 ? i : n_intervals_ - 1;
    t = u - static_cast<double>(i);
  } else {
    int lo = 0, hi = n_intervals_;  // invariant: x_[lo] <= x, and x < x_[hi] or hi is the last node
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      if (x_[mid] <= x) lo = mid; else hi = mid;
    }
    i = lo;
    t = (x - x_[i]) * inv_h_[i];
  }
  const double v = eval_row(c_lo_, i, t);
  if (c_hi_ == nullptr) return v;
  return v + w_hi_ * (eval_row(c_hi_, i, t) - v);
}

}  // namespace segflux::laws
