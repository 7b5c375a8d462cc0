#pragma once
// Test helpers for solvers: problems built from w(z), D(z) at the faces, and
// error measures. Each helper is itself checked in test_helpers (a helper
// that cannot fail hides bugs).
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "segflux/solvers/problem.hpp"
#include "work_precision.hpp"

namespace segflux::solvers::test {

inline std::vector<double> uniform_faces(std::size_t n, double L = 1.0) {
  std::vector<double> f(n + 1);
  for (std::size_t i = 0; i <= n; ++i) f[i] = L * static_cast<double>(i) / static_cast<double>(n);
  return f;
}

/// Interior-face w and D from functions of z.
inline Problem make_problem(std::vector<double> faces, const std::function<double(double)>& w,
                            const std::function<double(double)>& D) {
  Problem p;
  p.faces = std::move(faces);
  for (std::size_t f = 1; f + 1 < p.faces.size(); ++f) {
    p.w.push_back(w(p.faces[f]));
    p.D.push_back(D(p.faces[f]));
  }
  return p;
}

/// Σ|a − b| h / Σ|b| h (relative L1): the bench's, one definition for both.
using bench::rel_l1;

/// max_i |a_i − b_i| / max_i |b_i|
inline double rel_max(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num = std::max(num, std::fabs(a[i] - b[i]));
    den = std::max(den, std::fabs(b[i]));
  }
  return num / den;
}

inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace segflux::solvers::test
