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
// Out of range (x outside [x_min, x_max] or R outside the rows): by default an
// OutOfRangeError naming the table, the value and the calibrated range;
// OutOfRange::clamp evaluates at the nearest edge instead.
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
  double x_min() const { return x_.front(); }
  double x_max() const { return x_.back(); }

 private:
  std::string name_, x_name_;
  std::vector<double> x_, ratios_, values_, stderr_;
  std::vector<int> count_;
  std::vector<double> slopes_;  // PCHIP node derivatives, same layout as values_
  RatioInterpolation r_interp_ = RatioInterpolation::none;
  bool ratio_independent_ = false;
};

}  // namespace segflux::laws
