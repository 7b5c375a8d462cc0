// Local rheology μ(I), φ(I) and its inverse I(μ); formulas and sources in
// rheology.hpp. Both forms are monotone in I, so I(μ) is single-valued.
#include "segflux/laws/rheology.hpp"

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

void Rheology::validate() const {
  if (!std::isfinite(mu_c) || mu_c < 0.0) bad("mu_c", mu_c, "must be finite and >= 0");
  if (!std::isfinite(phi_c) || phi_c <= 0.0 || phi_c > 1.0) bad("phi_c", phi_c, "must be in (0, 1]");
  if (!std::isfinite(a_phi) || a_phi < 0.0) bad("a_phi", a_phi, "must be finite and >= 0 (phi decreases with I)");
  switch (form) {
    case RheologyForm::linear:
      if (!std::isfinite(b) || b <= 0.0) bad("b", b, "must be finite and > 0 for the linear form (mu increases with I)");
      break;
    case RheologyForm::jop:
      if (!std::isfinite(mu_2) || mu_2 <= mu_c)
        bad("mu_2", mu_2, ("must be finite and exceed mu_c = " + num(mu_c) + " for the jop form").c_str());
      if (!std::isfinite(I_0) || I_0 <= 0.0) bad("I_0", I_0, "must be finite and > 0 for the jop form");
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
