// Table: PCHIP at and between nodes (monotone, no overshoot, exact on linear
// data), size-ratio interpolation, out-of-range policy and messages.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "segflux/laws/table.hpp"

using namespace segflux::laws;

namespace {

std::string what_of(auto&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no exception";
}

Table one_row(std::vector<double> x, std::vector<double> y, std::string name = "T") {
  const std::size_t n = x.size();
  return Table(std::move(name), "mu", std::move(x), {4.0}, std::move(y), std::vector<double>(n, 0.01),
               std::vector<int>(n, 3), RatioInterpolation::none);
}

std::vector<double> nonuniform_grid() { return {0.28, 0.29, 0.31, 0.315, 0.34, 0.4, 0.41, 0.47, 0.55}; }

std::vector<double> uniform_grid(int n) {
  std::vector<double> g(n);
  for (int i = 0; i < n; ++i) g[i] = 0.28 + 0.27 * i / (n - 1);
  return g;
}

}  // namespace

TEST(Table, ValuesAtNodes) {
  const auto x = nonuniform_grid();
  std::vector<double> y;
  for (double v : x) y.push_back(std::sin(12.0 * v) + 2.0);  // not monotone
  const Table t = one_row(x, y);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(t(x[i], 4.0), y[i], 1e-14) << "node " << i;
}

TEST(Table, ExactOnLinearData) {
  for (const auto& x : {nonuniform_grid(), uniform_grid(7)}) {
    std::vector<double> y;
    for (double v : x) y.push_back(3.0 * v - 2.0);
    const Table t = one_row(x, y);
    for (int k = 0; k <= 1000; ++k) {
      const double v = 0.28 + 0.27 * k / 1000.0;
      EXPECT_NEAR(t(v, 4.0), 3.0 * v - 2.0, 1e-13) << "x = " << v;
    }
  }
}

TEST(Table, MonotoneDataStaysMonotoneWithoutOvershoot) {
  // A steep decreasing exponential on a coarse non-uniform grid, and a step:
  // the classic cases where a cubic spline overshoots.
  const auto x = nonuniform_grid();
  std::vector<double> ye, ys;
  for (double v : x) {
    ye.push_back(std::exp(-(v - 0.28) / 0.02));
    ys.push_back(v < 0.33 ? 0.0 : 1.0);
  }
  for (const auto& y : {ye, ys}) {
    const Table t = one_row(x, y);
    const double dir = y.back() > y.front() ? 1.0 : -1.0;  // increasing or decreasing data
    double prev = t(x.front(), 4.0);
    for (std::size_t i = 0; i + 1 < x.size(); ++i) {
      const double lo = std::min(y[i], y[i + 1]), hi = std::max(y[i], y[i + 1]);
      for (int k = 0; k <= 200; ++k) {
        const double v = x[i] + (x[i + 1] - x[i]) * k / 200.0;
        const double f = t(v, 4.0);
        EXPECT_GE(f, lo - 1e-14) << "overshoot below at x = " << v;
        EXPECT_LE(f, hi + 1e-14) << "overshoot above at x = " << v;
        EXPECT_GE(dir * (f - prev), -1e-14) << "not monotone at x = " << v;
        prev = f;
      }
    }
  }
}

TEST(Table, CubicAccuracyOnSmoothData) {
  // PCHIP is third-order accurate on smooth monotone data: halving h divides
  // the error by at least 4 (it tends to 8).
  auto max_err = [](int n) {
    const auto x = uniform_grid(n);
    std::vector<double> y;
    for (double v : x) y.push_back(std::exp(-(v - 0.28) / 0.051));
    const Table t = one_row(x, y);
    double e = 0;
    for (int k = 0; k <= 2000; ++k) {
      const double v = 0.28 + 0.27 * k / 2000.0;
      e = std::max(e, std::abs(t(v, 4.0) - std::exp(-(v - 0.28) / 0.051)));
    }
    return e;
  };
  const double e1 = max_err(28), e2 = max_err(55);
  EXPECT_LT(e2, e1 / 4.0) << e1 << " " << e2;
}

TEST(Table, UniformFastPathMatchesGeneralPath) {
  const auto xu = uniform_grid(11);
  std::vector<double> xn = xu;
  xn[5] += 1e-3;  // no longer uniform: binary search path
  std::vector<double> y;
  for (double v : xu) y.push_back(std::exp(-v / 0.05));
  const Table tu = one_row(xu, y), tn = one_row(xn, y);
  EXPECT_TRUE(tu.uniform_x());
  EXPECT_FALSE(tn.uniform_x());
  const TableRow ru = tu.at_ratio(4.0), rn = tn.at_ratio(4.0);
  for (int k = 0; k <= 500; ++k) {
    const double v = 0.28 + 0.27 * k / 500.0;
    EXPECT_DOUBLE_EQ(ru.eval_clamped(v), tu(v, 4.0));
    EXPECT_DOUBLE_EQ(rn.eval_clamped(v), tn(v, 4.0));
  }
  // Interval 0..4 identical in both tables (same nodes and slopes there).
  EXPECT_NEAR(ru.eval_clamped(0.30), rn.eval_clamped(0.30), 1e-15);
}

