// Local rheology μ(I), φ(I) and its inverse I(μ); formulas and sources in
// rheology.hpp. Both forms are monotone in I, so I(μ) is single-valued.
#include "segflux/laws/rheology.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace segflux::laws {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string shortest(double v) {  // shortest text that reads back as v
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

[[noreturn]] void bad(const char* param, double value, const char* why) {
  throw std::invalid_argument("rheology: " + std::string(param) + " = " + num(value) + " " + why);
}

void check_error(const char* param, double value) {
  if (!std::isfinite(value) || value < 0.0) bad(param, value, "must be a finite standard error >= 0");
}

void check_I(const char* fn, double I) {
  if (!(I >= 0.0) || !std::isfinite(I))
    throw std::invalid_argument(std::string("rheology::") + fn + ": inertial number I = " + num(I) +
                                " must be finite and >= 0");
}

}  // namespace

// Physical ranges (rheology.hpp gives the forms). Measured values: mu_c ≈ 0.1–0.6,
// mu_2 − mu_c ≈ 0.1–0.4, b ≈ 0.3–2, I_0 ≈ 0.005–0.3, a_phi ≈ 0.1–0.5 (da Cruz 2005;
// Jop 2006; GDR MiDi 2004). The bounds are orders of magnitude wider and only refuse
// what no granular material has: a friction above kMaxFriction = 10 (tan 84°; the
// steepest static granular slope is ~45°), or slopes b, a_phi and a crossover I_0 above
// kMaxSlope = 100 (the dense regime is I < 1, so mu or phi would change by more than 100
// across it).
constexpr double kMaxFriction = 10.0;
constexpr double kMaxSlope = 100.0;
// Relative tolerance of the covariance's symmetry (as for SmoothFit, smooth.cpp).
constexpr double kSymmetryTol = 1e-9;

void Rheology::validate() const {
  if (!std::isfinite(mu_c) || mu_c < 0.0) bad("mu_c", mu_c, "must be finite and >= 0");
  if (mu_c > kMaxFriction) bad("mu_c", mu_c, "is no granular friction coefficient (> 10 = tan 84 deg)");
  if (!std::isfinite(phi_c) || phi_c <= 0.0 || phi_c > 1.0) bad("phi_c", phi_c, "must be in (0, 1]");
  if (!std::isfinite(a_phi) || a_phi < 0.0) bad("a_phi", a_phi, "must be finite and >= 0 (phi decreases with I)");
  if (a_phi > kMaxSlope) bad("a_phi", a_phi, "is beyond any granular material (> 100: phi would vanish at I < 0.01)");
  switch (form) {
    case RheologyForm::linear:
      if (!std::isfinite(b) || b <= 0.0) bad("b", b, "must be finite and > 0 for the linear form (mu increases with I)");
      if (b > kMaxSlope) bad("b", b, "is beyond any granular material (> 100: mu would exceed 1 at I < 0.01)");
      break;
    case RheologyForm::jop:
      if (!std::isfinite(mu_2) || mu_2 <= mu_c)
        bad("mu_2", mu_2, ("must be finite and exceed mu_c = " + num(mu_c) + " for the jop form").c_str());
      if (mu_2 > kMaxFriction) bad("mu_2", mu_2, "is no granular friction coefficient (> 10 = tan 84 deg)");
      if (!std::isfinite(I_0) || I_0 <= 0.0) bad("I_0", I_0, "must be finite and > 0 for the jop form");
      if (I_0 > kMaxSlope) bad("I_0", I_0, "is beyond any granular material (> 100: the dense regime is I < 1)");
      break;
    default:
      throw std::invalid_argument("rheology: unknown form " + std::to_string(static_cast<int>(form)));
  }
  check_error("mu_c_err", mu_c_err);
  check_error("b_err", b_err);
  check_error("mu_2_err", mu_2_err);
  check_error("I_0_err", I_0_err);
  check_error("phi_c_err", phi_c_err);
  check_error("a_phi_err", a_phi_err);
  if (!covariance.empty()) {
    static const char* const names[6] = {"mu_c", "b", "mu_2", "I_0", "phi_c", "a_phi"};
    auto cell = [&](std::size_t i, std::size_t j) {
      return "covariance[" + std::to_string(i) + "][" + std::to_string(j) + "] (" + names[i] + ", " + names[j] + ")";
    };
    if (covariance.size() != 36)
      throw std::invalid_argument("rheology: covariance has " + std::to_string(covariance.size()) +
                                  " entries, expected 6 x 6 = 36 (order mu_c, b, mu_2, I_0, phi_c, a_phi)");
    for (std::size_t i = 0; i < 6; ++i)
      for (std::size_t j = 0; j < 6; ++j)
        if (!std::isfinite(covariance[i * 6 + j]))
          throw std::invalid_argument("rheology: " + cell(i, j) + " = " + shortest(covariance[i * 6 + j]) +
                                      " must be finite");
    for (std::size_t i = 0; i < 6; ++i)
      if (covariance[i * 6 + i] < 0.0)
        throw std::invalid_argument("rheology: " + cell(i, i) + " = " + shortest(covariance[i * 6 + i]) +
                                    " is a variance and must be >= 0");
    for (std::size_t i = 0; i < 6; ++i)
      for (std::size_t j = i + 1; j < 6; ++j) {
        const double a = covariance[i * 6 + j], c = covariance[j * 6 + i];
        const double scale = std::sqrt(covariance[i * 6 + i] * covariance[j * 6 + j]);
        if (std::abs(a - c) > kSymmetryTol * std::max({std::abs(a), std::abs(c), scale}))
          throw std::invalid_argument("rheology: " + cell(i, j) + " = " + shortest(a) + " differs from " + cell(j, i) +
                                      " = " + shortest(c) + " (a covariance is symmetric)");
      }
  }
}

double Rheology::mu(double I) const {
  check_I("mu", I);
  if (form == RheologyForm::linear) return mu_c + b * I;
  // μ_c + (μ_2 − μ_c)/(1 + I_0/I) written as I/(I + I_0) so that I = 0 gives μ_c exactly.
  return mu_c + (mu_2 - mu_c) * I / (I + I_0);
}

double Rheology::phi(double I) const {
  check_I("phi", I);
  return phi_c - a_phi * I;
}

double Rheology::I_of_mu(double m) const {
  if (std::isnan(m)) throw std::invalid_argument("rheology::I_of_mu: mu is NaN");
  if (m <= mu_c) return 0.0;  // plug: the local rheology has no flow below μ_c
  if (form == RheologyForm::linear) return (m - mu_c) / b;
  // jop: μ − μ_c = (μ_2 − μ_c) I/(I + I_0)  ⇒  I = I_0 (μ − μ_c)/(μ_2 − μ)
  if (m >= mu_2)
    throw std::invalid_argument("rheology::I_of_mu: mu = " + num(m) + " >= mu_2 = " + num(mu_2) +
                                ": no inertial number reaches it with the jop form");
  return I_0 * (m - mu_c) / (mu_2 - m);
}

std::string to_string(RheologyForm f) {
  switch (f) {
    case RheologyForm::linear: return "linear";
    case RheologyForm::jop: return "jop";
  }
  return "unknown(" + std::to_string(static_cast<int>(f)) + ")";
}

RheologyForm rheology_form_from_string(const std::string& s) {
  if (s == "linear") return RheologyForm::linear;
  if (s == "jop") return RheologyForm::jop;
  throw std::invalid_argument("unknown rheology form \"" + s + "\" (known: linear, jop)");
}

}  // namespace segflux::laws
