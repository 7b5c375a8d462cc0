// LawPerturbation: the law at ξ = 0 is the base, bit for bit; draws reproduce the stored
// covariances; log-normal tables stay positive; a fitted row is perturbed through its fit
// only; bad input is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "segflux/laws/perturb.hpp"

using namespace segflux::laws;

namespace {

const std::vector<std::string> kAll = {"F", "G", "drag", "diffusivity"};

void expect_same_table(const std::optional<Table>& a, const std::optional<Table>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (!a) return;
  ASSERT_EQ(a->values().size(), b->values().size());
  for (std::size_t i = 0; i < a->values().size(); ++i) EXPECT_EQ(a->values()[i], b->values()[i]) << a->name() << " " << i;
  // and between the nodes (the interpolant is rebuilt from the same numbers)
  for (double r : a->ratios())
    for (int k = 0; k <= 200; ++k) {
      const double x = k == 200 ? a->x_max() : a->x_min() + (a->x_max() - a->x_min()) * k / 200.0;
      EXPECT_EQ((*a)(x, r), (*b)(x, r)) << a->name() << " x = " << x;
    }
}

double rheo_param(const Rheology& r, int i) {
  const double p[6] = {r.mu_c, r.b, r.mu_2, r.I_0, r.phi_c, r.a_phi};
  return p[i];
}

}  // namespace

TEST(LawPerturbation, AtZeroIsTheBaseExactly) {
  for (const LawSet* base : {&default_law_set(), &paper_law_set()}) {
    const LawPerturbation lp(*base, kAll);
    const LawSet s = lp.at(std::vector<double>(lp.size(), 0.0));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(rheo_param(s.rheology, i), rheo_param(base->rheology, i));
    expect_same_table(s.F, base->F);
    expect_same_table(s.G, base->G);
    expect_same_table(s.drag, base->drag);
    expect_same_table(s.diffusivity, base->diffusivity);
    for (double ratio : {1.0, 4.0}) {
      const Table& F = base->require("F");
      const Table& G = base->require("G");
      for (int k = 0; k <= 100; ++k) {
        const double muF = k == 100 ? F.x_max() : F.x_min() + (F.x_max() - F.x_min()) * k / 100.0;
        const double muG = k == 100 ? G.x_max() : G.x_min() + (G.x_max() - G.x_min()) * k / 100.0;
        EXPECT_EQ(s.F_at(muF, ratio), base->F_at(muF, ratio));
        EXPECT_EQ(s.G_at(muG, ratio), base->G_at(muG, ratio));
      }
    }
  }
}

TEST(LawPerturbation, DefaultLawSourcesNoDoubleCounting) {
  const LawSet& base = default_law_set();
  const LawPerturbation lp(base, kAll);
  // rheology (linear): mu_c, b, phi_c, a_phi all with variance: 4 directions; F at R = 4 from
  // its chosen quadratic fit (3 parameters), G from its chosen linear fit (2); drag and
  // diffusivity: one per node with a standard error (6 each in the shipped file).
  std::size_t rheo = 0, F = 0, G = 0, drag = 0, diff = 0;
  for (const ErrorSource& e : lp.sources()) {
    rheo += e.part == "rheology";
    F += e.part == "F";
    G += e.part == "G";
    drag += e.part == "drag";
    diff += e.part == "diffusivity";
    // the F and G nodes carry the fits' stderr_at: counted through the fits, never node by node
    EXPECT_EQ(e.name.find("mu="), std::string::npos) << e.name;
  }
  // the premise, on the shipped file: each fitted row's node errors are its chosen fit's stderr_at
  for (const SmoothFit& fit : base.fits) {
    if (!fit.chosen) continue;
    const Table& t = base.require(fit.table);
    ASSERT_EQ(t.ratios().size(), 1u);
    for (std::size_t i = 0; i < t.x().size(); ++i)
      EXPECT_NEAR(t.stderrs()[i], fit.stderr_at(t.x()[i]), 1e-12 * t.stderrs()[i]) << fit.table << " node " << i;
  }
  EXPECT_EQ(rheo, 4u);
  EXPECT_EQ(F, 3u);
  EXPECT_EQ(G, 2u);
  EXPECT_EQ(drag, base.drag->x().size());
  EXPECT_EQ(diff, base.diffusivity->x().size());
  EXPECT_EQ(lp.size(), rheo + F + G + drag + diff);
  // only the tables asked for
  const LawPerturbation only_F(base, {"F"});
  EXPECT_EQ(only_F.size(), 4u + 3u);
}

