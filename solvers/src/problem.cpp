// Problem geometry, validation, the Bernoulli function and the SG flux.
#include "segflux/solvers/problem.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sum.hpp"

namespace segflux::solvers {

std::vector<double> Problem::centres() const {
  std::vector<double> z(cells());
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = 0.5 * (faces[i] + faces[i + 1]);
  return z;
}

std::vector<double> Problem::widths() const {
  std::vector<double> h(cells());
  for (std::size_t i = 0; i < h.size(); ++i) h[i] = faces[i + 1] - faces[i];
  return h;
}

namespace {
[[noreturn]] void bad(const std::string& array, std::size_t i, double v, const std::string& why) {
  std::ostringstream os;
  os.precision(17);
  os << "solvers::Problem: " << array << "[" << i << "] = " << v << ": " << why;
  throw std::invalid_argument(os.str());
}
}  // namespace

void Problem::validate() const {
  if (faces.size() < 2)
    throw std::invalid_argument("solvers::Problem: faces has " + std::to_string(faces.size()) +
                                " entries; at least 2 (one cell) are needed");
  const std::size_t n = cells();
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (!std::isfinite(faces[i])) bad("faces", i, faces[i], "not finite");
    if (i > 0 && !(faces[i] > faces[i - 1]))
      bad("faces", i, faces[i], "not strictly greater than faces[" + std::to_string(i - 1) + "]");
  }
  if (w.size() != n - 1)
    throw std::invalid_argument("solvers::Problem: w has " + std::to_string(w.size()) +
                                " entries, expected cells()-1 = " + std::to_string(n - 1) +
                                " (interior faces)");
  if (D.size() != n - 1)
    throw std::invalid_argument("solvers::Problem: D has " + std::to_string(D.size()) +
                                " entries, expected cells()-1 = " + std::to_string(n - 1) +
                                " (interior faces)");
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!std::isfinite(w[i])) bad("w", i, w[i], "not finite");
    if (!std::isfinite(D[i])) bad("D", i, D[i], "not finite");
    if (D[i] < 0) bad("D", i, D[i], "negative diffusivity");
  }
}

// B(x) = x/(eˣ − 1). Near 0 the quotient is 0/0, so use the Taylor series
// 1 − x/2 + x²/12 − x⁴/720 (next term x⁶/30240: < 1e-22 for |x| < 1e-3).
// For x > 0 write B = x e⁻ˣ/(1 − e⁻ˣ) so nothing overflows (B underflows to 0
// gracefully past x ≈ 745); for x < 0, expm1(x) → −1 and B → −x.
double bernoulli(double x) noexcept {
  if (std::isnan(x)) return x;
  const double ax = std::fabs(x);
  if (ax < 1e-3) {
    const double x2 = x * x;
    return 1.0 - 0.5 * x + x2 / 12.0 - x2 * x2 / 720.0;
  }
  if (x > 0) {
    if (std::isinf(x)) return 0.0;
    return x * std::exp(-x) / (-std::expm1(-x));
  }
  if (std::isinf(x)) return std::numeric_limits<double>::infinity();
  return x / std::expm1(x);
}

// a = (D/dz)B(−Pe), b = (D/dz)B(Pe). For |Pe| ≥ 1 the same weights are
// written through w, a = w/(1 − e^{−Pe}), b = a e^{−Pe} (Pe > 0, mirrored for
// Pe < 0), which stays accurate when D/dz underflows or Pe overflows; D = 0
// is the limit Pe → ±∞ of that form: first-order upwind.
SgWeights sg_weights(double w, double D, double dz) noexcept {
  SgWeights s;
  const double pe = (D > 0) ? w * dz / D : (w == 0 ? 0.0 : std::copysign(INFINITY, w));
  if (D > 0 && std::fabs(pe) < 1.0) {
    const double k = D / dz;
    s.a = k * bernoulli(-pe);
    s.b = k * bernoulli(pe);
    return s;
  }
  if (w == 0) return s;  // D = w = 0: plug face
  const double ape = std::fabs(pe);
  const double up = std::fabs(w) / (-std::expm1(-ape));  // |w|/(1 − e^{−|Pe|}); |w| when |Pe| = ∞
  const double down = std::isinf(ape) ? 0.0 : up * std::exp(-ape);
  if (w > 0) {
    s.a = up;
    s.b = down;
  } else {
    s.a = down;
    s.b = up;
  }
  return s;
}

double sg_flux(double w, double D, double dz, double cl, double cr) noexcept {
  const SgWeights s = sg_weights(w, D, dz);
  return s.a * cl - s.b * cr;
}

double mass(const Problem& p, const std::vector<double>& c) {
  if (c.size() != p.cells())
    throw std::invalid_argument("solvers::mass: c has " + std::to_string(c.size()) +
                                " entries, the problem has " + std::to_string(p.cells()) + " cells");
  detail::NeumaierSum s;
  for (std::size_t i = 0; i < c.size(); ++i) s.add(c[i] * (p.faces[i + 1] - p.faces[i]));
  return s.value();
}

}  // namespace segflux::solvers
