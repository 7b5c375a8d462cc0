// Rheology: values against the formulas of rheology.hpp, inverse round trips,
// named validation errors.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "segflux/laws/rheology.hpp"

using namespace segflux::laws;

TEST(Rheology, LinearDefaultValues) {
  const Rheology r;
  r.validate();
  EXPECT_DOUBLE_EQ(r.mu(0.0), 0.28);
  EXPECT_NEAR(r.mu(0.1), 0.28 + 1.1 * 0.1, 1e-15);
  // φ(0.25) = 0.82 − 0.31·0.25 = 0.7425: the paper's "I < 0.25 ⇔ φ > 0.74".
  EXPECT_NEAR(r.phi(0.25), 0.7425, 1e-15);
  EXPECT_GT(r.phi(0.25), 0.74);
}

TEST(Rheology, InverseRoundTripBothForms) {
  Rheology lin;
  Rheology jop;
  jop.form = RheologyForm::jop;
  jop.mu_2 = 0.6;
  jop.I_0 = 0.3;
  jop.validate();
  // jop at I = I_0: μ = μ_c + (μ_2 − μ_c)/2.
  EXPECT_NEAR(jop.mu(0.3), 0.28 + 0.5 * (0.6 - 0.28), 1e-15);
  for (double I : {1e-4, 4e-3, 0.05, 0.1, 0.25, 1.0}) {
    EXPECT_NEAR(lin.I_of_mu(lin.mu(I)), I, 1e-12 * I) << "linear, I = " << I;
    EXPECT_NEAR(jop.I_of_mu(jop.mu(I)), I, 1e-12 * I) << "jop, I = " << I;
    EXPECT_NEAR(lin.phi_of_mu(lin.mu(I)), 0.82 - 0.31 * I, 1e-13);
  }
}

TEST(Rheology, PlugBelowMuC) {
  const Rheology r;
  EXPECT_EQ(r.I_of_mu(0.2), 0.0);
  EXPECT_EQ(r.I_of_mu(0.28), 0.0);
  EXPECT_DOUBLE_EQ(r.phi_of_mu(0.1), 0.82);
}

TEST(Rheology, JopUnreachableMu) {
  Rheology jop;
  jop.form = RheologyForm::jop;
  jop.mu_2 = 0.6;
  jop.I_0 = 0.3;
  EXPECT_THROW(jop.I_of_mu(0.6), std::invalid_argument);
  EXPECT_THROW(jop.I_of_mu(0.7), std::invalid_argument);
}

TEST(Rheology, ValidateNamesParameterAndValue) {
  auto msg = [](const Rheology& r) {
    try {
      r.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Rheology r;
  r.b = -1.0;
  EXPECT_NE(msg(r).find("b = -1"), std::string::npos) << msg(r);
  r = Rheology{};
  r.phi_c = 1.5;
  EXPECT_NE(msg(r).find("phi_c = 1.5"), std::string::npos) << msg(r);
  r = Rheology{};
  r.form = RheologyForm::jop;
  r.mu_2 = 0.2;
  r.I_0 = 0.3;
  EXPECT_NE(msg(r).find("mu_2 = 0.2"), std::string::npos) << msg(r);
  r.mu_2 = 0.6;
  r.I_0 = 0.0;
  EXPECT_NE(msg(r).find("I_0 = 0"), std::string::npos) << msg(r);
  r = Rheology{};
  r.a_phi_err = std::nan("");
  EXPECT_NE(msg(r).find("a_phi_err"), std::string::npos) << msg(r);
}

TEST(Rheology, NegativeInertialNumberThrows) {
  const Rheology r;
  EXPECT_THROW(r.mu(-0.1), std::invalid_argument);
  EXPECT_THROW(r.phi(std::nan("")), std::invalid_argument);
}

TEST(Rheology, FormStrings) {
  EXPECT_EQ(rheology_form_from_string(to_string(RheologyForm::linear)), RheologyForm::linear);
  EXPECT_EQ(rheology_form_from_string(to_string(RheologyForm::jop)), RheologyForm::jop);
  try {
    rheology_form_from_string("bagnold");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bagnold"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("linear, jop"), std::string::npos);
  }
}

// Parameters no granular material has are refused (bounds in rheology.cpp).
TEST(Rheology, ParametersOutsideThePhysicalRangeAreRefused) {
  auto error_of = [](const Rheology& r) -> std::string {
    try {
      r.validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  };
  Rheology r;
  r.b = 1e308;
  EXPECT_EQ(error_of(r), "rheology: b = 1e+308 is beyond any granular material (> 100: mu would exceed 1 at I < 0.01)");
  r = Rheology{};
  r.mu_c = 11;
  EXPECT_NE(error_of(r).find("mu_c = 11 is no granular friction coefficient"), std::string::npos);
  r = Rheology{};
  r.a_phi = 1e3;
  EXPECT_NE(error_of(r).find("a_phi = 1000 is beyond any granular material"), std::string::npos);
  r = Rheology{};
  r.form = RheologyForm::jop;
  r.mu_2 = 0.62;
  r.I_0 = 0.28;
  EXPECT_EQ(error_of(r), "no error");
  r.I_0 = 1e5;
  EXPECT_NE(error_of(r).find("I_0 = 100000 is beyond any granular material"), std::string::npos);
  r.I_0 = 0.28;
  r.mu_2 = 50;
  EXPECT_NE(error_of(r).find("mu_2 = 50 is no granular friction coefficient"), std::string::npos);
}