TEST(LawPerturbation, RheologyDrawsReproduceTheCovariance) {
  const LawSet& base = default_law_set();
  const LawPerturbation lp(base, {});
  ASSERT_EQ(lp.size(), 4u);
  const int N = 20000;
  std::mt19937_64 rng(12345);
  const int used[4] = {0, 1, 4, 5};  // mu_c, b, phi_c, a_phi
  double sum[4] = {0}, sum2[4][4] = {{0}};
  for (int n = 0; n < N; ++n) {
    const LawSet s = lp.at(lp.draw(rng));
    double d[4];
    for (int a = 0; a < 4; ++a) d[a] = rheo_param(s.rheology, used[a]) - rheo_param(base.rheology, used[a]);
    for (int a = 0; a < 4; ++a) {
      sum[a] += d[a];
      for (int b = 0; b < 4; ++b) sum2[a][b] += d[a] * d[b];
    }
  }
  const auto& C = base.rheology.covariance;
  for (int a = 0; a < 4; ++a) {
    const double Caa = C[used[a] * 6 + used[a]];
    // the sample mean of N normals has sd σ/√N: 5 sd
    EXPECT_NEAR(sum[a] / N, 0.0, 5.0 * std::sqrt(Caa / N)) << a;
    for (int b = 0; b < 4; ++b) {
      const double Cab = C[used[a] * 6 + used[b]], Cbb = C[used[b] * 6 + used[b]];
      // sample covariance of a bivariate normal (mean known): sd √((C_aa C_bb + C_ab²)/N); 5 sd
      EXPECT_NEAR(sum2[a][b] / N, Cab, 5.0 * std::sqrt((Caa * Cbb + Cab * Cab) / N)) << a << "," << b;
    }
  }
  // mu_2 and I_0 are not used by the linear form: never moved
  const LawSet s = lp.at(lp.draw(rng));
  EXPECT_EQ(s.rheology.mu_2, base.rheology.mu_2);
  EXPECT_EQ(s.rheology.I_0, base.rheology.I_0);
}

TEST(LawPerturbation, FitDrawsReproduceTheCovarianceAndMoveTheRow) {
  const LawSet& base = default_law_set();
  std::size_t fi = base.fits.size();
  for (std::size_t f = 0; f < base.fits.size(); ++f)
    if (base.fits[f].chosen && base.fits[f].table == "F") fi = f;
  ASSERT_LT(fi, base.fits.size());
  const SmoothFit& fit0 = base.fits[fi];
  const std::size_t np = fit0.params.size();
  const LawPerturbation lp(base, {"F"});
  const int N = 10000;
  std::mt19937_64 rng(777);
  std::vector<double> sum(np, 0.0), sum2(np * np, 0.0);
  const Table& F0 = base.require("F");
  for (int n = 0; n < N; ++n) {
    const LawSet s = lp.at(lp.draw(rng));
    const SmoothFit& fit = s.fits[fi];
    for (std::size_t a = 0; a < np; ++a) {
      const double da = fit.params[a] - fit0.params[a];
      sum[a] += da;
      for (std::size_t b = 0; b < np; ++b) sum2[a * np + b] += da * (fit.params[b] - fit0.params[b]);
    }
    if (n < 20) {  // the row is the base plus the change of the fit, at every node
      const Table& F = s.require("F");
      for (std::size_t i = 0; i < F.x().size(); ++i) {
        const double x = F.x()[i];
        const double expect = F0.values()[i] + fit.eval(x) - fit0.eval(x);
        EXPECT_NEAR(F.values()[i], expect, 1e-12 * std::abs(expect));
      }
    }
  }
  const auto& C = fit0.covariance;
  for (std::size_t a = 0; a < np; ++a) {
    EXPECT_NEAR(sum[a] / N, 0.0, 5.0 * std::sqrt(C[a * np + a] / N)) << a;  // 5 sd of a mean
    for (std::size_t b = 0; b < np; ++b) {
      const double Cab = C[a * np + b];
      // 5 sd of a sample covariance, as above
      EXPECT_NEAR(sum2[a * np + b] / N, Cab, 5.0 * std::sqrt((C[a * np + a] * C[b * np + b] + Cab * Cab) / N))
          << a << "," << b;
    }
  }
}

