// Unit tests of segflux/dem/stats.hpp: errors of the mean of correlated series
// (blocking, Sokal windowing) on AR(1) data with known answers, and the
// weighted straight-line fit against its analytic formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "segflux/dem/stats.hpp"

using namespace segflux::dem;

namespace {

// Stationary AR(1): x_{t+1} = rho x_t + eps_t, eps ~ N(0, 1), x_0 ~ N(0, 1/(1 - rho^2)).
std::vector<double> ar1(double rho, std::size_t n, unsigned seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> eps(0.0, 1.0);
  std::vector<double> x(n);
  x[0] = eps(gen) / std::sqrt(1.0 - rho * rho);
  for (std::size_t t = 1; t < n; ++t) x[t] = rho * x[t - 1] + eps(gen);
  return x;
}

// Exact standard deviation of the mean of n samples of the stationary AR(1):
// Var(xbar) = (sigma^2/n) [1 + 2 sum_{k=1}^{n-1} (1 - k/n) rho^k], sigma^2 = 1/(1 - rho^2)
// (summed directly, independently of the closed form used in the comments below).
double ar1_exact_stderr(double rho, std::size_t n) {
  const double s2 = 1.0 / (1.0 - rho * rho);
  double sum = 1.0, rk = 1.0;
  const double nd = static_cast<double>(n);
  for (std::size_t k = 1; k < n; ++k) {
    rk *= rho;
    if (rk < 1e-300) break;
    sum += 2.0 * (1.0 - static_cast<double>(k) / nd) * rk;
  }
  return std::sqrt(s2 / nd * sum);
}

double rel(double a, double b) { return std::abs(a / b - 1.0); }

}  // namespace

// Tolerance 15 % on the standard error for rho = 0.9, n = 2^17 (tau_int = 9.5):
//  * blocking: the plateau test selects blocks of b ~ 64-256 samples (lag-1
//    correlation of AR(1) block means ~ 4.7/b, detectable while n/b (4.7/b)^2 > ~7).
//    The bias of the level-b estimate of the variance is
//    -2 rho (1 - rho^b) / (b (1 - rho)^2) / ((1 + rho)/(1 - rho)) = -15 % (b = 64), -7 % (b = 128),
//    i.e. -7.5 % / -3.7 % on the standard error; its relative scatter is 1/sqrt(2 n/b) = 1.6-2.2 %.
//    The worst case (b = 64) stays 4 sigma inside 15 %.
//  * Sokal: window M ~ 6 tau = 57, truncation bias rho^M/(1 - rho)/tau < 0.1 %, relative scatter
//    of tau_int sqrt(2 (2M + 1)/n) = 4.2 %, i.e. 2.1 % on the error: 15 % is 7 sigma.
//  * the naive error std/sqrt(n) is sqrt(2 tau_int) = 4.4 times too small, so it fails by 77 %.
TEST(BlockAverage, RecoversTheErrorOfTheMeanOfAr1) {
  const double rho = 0.9;
  const std::size_t n = std::size_t{1} << 17;
  const double exact = ar1_exact_stderr(rho, n);
  const double tau_exact = (1 + rho) / (2 * (1 - rho));
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    const auto x = ar1(rho, n, seed);
    const MeanError e = block_average(x);
    EXPECT_LT(rel(e.stderr_, exact), 0.15) << "seed " << seed << " stderr " << e.stderr_ << " exact " << exact
                                          << " block " << e.block_size;
    EXPECT_LT(rel(e.tau_int, tau_exact), 0.30) << "seed " << seed;  // tau ~ stderr^2: twice the tolerance
    EXPECT_NEAR(e.n_eff, static_cast<double>(n) / (2 * e.tau_int), 1e-9 * n);
    EXPECT_EQ(e.n, static_cast<long>(n));
    EXPECT_TRUE(e.reliable);
    EXPECT_GE(e.block_size, 16);  // a plateau beyond the correlation time, not level 0
    // The mean is the plain mean of all samples.
    EXPECT_NEAR(e.mean, std::accumulate(x.begin(), x.end(), 0.0) / n, 1e-12);
    // The test discriminates: the naive estimate fails it.
    EXPECT_GT(rel(e.naive_stderr, exact), 0.15) << "seed " << seed;
  }
}

