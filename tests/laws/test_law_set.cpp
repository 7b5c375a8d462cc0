// The built-in law sets: the paper's (against the published formulas, computed
// here) and the default (the embedded DEM calibration, against its committed file).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "segflux/laws/law_set.hpp"

using namespace segflux::laws;

namespace {
double F4(double mu) { return 2.4 + 0.73 * std::exp(-(mu - 0.28) / 0.051); }
double G4(double mu) { return -(2.0 + 5.5 * std::exp(-(mu - 0.28) / 0.076)); }
// Provisional linear rheology: I = (μ − μ_c)/b, φ = φ_c − a_φ I.
double phi_of_mu(double mu) { return 0.82 - 0.31 * (mu - 0.28) / 1.1; }
}  // namespace

TEST(PaperLawSet, PaperFitsAtR4) {
  const LawSet& s = paper_law_set();
  for (double mu : {0.3, 0.39, 0.5}) {
    EXPECT_NEAR(s.require("F")(mu, 4.0), F4(mu), 1e-6 * std::abs(F4(mu))) << "mu = " << mu;
    EXPECT_NEAR(s.require("G")(mu, 4.0), G4(mu), 1e-6 * std::abs(G4(mu))) << "mu = " << mu;
  }
}

TEST(PaperLawSet, ReproducesFormulasEverywhereToOnePpm) {
  const LawSet& s = paper_law_set();
  for (int k = 0; k <= 5400; ++k) {
    const double mu = 0.28 + 0.27 * k / 5400.0;
    ASSERT_NEAR((*s.F)(mu, 4.0), F4(mu), 1e-6 * F4(mu)) << mu;
    ASSERT_NEAR((*s.G)(mu, 4.0), G4(mu), 1e-6 * std::abs(G4(mu))) << mu;
    ASSERT_NEAR((*s.F)(mu, 1.0), 1.0 / phi_of_mu(mu), 1e-6 / phi_of_mu(mu)) << mu;
  }
}

TEST(PaperLawSet, ExactConstraintsAtR1) {
  const LawSet& s = paper_law_set();
  for (double mu : {0.28, 0.3, 0.39, 0.5, 0.55}) {
    EXPECT_NEAR(s.require("F")(mu, 1.0), 1.0 / phi_of_mu(mu), 1e-6 / phi_of_mu(mu));
    EXPECT_EQ(s.require("G")(mu, 1.0), 0.0);
  }
}