TEST(LawPerturbation, LogNormalTablesStayPositive) {
  const LawSet& base = default_law_set();
  const LawPerturbation lp(base, {"drag", "diffusivity"});
  ASSERT_GT(lp.size(), 4u);
  // far in the tails (ξ = ±8 on every node) the values are scaled, never ≤ 0
  for (double x : {-8.0, 8.0}) {
    std::vector<double> xi(lp.size(), 0.0);
    for (std::size_t k = 0; k < lp.size(); ++k)
      if (lp.sources()[k].part != "rheology") xi[k] = x;
    const LawSet s = lp.at(xi);
    for (double v : s.drag->values()) EXPECT_GT(v, 0.0);
    for (double v : s.diffusivity->values()) EXPECT_GT(v, 0.0);
  }
  // ln value = ln value₀ + (σ/value₀) ξ exactly
  std::vector<double> xi(lp.size(), 0.0);
  std::size_t k = 0;
  while (lp.sources()[k].part != "drag") ++k;
  xi[k] = 1.5;
  const LawSet s = lp.at(xi);
  const Table& d0 = *base.drag;
  EXPECT_NEAR(std::log(s.drag->values()[0] / d0.values()[0]), 1.5 * d0.stderrs()[0] / d0.values()[0], 1e-13);
  for (std::size_t i = 1; i < d0.values().size(); ++i) EXPECT_EQ(s.drag->values()[i], d0.values()[i]);
}

TEST(LawPerturbation, ExactUnitRatioFollowsTheRheology) {
  // The paper law with every error removed but two of the rheology's: exactly two coordinates.
  LawSet base = paper_law_set();
  base.fits.clear();
  for (std::optional<Table>* slot : {&base.F, &base.G, &base.drag, &base.diffusivity}) {
    const Table& t = **slot;
    *slot = Table(t.name(), t.x_name(), t.x(), t.ratios(), t.values(), std::vector<double>(t.values().size(), NAN),
                  t.counts(), t.ratio_interpolation(), t.ratio_independent());
  }
  base.rheology.covariance.clear();
  base.rheology.mu_c_err = base.rheology.b_err = 0.0;
  base.rheology.phi_c_err = 0.01;
  base.rheology.a_phi_err = 0.02;
  const LawPerturbation lp(base, kAll);
  ASSERT_EQ(lp.size(), 2u);
  const LawSet s = lp.at({1.0, -0.5});
  EXPECT_NE(s.rheology.phi_c, base.rheology.phi_c);
  const Table& F = s.require("F");
  for (std::size_t i = 0; i < F.x().size(); i += 10) {
    const double mu = F.x()[i];
    EXPECT_NEAR(F.values()[i], 1.0 / s.rheology.phi_of_mu(mu), 1e-14);  // the R = 1 row
    EXPECT_DOUBLE_EQ(s.F_at(mu, 1.0), 1.0 / s.rheology.phi_of_mu(mu));
    EXPECT_EQ(s.G_at(mu, 1.0), 0.0);
    EXPECT_EQ(s.F_at(mu, 4.0), base.F_at(mu, 4.0));  // R = 4 has no error
  }
}

TEST(LawPerturbation, BadInput) {
  const LawSet& base = default_law_set();
  const LawPerturbation lp(base, kAll);
  try {
    (void)lp.at(std::vector<double>(lp.size() - 1, 0.0));
    FAIL() << "wrong size accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(lp.size() - 1) + " coordinates given"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)lp.at(std::vector<double>(lp.size() + 1, 0.0)), std::invalid_argument);
  EXPECT_THROW(LawPerturbation(base, {"H"}), std::invalid_argument);
  // a rheology far enough along a direction to be invalid names the perturbed law
  std::vector<double> xi(lp.size(), 0.0);
  bool thrown = false;
  for (std::size_t k = 0; k < lp.size() && !thrown; ++k) {
    if (lp.sources()[k].part != "rheology") continue;
    for (double x : {-1e4, 1e4}) {
      xi.assign(lp.size(), 0.0);
      xi[k] = x;
      try {
        (void)lp.at(xi);
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()).rfind("perturbed law: ", 0), 0u) << e.what();
        thrown = true;
      }
    }
  }
  EXPECT_TRUE(thrown);
}

TEST(LawPerturbation, DrawIsReproducible) {
  const LawPerturbation lp(default_law_set(), kAll);
  std::mt19937_64 a(42), b(42), c(43);
  EXPECT_EQ(lp.draw(a), lp.draw(b));
  EXPECT_NE(lp.draw(a), lp.draw(c));
}