TEST(Table, OutOfRangeErrorNamesTableValueAndRange) {
  const Table t = one_row(uniform_grid(5), {5, 4, 3, 2, 1}, "F");
  const std::string m = what_of([&] { t(0.2, 4.0); });
  EXPECT_NE(m.find("table F"), std::string::npos) << m;
  EXPECT_NE(m.find("mu = 0.2"), std::string::npos) << m;
  EXPECT_NE(m.find("[0.28, 0.55]"), std::string::npos) << m;
  EXPECT_THROW(t(0.56, 4.0), OutOfRangeError);
  EXPECT_THROW(t.stderr_at(0.56, 4.0), OutOfRangeError);
  EXPECT_THROW(t(std::nan(""), 4.0, OutOfRange::clamp), OutOfRangeError);
}

TEST(Table, ClampEvaluatesAtTheEdge) {
  const Table t = one_row(uniform_grid(5), {5, 4, 3, 2, 1});
  EXPECT_DOUBLE_EQ(t(0.1, 4.0, OutOfRange::clamp), 5.0);
  EXPECT_DOUBLE_EQ(t(0.9, 4.0, OutOfRange::clamp), 1.0);
}

// The ratio is never clamped (no silent borrowing of another ratio's law): R outside
// the rows is an error under both policies, naming the table, R and the rows.
TEST(Table, ClampNeverClampsTheRatio) {
  const Table t = one_row(uniform_grid(5), {5, 4, 3, 2, 1}, "F");
  for (OutOfRange p : {OutOfRange::error, OutOfRange::clamp})
    for (double R : {1.0, 7.0}) {
      const std::string m = what_of([&] { t(0.3, R, p); });
      EXPECT_NE(m.find("table F"), std::string::npos) << m;
      EXPECT_NE(m.find("R = " + std::string(R == 1.0 ? "1" : "7")), std::string::npos) << m;
      EXPECT_NE(m.find("calibrated: 4"), std::string::npos) << m;
      EXPECT_NE(m.find("never clamped"), std::string::npos) << m;
      EXPECT_THROW(t.at_ratio(R, p), OutOfRangeError);
      EXPECT_THROW(t.stderr_at(0.3, R, p), OutOfRangeError);
    }
}

TEST(Table, RatioNoneListsCalibratedRatios) {
  const auto x = uniform_grid(3);
  const Table t("G", "mu", x, {1.0, 4.0}, {0, 0, 0, -7, -6, -5}, std::vector<double>(6, std::nan("")),
                std::vector<int>(6, 0), RatioInterpolation::none);
  const std::string m = what_of([&] { t(0.3, 2.0); });
  EXPECT_NE(m.find("table G"), std::string::npos) << m;
  EXPECT_NE(m.find("R = 2"), std::string::npos) << m;
  EXPECT_NE(m.find("1, 4"), std::string::npos) << m;
  EXPECT_THROW(t(0.3, 2.0, OutOfRange::clamp), OutOfRangeError);  // uncalibrated, not out of range
  const std::string m5 = what_of([&] { t(0.3, 5.0); });
  EXPECT_NE(m5.find("R = 5"), std::string::npos) << m5;
  EXPECT_NE(m5.find("1, 4"), std::string::npos) << m5;
  EXPECT_THROW(t(0.28, 5.0, OutOfRange::clamp), OutOfRangeError);  // beyond the rows: never clamped
  EXPECT_THROW(t(0.28, 0.5, OutOfRange::clamp), OutOfRangeError);
  EXPECT_DOUBLE_EQ(t(0.28, 6e-3 / 1.5e-3), -7.0);  // d_c/d computed in floating point
  EXPECT_TRUE(t.covers_ratio(4.0));
  EXPECT_FALSE(t.covers_ratio(2.0));
}

TEST(Table, RatioLogInterpolatesLinearlyInLnR) {
  const auto x = uniform_grid(3);
  const Table t("F", "mu", x, {1.0, 4.0}, {1, 1, 1, 3, 3, 3}, {0.1, 0.1, 0.1, 0.3, 0.3, 0.3},
                std::vector<int>(6, 2), RatioInterpolation::log);
  // R = 2 is half-way between 1 and 4 in ln R.
  EXPECT_NEAR(t(0.3, 2.0), 2.0, 1e-14);
  EXPECT_NEAR(t.stderr_at(0.3, 2.0), 0.2, 1e-14);
  const double w = std::log(3.0) / std::log(4.0);
  EXPECT_NEAR(t(0.4, 3.0), 1.0 + 2.0 * w, 1e-14);
  EXPECT_TRUE(t.covers_ratio(2.5));
  EXPECT_FALSE(t.covers_ratio(4.5));
  EXPECT_THROW(t(0.3, 0.5), OutOfRangeError);
}