TEST(AutocorrelationMean, SokalWindowRecoversTauIntOfAr1) {
  const double rho = 0.9;
  const std::size_t n = std::size_t{1} << 17;
  const double exact = ar1_exact_stderr(rho, n);
  const double tau_exact = (1 + rho) / (2 * (1 - rho));
  for (unsigned seed : {11u, 12u, 13u, 14u, 15u}) {
    const auto x = ar1(rho, n, seed);
    const MeanError e = autocorrelation_mean(x);
    EXPECT_LT(rel(e.stderr_, exact), 0.15) << "seed " << seed;
    EXPECT_LT(rel(e.tau_int, tau_exact), 0.15) << "seed " << seed << " tau " << e.tau_int;
    // Sokal's error bar on tau_int is consistent with the deviation (4 of its sigmas).
    EXPECT_LT(std::abs(e.tau_int - tau_exact), 4 * e.tau_int_err) << "seed " << seed;
    EXPECT_TRUE(e.reliable);
    EXPECT_GE(static_cast<double>(e.block_size), 6.0 * e.tau_int);  // the window condition M >= c tau
    EXPECT_GT(rel(e.naive_stderr, exact), 0.15);
  }
}

// iid data: both estimators reduce to the naive error. For n = 2^16 the level-0 estimate
// scatters by 1/sqrt(2n) = 0.3 %; even a plateau chosen at level 6 (1024 blocks) scatters
// by 2.2 %, so 10 % is safe.
TEST(StatsMean, IidDataGiveTheNaiveError) {
  const std::size_t n = std::size_t{1} << 16;
  for (unsigned seed : {21u, 22u, 23u}) {
    const auto x = ar1(0.0, n, seed);
    const double exact = 1.0 / std::sqrt(static_cast<double>(n));
    const MeanError b = block_average(x), a = autocorrelation_mean(x);
    EXPECT_LT(rel(b.stderr_, exact), 0.10) << "seed " << seed;
    EXPECT_LT(rel(a.stderr_, exact), 0.10) << "seed " << seed;
    EXPECT_LT(rel(b.naive_stderr, exact), 0.02);
    EXPECT_NEAR(a.tau_int, 0.5, 0.05);
  }
}

// Blocking on a length that is not a power of two (trailing odd samples dropped per level).
TEST(BlockAverage, WorksForAnyLength) {
  const double rho = 0.8;
  const std::size_t n = 100000;
  const auto x = ar1(rho, n, 7);
  const MeanError e = block_average(x);
  EXPECT_LT(rel(e.stderr_, ar1_exact_stderr(rho, n)), 0.15);
}

TEST(BlockAverage, EdgeCasesAndErrors) {
  EXPECT_THROW(block_average(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(autocorrelation_mean(std::vector<double>{}), std::invalid_argument);
  std::vector<double> bad{1.0, 2.0, NAN, 4.0};
  try {
    block_average(bad);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("x[2]"), std::string::npos) << ex.what();
  }
  const MeanError one = block_average(std::vector<double>{3.0});
  EXPECT_EQ(one.mean, 3.0);
  EXPECT_TRUE(std::isnan(one.stderr_));
  EXPECT_FALSE(one.reliable);
  const MeanError flat = block_average(std::vector<double>(100, 2.5));
  EXPECT_EQ(flat.mean, 2.5);
  EXPECT_EQ(flat.stderr_, 0.0);
  // A strongly correlated short series cannot reach a plateau with many blocks: flagged.
  // (tau_int = 999.5 > n = 512: both estimators are far off and say so.)
  const auto shortx = ar1(0.999, 512, 3);
  EXPECT_FALSE(block_average(shortx).reliable);
  EXPECT_FALSE(autocorrelation_mean(shortx).reliable);
}

TEST(Series, KeepsSamplesAndReportsTheBlockedError) {
  Series s;
  const auto x = ar1(0.5, 4096, 9);
  for (double v : x) s.push(v);
  ASSERT_EQ(s.size(), x.size());
  EXPECT_EQ(s.values()[17], x[17]);
  const MeanError a = s.mean_error(), b = block_average(x);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.stderr_, b.stderr_);
  s.clear();
  EXPECT_EQ(s.size(), 0u);
}

TEST(WeightedLinearFit, ExactOnExactData) {
  std::vector<double> x{-1.0, 0.5, 2.0, 3.5, 7.0}, y, sig{0.1, 0.2, 0.3, 0.1, 1.0};
  for (double v : x) y.push_back(2.0 - 3.0 * v);
  for (const auto& s : {std::vector<double>{}, sig}) {
    const LinearFit f = weighted_linear_fit(x, y, s);
    EXPECT_NEAR(f.slope, -3.0, 1e-12);
    EXPECT_NEAR(f.intercept, 2.0, 1e-12);
    EXPECT_NEAR(f.value_at(10.0), -28.0, 1e-11);
    EXPECT_NEAR(f.chi2, 0.0, 1e-20);
  }
  EXPECT_NEAR(weighted_linear_fit(x, y, {}).slope_err, 0.0, 1e-12);  // no residual, no error
}