TEST(PaperLawSet, R2IsNotInventedAndRangeIsEnforced) {
  const LawSet& s = paper_law_set();
  try {
    s.require("F")(0.39, 2.0);
    FAIL() << "R = 2 evaluated";
  } catch (const OutOfRangeError& e) {
    EXPECT_NE(std::string(e.what()).find("1, 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.require("G")(0.39, 2.0, OutOfRange::clamp), OutOfRangeError);
  EXPECT_THROW(s.require("F")(0.27, 4.0), OutOfRangeError);  // below μ_c: quasi-static
  EXPECT_THROW(s.require("F")(0.56, 4.0), OutOfRangeError);
  EXPECT_DOUBLE_EQ(s.require("F")(0.27, 4.0, OutOfRange::clamp), s.require("F")(0.28, 4.0));
  EXPECT_DOUBLE_EQ(s.F->x_min(), 0.28);
  EXPECT_DOUBLE_EQ(s.F->x_max(), 0.55);
}

// The estimated errors of builtin:paper (law_set.cpp says how they were chosen), against
// the delta method written out here from the stated numbers:
//   F = p0 + p1 e, e = exp(−u/p2), u = μ − 0.28, σ_pk = r |p_k| (r = 0.1 for F, 0.2 for G):
//   σ² = r² [p0² + (p1 e)² + (p1 e u/p2)²];
//   F(μ, 1) = 1/φ, φ = φ_c − a_φ (μ − μ_c)/b, σ_φ² = (a_φ/b σ_μc)² + (a_φ I/b σ_b)² + σ_φc² + (I σ_aφ)²,
//   σ_F = σ_φ/φ²; G(μ, 1) = 0 exactly; C_d and a: σ = value·ln 2.
namespace {
double sigma_exp(double r, double p0, double p1, double p2, double mu) {
  const double u = mu - 0.28, e = std::exp(-u / p2);
  return r * std::sqrt(p0 * p0 + (p1 * e) * (p1 * e) + (p1 * e * u / p2) * (p1 * e * u / p2));
}
}  // namespace

TEST(PaperLawSet, ErrorsAreTheStatedEstimates) {
  const LawSet& s = paper_law_set();
  ASSERT_EQ(s.fits.size(), 2u);
  for (const SmoothFit& f : s.fits) {
    EXPECT_TRUE(f.chosen) << f.table;
    EXPECT_EQ(f.points, 0) << f.table;  // quoted, not fitted
    EXPECT_EQ(f.ratio, 4.0);
    EXPECT_EQ(f.form, SmoothForm::gfp_exp);
  }
  for (double mu : {0.28, 0.31, 0.39, 0.4, 0.5, 0.55}) {
    // the fits reproduce the tables' values (sampled from the same formulas, PCHIP ≤ 1e-6)
    EXPECT_NEAR(s.chosen_fit("F", 4.0)->eval(mu), F4(mu), 1e-12);
    EXPECT_NEAR(s.chosen_fit("G", 4.0)->eval(mu), G4(mu), 1e-12);
    const double sF = sigma_exp(0.1, 2.4, 0.73, 0.051, mu), sG = sigma_exp(0.2, -2.0, -5.5, 0.076, mu);
    const LawError eF = s.F_error_at(mu, 4.0), eG = s.G_error_at(mu, 4.0);
    EXPECT_EQ(eF.origin, ErrorOrigin::fit);
    EXPECT_EQ(eG.origin, ErrorOrigin::fit);
    EXPECT_NEAR(eF.sigma, sF, 1e-12) << mu;  // same formula, round-off only
    EXPECT_NEAR(eG.sigma, sG, 1e-12) << mu;
    // relative errors within the ranges law_set.cpp states (8.0–10.0 %, 15.4–19.3 %)
    EXPECT_GE(sF / F4(mu), 0.0800);
    EXPECT_LE(sF / F4(mu), 0.1000);
    EXPECT_GE(sG / std::abs(G4(mu)), 0.154);
    EXPECT_LE(sG / std::abs(G4(mu)), 0.1931);
    // the R = 4 nodes carry the fit's error: Table::stderr_at interpolates it linearly
    // between nodes 1e-3 apart, |σ''| h²/8 ≤ 1e-5 relative here
    EXPECT_NEAR(s.require("F").stderr_at(mu, 4.0), sF, 1e-5 * sF) << mu;
    EXPECT_NEAR(s.require("G").stderr_at(mu, 4.0), sG, 1e-5 * sG) << mu;
    // R = 1: G exact, F from the rheology
    const LawError g1 = s.G_error_at(mu, 1.0);
    EXPECT_EQ(g1.origin, ErrorOrigin::exact);
    EXPECT_EQ(g1.sigma, 0.0);
    const double I = (mu - 0.28) / 1.1, phi = 0.82 - 0.31 * I;
    const double sphi = std::sqrt(std::pow(0.31 / 1.1 * 0.01, 2) + std::pow(0.31 * I / 1.1 * 0.1, 2) +
                                  0.01 * 0.01 + std::pow(I * 0.03, 2));
    const LawError f1 = s.F_error_at(mu, 1.0);
    EXPECT_EQ(f1.origin, ErrorOrigin::rheology);
    EXPECT_NEAR(f1.sigma, sphi / (phi * phi), 1e-12) << mu;
    EXPECT_TRUE(std::isnan(s.require("F").stderr_at(mu, 1.0)));  // no node error at R = 1
    EXPECT_EQ(s.require("G").stderr_at(mu, 1.0), 0.0);
  }
  // μ = 0.39, by hand: I = 0.1, φ = 0.789, σ_φ² = 2·(0.0028182)² + 1e-4 + 9e-6 = 1.24884e-4,
  // σ_F = 0.0111752/0.622521 = 0.017952
  EXPECT_NEAR(s.F_error_at(0.39, 1.0).sigma, 0.017952, 1e-6);
  // out of range and clamp as for the values
  EXPECT_THROW((void)s.F_error_at(0.27, 4.0), OutOfRangeError);
  EXPECT_THROW((void)s.F_error_at(0.39, 2.0), OutOfRangeError);
  EXPECT_EQ(s.F_error_at(0.6, 4.0, OutOfRange::clamp).sigma, s.F_error_at(0.55, 4.0).sigma);
  EXPECT_EQ(s.F_error_at(0.2, 1.0, OutOfRange::clamp).sigma, s.F_error_at(0.28, 1.0).sigma);
  // rheology and placeholders
  EXPECT_EQ(s.rheology.mu_c_err, 0.01);
  EXPECT_EQ(s.rheology.b_err, 0.1);
  EXPECT_EQ(s.rheology.phi_c_err, 0.01);
  EXPECT_EQ(s.rheology.a_phi_err, 0.03);
  EXPECT_NEAR(s.require("drag").stderr_at(0.1, 4.0), 3.0 * std::numbers::pi * std::log(2.0), 1e-12);
  EXPECT_NEAR(s.require("diffusivity").stderr_at(0.1, 4.0), 0.04 * std::log(2.0), 1e-15);
  for (const char* name : {"F", "G", "drag", "diffusivity"})
    for (int c : s.require(name).counts()) ASSERT_EQ(c, 0) << name;  // no DEM run behind any node
  // said where a user sees the law
  EXPECT_NE(s.provisional_parts.find("ERRORS ARE ESTIMATES"), std::string::npos);
}

TEST(PaperLawSet, ProvisionalDragAndDiffusivity) {
  const LawSet& s = paper_law_set();
  EXPECT_TRUE(s.provisional);
  for (const char* part : {"rheology", "drag", "diffusivity"})
    EXPECT_NE(s.provisional_parts.find(part), std::string::npos) << part;
  EXPECT_NEAR(s.require("drag")(0.1, 4.0), 3.0 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(s.require("drag")(0.1, 2.0), 3.0 * std::numbers::pi, 1e-12);  // placeholder: ratio-independent
  EXPECT_NEAR(s.require("diffusivity")(0.2, 4.0), 0.04, 1e-15);
  EXPECT_THROW(s.require("drag")(0.3, 4.0), OutOfRangeError);  // outside the dense regime
  EXPECT_FALSE(s.provenance.source.empty());
  EXPECT_FALSE(s.provenance.version.empty());
}

TEST(DefaultLawSet, IsTheCommittedCalibrationFileWithEveryTable) {
  const LawSet& d = default_law_set();
  const LawSet f = read_law_file(SEGFLUX_SOURCE_DIR "/laws/data/default_laws.h5");
  // every table calibrated, nothing extrapolated: provisional only where a table does
  // not cover the range the campaign asks for (cover_F, cover_G, ...: what the shipped
  // scenes evaluate), each named with both ranges; R = 1 exact; F and G at R = 4 from
  // their chosen smooth fits
  EXPECT_TRUE(d.provisional);
  EXPECT_EQ(d.provisional_parts.find("absent"), std::string::npos) << d.provisional_parts;
  EXPECT_EQ(d.provisional_parts.find("extrapolat"), std::string::npos) << d.provisional_parts;
  EXPECT_EQ(d.provisional_parts.find("filled"), std::string::npos) << d.provisional_parts;
  EXPECT_NE(d.provisional_parts.find("(cover_G)"), std::string::npos) << d.provisional_parts;
  EXPECT_TRUE(d.exact_unit_ratio);
  int chosen = 0;
  for (const SmoothFit& fit : d.fits) chosen += fit.chosen && fit.ratio == 4.0;
  EXPECT_EQ(chosen, 2);  // one for F, one for G
  EXPECT_NE(d.provenance.source.find("paper.toml"), std::string::npos) << d.provenance.source;
  EXPECT_EQ(d.rheology.mu_c, f.rheology.mu_c);
  EXPECT_EQ(d.rheology.phi_c, f.rheology.phi_c);
  for (const char* name : {"F", "G", "drag", "diffusivity"}) {
    const Table& a = d.require(name);
    const Table& b = f.require(name);
    EXPECT_EQ(a.x(), b.x()) << name;
    EXPECT_EQ(a.ratios(), b.ratios()) << name;
    for (std::size_t i = 0; i < a.values().size(); ++i) ASSERT_EQ(a.values()[i], b.values()[i]) << name << " " << i;
    // some node of every table is measured (count > 0, finite stderr > 0)
    int measured = 0;
    for (std::size_t i = 0; i < a.counts().size(); ++i)
      if (a.counts()[i] > 0) {
        ++measured;
        EXPECT_GT(a.stderrs()[i], 0) << name << " " << i;
      }
    EXPECT_GT(measured, 0) << name;
  }
  EXPECT_EQ(load_law_set("builtin:default").provenance.source, d.provenance.source);
  EXPECT_EQ(load_law_set("builtin:paper").provenance.source, paper_law_set().provenance.source);
  EXPECT_THROW(load_law_set("builtin:nothing"), std::invalid_argument);
}

TEST(LawSet, RequireNamesMissingTable) {
  LawSet s = paper_law_set();
  s.G.reset();
  s.provenance.source = "test.h5";
  try {
    s.require("G");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "law set test.h5 has no G table");
  }
  EXPECT_NO_THROW(s.require("F"));
  EXPECT_THROW(s.require("H"), std::invalid_argument);
}

// F_at/G_at at R = 1 with exact_unit_ratio: 1/φ(μ) and 0 from the rheology, exactly
// (not a PCHIP sample), over the table's μ range; elsewhere the table.
TEST(LawSet, ExactUnitRatioEvaluatesTheConstraints) {
  const LawSet& s = paper_law_set();
  EXPECT_TRUE(s.exact_unit_ratio);
  EXPECT_TRUE(s.exact_at(1.0));
  EXPECT_TRUE(s.exact_at(1.0 + 1e-13));
  EXPECT_FALSE(s.exact_at(1.0 + 1e-9));
  EXPECT_FALSE(s.exact_at(4.0));
  for (double mu : {0.28, 0.3, 0.3333, 0.39, 0.5, 0.55}) {
    EXPECT_EQ(s.F_at(mu, 1.0), 1.0 / s.rheology.phi_of_mu(mu)) << mu;
    EXPECT_EQ(s.G_at(mu, 1.0), 0.0) << mu;
    EXPECT_EQ(s.F_at(mu, 4.0), s.require("F")(mu, 4.0)) << mu;
    EXPECT_EQ(s.G_at(mu, 4.0), s.require("G")(mu, 4.0)) << mu;
  }
  // the range is the table's: error under `error`, the edge under `clamp`
  try {
    (void)s.F_at(0.27, 1.0);
    ADD_FAILURE() << "mu = 0.27 accepted at R = 1";
  } catch (const OutOfRangeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("table F: mu = 0.27 is outside the calibrated range [0.28, 0.55] at R = 1"), std::string::npos) << m;
  }
  EXPECT_THROW((void)s.G_at(0.6, 1.0), OutOfRangeError);
  EXPECT_THROW((void)s.F_at(std::nan(""), 1.0, OutOfRange::clamp), OutOfRangeError);
  EXPECT_EQ(s.F_at(0.2, 1.0, OutOfRange::clamp), 1.0 / 0.82);  // mu_c: I = 0, phi = phi_c
  EXPECT_EQ(s.F_at(0.7, 1.0, OutOfRange::clamp), 1.0 / s.rheology.phi_of_mu(0.55));
  EXPECT_EQ(s.G_at(0.7, 1.0, OutOfRange::clamp), 0.0);
  // without the flag, R = 1 is the table's row (PCHIP of the samples), not the formula
  LawSet t = paper_law_set();
  t.exact_unit_ratio = false;
  EXPECT_EQ(t.F_at(0.3333, 1.0), t.require("F")(0.3333, 1.0));
  EXPECT_NEAR(t.F_at(0.3333, 1.0), 1.0 / phi_of_mu(0.3333), 1e-6);
}

// The exact path needs no R = 1 row, but it still needs the table (its μ range, and a
// scene names a missing table the same way at every ratio). Without the flag, R = 1 is
// never borrowed from R = 4, under either policy.
TEST(LawSet, UnitRatioWithoutARowOnlyWhenExact) {
  LawSet s = paper_law_set();
  const Table& G = *s.G;
  const std::size_t nx = G.x().size();
  s.G = Table("G", "mu", G.x(), {4.0}, std::vector<double>(G.values().begin() + nx, G.values().end()),
              std::vector<double>(nx, std::nan("")), std::vector<int>(nx, 0), RatioInterpolation::none);
  EXPECT_EQ(s.G_at(0.4, 1.0, OutOfRange::clamp), 0.0);
  s.exact_unit_ratio = false;
  for (OutOfRange p : {OutOfRange::error, OutOfRange::clamp}) {
    try {
      (void)s.G_at(0.4, 1.0, p);
      ADD_FAILURE() << "R = 1 borrowed from R = 4 under " << to_string(p);
    } catch (const OutOfRangeError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("table G: size ratio R = 1 is outside the calibrated ratios [4, 4] (calibrated: 4"),
                std::string::npos) << m;
    }
  }
  s.exact_unit_ratio = true;
  s.G.reset();
  EXPECT_THROW((void)s.G_at(0.4, 1.0), std::runtime_error);  // "has no G table"
}

// A rheology with no error at all (every *_err 0, "unknown", and no covariance) gives an
// unknown error of F(μ, 1) = 1/φ(μ), not 0; a full covariance is used as given.
TEST(LawSet, ExactPathErrorUnknownWithoutRheologyErrors) {
  LawSet s = paper_law_set();
  s.rheology.mu_c_err = s.rheology.b_err = s.rheology.phi_c_err = s.rheology.a_phi_err = 0.0;
  EXPECT_TRUE(std::isnan(s.F_error_at(0.39, 1.0).sigma));
  EXPECT_EQ(s.G_error_at(0.39, 1.0).sigma, 0.0);  // still exact
  // only φ_c uncertain, as a covariance: σ_F = σ_φc/φ² (∂φ/∂φ_c = 1), φ(0.39) = 0.789
  s.rheology.covariance.assign(36, 0.0);
  s.rheology.covariance[4 * 6 + 4] = 0.02 * 0.02;
  EXPECT_NEAR(s.F_error_at(0.39, 1.0).sigma, 0.02 / (0.789 * 0.789), 1e-12);
}
