#pragma once
// Compensated (Neumaier) summation: the mass and the log-space march add up to
// 1e5 terms and the tests ask for 1e-12 relative, beyond what a naive sum of
// that many terms guarantees (error ~ n·eps). Neumaier, ZAMM 54 (1974) 39.
#include <cmath>
#include <limits>

namespace segflux::solvers::detail {

class NeumaierSum {
 public:
  void add(double x) {
    const double t = sum_ + x;
    if (std::isfinite(t)) {
      comp_ += (std::fabs(sum_) >= std::fabs(x)) ? (sum_ - t) + x : (x - t) + sum_;
    }
    sum_ = t;
  }
  double value() const { return std::isfinite(sum_) ? sum_ + comp_ : sum_; }

 private:
  double sum_ = 0.0;
  double comp_ = 0.0;
};

}  // namespace segflux::solvers::detail