TEST(Table, RatioIndependentIgnoresR) {
  const Table a("diffusivity", "I", {0.0, 0.25}, {1.0}, {0.04, 0.06}, {0.0, 0.0}, {1, 1}, RatioInterpolation::none,
                true);
  EXPECT_NEAR(a(0.125, 2.0), 0.05, 1e-15);
  EXPECT_NEAR(a(0.125, 37.0), 0.05, 1e-15);
  EXPECT_TRUE(a.covers_ratio(2.0));
}

TEST(Table, StderrLinearInX) {
  const Table t("F", "mu", {0.3, 0.4}, {4.0}, {1.0, 2.0}, {0.1, 0.3}, {5, 5}, RatioInterpolation::none);
  EXPECT_NEAR(t.stderr_at(0.35, 4.0), 0.2, 1e-15);
  EXPECT_NEAR(t.stderr_at(0.325, 4.0), 0.15, 1e-15);
  const Table u("F", "mu", {0.3, 0.4, 0.5}, {4.0}, {1.0, 2.0, 3.0}, {0.1, std::nan(""), 0.3}, {5, 0, 5},
                RatioInterpolation::none);
  EXPECT_DOUBLE_EQ(u.stderr_at(0.3, 4.0), 0.1);  // NaN neighbour does not leak into a node
  EXPECT_TRUE(std::isnan(u.stderr_at(0.35, 4.0)));
}

TEST(Table, ConstructorErrorsNameTableAndIndex) {
  auto make = [](std::vector<double> x, std::vector<double> r, std::size_t n, bool indep = false) {
    return Table("F", "mu", std::move(x), std::move(r), std::vector<double>(n, 1.0), std::vector<double>(n, 0.0),
                 std::vector<int>(n, 1), RatioInterpolation::none, indep);
  };
  std::string m = what_of([&] { make({0.3, 0.3, 0.4}, {4.0}, 3); });
  EXPECT_NE(m.find("table F"), std::string::npos) << m;
  EXPECT_NE(m.find("mu[1] = 0.3"), std::string::npos) << m;
  m = what_of([&] { make({0.3, 0.4}, {4.0}, 3); });
  EXPECT_NE(m.find("values has 3 entries"), std::string::npos) << m;
  m = what_of([&] { make({0.3}, {4.0}, 1); });
  EXPECT_NE(m.find("1 node"), std::string::npos) << m;
  m = what_of([&] { make({0.3, 0.4}, {4.0, 1.0}, 4); });
  EXPECT_NE(m.find("ratio[1] = 1"), std::string::npos) << m;
  m = what_of([&] { make({0.3, 0.4}, {1.0, 4.0}, 4, true); });
  EXPECT_NE(m.find("ratio_independent"), std::string::npos) << m;
  m = what_of([] {
    Table("F", "mu", {0.3, 0.4}, {4.0}, {1.0, std::nan("")}, {0, 0}, {1, 1}, RatioInterpolation::none);
  });
  EXPECT_NE(m.find("value[ratio 4, mu 0.4]"), std::string::npos) << m;
  // finite but absurd (a corrupt file): refused here, not as w = inf in some scene
  m = what_of([] { Table("F", "mu", {0.3, 0.4}, {4.0}, {1e308, 1.0}, {0, 0}, {1, 1}, RatioInterpolation::none); });
  EXPECT_NE(m.find("value[ratio 4, mu 0.3] = 1e+308: |value| > 1000000 cannot be"), std::string::npos) << m;
  EXPECT_NO_THROW(Table("C_d", "I", {0.01, 0.1}, {4.0}, {-1e6, 1e6}, {0, 0}, {1, 1}, RatioInterpolation::none));
}

TEST(Table, PolicyAndInterpolationStrings) {
  EXPECT_EQ(out_of_range_from_string("clamp"), OutOfRange::clamp);
  EXPECT_EQ(out_of_range_from_string(to_string(OutOfRange::error)), OutOfRange::error);
  EXPECT_EQ(ratio_interpolation_from_string(to_string(RatioInterpolation::log)), RatioInterpolation::log);
  EXPECT_NE(what_of([] { out_of_range_from_string("wrap"); }).find("error, clamp"), std::string::npos);
  EXPECT_NE(what_of([] { ratio_interpolation_from_string("spline"); }).find("none, log"), std::string::npos);
}
