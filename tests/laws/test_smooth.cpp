// SmoothFit: the three forms, the analytic gradient against central finite
// differences, the delta-method standard error against a covariance worked by
// hand, and validate()'s refusals (each naming where, the field and its value).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "segflux/laws/smooth.hpp"

using namespace segflux::laws;

namespace {

SmoothFit make(SmoothForm form, std::vector<double> p) {
  SmoothFit f;
  f.table = "F";
  f.ratio = 4.0;
  f.form = form;
  f.x_ref = 0.28;
  f.params = std::move(p);
  const std::size_t n = f.params.size();
  f.covariance.assign(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) f.covariance[i * n + i] = 1e-4 * static_cast<double>(i + 1);
  f.x_min = 0.28;
  f.x_max = 0.5;
  f.points = 10;
  f.dof = 10 - static_cast<int>(n);
  f.chi2 = 8.0;
  f.birge = 1.0;
  f.loo = 1.2;
  return f;
}

std::string what_of(auto&& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST(SmoothForm, NamesAndStrings) {
  for (SmoothForm f : {SmoothForm::gfp_exp, SmoothForm::linear, SmoothForm::quadratic})
    EXPECT_EQ(smooth_form_from_string(to_string(f)), f);
  EXPECT_EQ(smooth_param_names(SmoothForm::gfp_exp).size(), 3u);
  EXPECT_EQ(smooth_param_names(SmoothForm::linear).size(), 2u);
  EXPECT_EQ(smooth_param_names(SmoothForm::quadratic).size(), 3u);
  EXPECT_EQ(smooth_param_names(SmoothForm::gfp_exp)[2], "lambda");
  const std::string m = what_of([] { smooth_form_from_string("cubic"); });
  EXPECT_NE(m.find("\"cubic\""), std::string::npos) << m;
  EXPECT_NE(m.find("gfp_exp, linear, quadratic"), std::string::npos) << m;
}

TEST(SmoothFit, EvalMatchesTheFormulas) {
  // GFP 2016 §3 at R = 4: F = 2.4 + 0.73 exp(−(μ − 0.28)/0.051)
  const SmoothFit e = make(SmoothForm::gfp_exp, {2.4, 0.73, 0.051});
  for (double mu : {0.28, 0.33, 0.45})
    EXPECT_NEAR(e.eval(mu), 2.4 + 0.73 * std::exp(-(mu - 0.28) / 0.051), 1e-15);
  const SmoothFit l = make(SmoothForm::linear, {1.5, -2.0});
  EXPECT_NEAR(l.eval(0.38), 1.5 - 0.2, 1e-15);
  const SmoothFit q = make(SmoothForm::quadratic, {1.5, -2.0, 10.0});
  EXPECT_NEAR(q.eval(0.38), 1.5 - 0.2 + 0.1, 1e-14);
  SmoothFit bad = e;
  bad.params.pop_back();
  EXPECT_THROW(bad.eval(0.3), std::invalid_argument);
  EXPECT_THROW(bad.gradient(0.3), std::invalid_argument);
}

TEST(SmoothFit, GradientMatchesFiniteDifferences) {
  const SmoothFit fits[] = {make(SmoothForm::gfp_exp, {2.4, 0.73, 0.051}),
                            make(SmoothForm::gfp_exp, {-2.0, -5.5, 0.076}),
                            make(SmoothForm::linear, {1.5, -2.0}),
                            make(SmoothForm::quadratic, {1.5, -2.0, 10.0})};
  for (const SmoothFit& f : fits)
    for (double x : {0.25, 0.28, 0.31, 0.4, 0.55}) {
      const std::vector<double> g = f.gradient(x);
      ASSERT_EQ(g.size(), f.params.size());
      for (std::size_t k = 0; k < g.size(); ++k) {
        SmoothFit up = f, dn = f;
        const double h = 1e-6 * std::max(1.0, std::abs(f.params[k]));
        up.params[k] += h;
        dn.params[k] -= h;
        const double fd = (up.eval(x) - dn.eval(x)) / (2 * h);
        // central differences: error O(h²) relative plus round-off ~1e-16/h
        EXPECT_NEAR(g[k], fd, 1e-7 * std::max(1.0, std::abs(fd))) << to_string(f.form) << " x = " << x << " k = " << k;
      }
    }
}

TEST(SmoothFit, StderrIsTheDeltaMethodOfAHandWorkedCovariance) {
  // linear: y = p0 + p1 u, u = x − x_ref; var y = C00 + 2u C01 + u² C11
  SmoothFit l = make(SmoothForm::linear, {1.5, -2.0});
  l.covariance = {4e-4, -1e-4, -1e-4, 9e-4};
  // at u = 0.1: 4e-4 − 2e-5 + 9e-6 = 3.89e-4
  EXPECT_NEAR(l.stderr_at(0.38), std::sqrt(3.89e-4), 1e-15);
  EXPECT_NEAR(l.stderr_at(0.28), 0.02, 1e-15);  // u = 0: σ_p0
  // gfp_exp at x = x_ref: g = [1, 1, 0] → var = C00 + 2 C01 + C11
  SmoothFit e = make(SmoothForm::gfp_exp, {2.4, 0.73, 0.051});
  e.covariance = {1e-3, -2e-4, 0.0, -2e-4, 4e-3, 1e-5, 0.0, 1e-5, 1e-5};
  EXPECT_NEAR(e.stderr_at(0.28), std::sqrt(1e-3 - 4e-4 + 4e-3), 1e-15);
  // at x = x_ref + λ: e = 1/e, g = [1, e⁻¹, 0.73 e⁻¹ λ/λ²] = [1, a, b]
  const double a = std::exp(-1.0), b = 0.73 * a / 0.051;
  const double var = 1e-3 + a * a * 4e-3 + b * b * 1e-5 + 2 * a * (-2e-4) + 2 * a * b * 1e-5;
  EXPECT_NEAR(e.stderr_at(0.28 + 0.051), std::sqrt(var), 1e-14);
  SmoothFit bad = l;
  bad.covariance.resize(3);
  EXPECT_THROW(bad.stderr_at(0.3), std::invalid_argument);
}

TEST(SmoothFit, ValidateNamesWhereFieldAndValue) {
  const SmoothFit good = make(SmoothForm::gfp_exp, {2.4, 0.73, 0.051});
  EXPECT_NO_THROW(good.validate("fit"));
  struct Case {
    std::function<void(SmoothFit&)> mutate;
    std::string fragment;
  };
  const Case cases[] = {
      {[](SmoothFit& f) { f.table = "H"; }, "/fits/x: table = \"H\": must be \"F\" or \"G\""},
      {[](SmoothFit& f) { f.ratio = 0; }, "/fits/x: ratio = 0: must be finite and > 0"},
      {[](SmoothFit& f) { f.params.pop_back(); }, "params = 2 values: the form gfp_exp has 3 parameters"},
      {[](SmoothFit& f) { f.params[1] = NAN; }, "params[1] (amplitude) = nan: must be finite"},
      {[](SmoothFit& f) { f.params[2] = -0.05; }, "params[2] (lambda) = -0.05: the decay length of gfp_exp must be > 0"},
      {[](SmoothFit& f) { f.covariance.resize(4); }, "covariance = 4 values: expected 3 x 3 = 9"},
      {[](SmoothFit& f) { f.covariance[5] = INFINITY; }, "covariance[1][2] = inf: must be finite"},
      {[](SmoothFit& f) { f.covariance[4] = -1e-4; }, "covariance[1][1] = -1e-04: a variance must be >= 0"},
      {[](SmoothFit& f) { f.covariance[1] = 1e-5; }, "covariance[0][1] = 1e-05: differs from covariance[1][0] = 0"},
      {[](SmoothFit& f) { f.x_ref = INFINITY; }, "x_ref = inf: must be finite"},
      {[](SmoothFit& f) { f.x_min = 0.6; }, "x_min = 0.6: exceeds x_max = 0.5"},
      {[](SmoothFit& f) { f.chi2 = -1; }, "chi2 = -1: must be >= 0"},
      {[](SmoothFit& f) { f.dof = 3; }, "dof = 3: must be points - parameters = 10 - 3 = 7"},
      {[](SmoothFit& f) { f.points = 2; }, "points = 2: fewer than the form's 3 parameters"},
      {[](SmoothFit& f) { f.points = 0; }, "dof = 7: must be 0 for a quoted fit (points = 0)"},
      {[](SmoothFit& f) { f.birge = 0.9; }, "birge = 0.9: the Birge factor"},
      {[](SmoothFit& f) { f.loo = NAN; }, "loo = nan: must be finite"},
  };
  for (const Case& c : cases) {
    SmoothFit f = good;
    c.mutate(f);
    const std::string m = what_of([&] { f.validate("/fits/x"); });
    EXPECT_NE(m.find(c.fragment), std::string::npos) << m;
    EXPECT_EQ(m.rfind("/fits/x: ", 0), 0u) << m;
  }
  // a covariance equal up to round-off of (JᵀWJ)⁻¹ is symmetric enough
  SmoothFit r = good;
  r.covariance[1] = 1e-20;
  r.covariance[3] = 1e-20 * (1 + 1e-12);
  EXPECT_NO_THROW(r.validate("fit"));
  // a fit quoted from a publication (builtin:paper): points = 0, dof = 0
  SmoothFit q = good;
  q.points = 0;
  q.dof = 0;
  EXPECT_NO_THROW(q.validate("fit"));
}