// Parameter errors against the textbook (non-centred) formulas, e.g. Press et al.,
// Numerical Recipes §15.2: Delta = S Sxx - Sx^2, var(a) = Sxx/Delta, var(b) = S/Delta, cov = -Sx/Delta.
TEST(WeightedLinearFit, ErrorsMatchTheAnalyticFormula) {
  std::vector<double> x{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, y, sig;
  for (std::size_t i = 0; i < x.size(); ++i) {
    y.push_back(1.0 + 0.5 * x[i] + 0.3 * std::sin(3.0 * x[i]));
    sig.push_back(0.1 + 0.05 * static_cast<double>(i));
  }
  double S = 0, Sx = 0, Sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double w = 1 / (sig[i] * sig[i]);
    S += w;
    Sx += w * x[i];
    Sxx += w * x[i] * x[i];
  }
  const double D = S * Sxx - Sx * Sx;
  const LinearFit f = weighted_linear_fit(x, y, sig);
  EXPECT_NEAR(f.slope_err, std::sqrt(S / D), 1e-12 * std::sqrt(S / D));
  EXPECT_NEAR(f.intercept_err, std::sqrt(Sxx / D), 1e-12 * std::sqrt(Sxx / D));
  EXPECT_NEAR(f.cov, -Sx / D, 1e-12 * std::abs(Sx / D));
  const double xq = 4.2;
  EXPECT_NEAR(f.err_at(xq), std::sqrt((Sxx - 2 * xq * Sx + xq * xq * S) / D), 1e-12);
  EXPECT_EQ(f.dof, 8);
}

// Unweighted: errors from the residuals agree with the scatter over many noisy realisations.
// 2000 realisations: the empirical std is known to 1/sqrt(2*2000) = 1.6 %, the mean reported
// error (from s^2 with 8 dof) to better than 1 %, so 6 % is ~3 sigma.
TEST(WeightedLinearFit, ResidualErrorsAreConsistentWithTheScatter) {
  std::mt19937_64 gen(5);
  std::normal_distribution<double> noise(0.0, 0.4);
  std::vector<double> x{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const int R = 2000;
  double sb = 0, sbb = 0, sv = 0, svv = 0, eb = 0, ev = 0;
  const double xq = 7.5;
  for (int r = 0; r < R; ++r) {
    std::vector<double> y;
    for (double v : x) y.push_back(3.0 + 0.2 * v + noise(gen));
    const LinearFit f = weighted_linear_fit(x, y, {});
    sb += f.slope;
    sbb += f.slope * f.slope;
    sv += f.value_at(xq);
    svv += f.value_at(xq) * f.value_at(xq);
    eb += f.slope_err * f.slope_err;
    ev += f.err_at(xq) * f.err_at(xq);
  }
  const double sd_b = std::sqrt(sbb / R - (sb / R) * (sb / R)), sd_v = std::sqrt(svv / R - (sv / R) * (sv / R));
  EXPECT_NEAR(sb / R, 0.2, 3 * sd_b / std::sqrt(R));
  EXPECT_LT(rel(std::sqrt(eb / R), sd_b), 0.06);
  EXPECT_LT(rel(std::sqrt(ev / R), sd_v), 0.06);
}

TEST(WeightedLinearFit, RejectsBadInput) {
  const std::vector<double> x{1, 2, 3}, y{1, 2, 3};
  EXPECT_THROW(weighted_linear_fit(x, std::vector<double>{1, 2}, {}), std::invalid_argument);
  EXPECT_THROW(weighted_linear_fit(x, y, std::vector<double>{1, 1}), std::invalid_argument);
  EXPECT_THROW(weighted_linear_fit(x, y, std::vector<double>{1, 0, 1}), std::invalid_argument);
  EXPECT_THROW(weighted_linear_fit(std::vector<double>{2, 2, 2}, y, {}), std::invalid_argument);
  EXPECT_THROW(weighted_linear_fit(std::vector<double>{1}, std::vector<double>{1}, {}), std::invalid_argument);
  const LinearFit two = weighted_linear_fit(std::vector<double>{0, 1}, std::vector<double>{1, 3}, {});
  EXPECT_NEAR(two.slope, 2.0, 1e-14);
  EXPECT_TRUE(std::isnan(two.slope_err));  // no residual degree of freedom
}
