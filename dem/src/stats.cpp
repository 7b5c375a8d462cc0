// Statistics of correlated time series; formulas and references in stats.hpp.
#include "segflux/dem/stats.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <utility>

#include <boost/math/distributions/chi_squared.hpp>
#include <unsupported/Eigen/FFT>

namespace segflux::dem {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_finite(std::span<const double> x, const char* who, const char* what) {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw std::invalid_argument(std::string(who) + ": " + what + "[" + std::to_string(i) +
                                  "] = " + std::to_string(x[i]) + " is not finite");
}

double mean_of(std::span<const double> x) {
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

// Biased variance (divisor n) about m.
double var_of(std::span<const double> x, double m) {
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return s / static_cast<double>(x.size());
}

// chi^2 quantile at probability 0.99 with k degrees of freedom.
double chi2_q99(long k) {
  return boost::math::quantile(boost::math::chi_squared(static_cast<double>(k)), 0.99);
}

void fill_common(MeanError& r, double mean, double var0, long n) {
  r.mean = mean;
  r.n = n;
  r.naive_stderr = n > 1 ? std::sqrt(var0 * static_cast<double>(n) / static_cast<double>(n - 1) /
                                     static_cast<double>(n))
                         : kNaN;
}

}  // namespace

MeanError block_average(std::span<const double> x) {
  if (x.empty()) throw std::invalid_argument("block_average: empty series");
  check_finite(x, "block_average", "x");
  MeanError r;
  const long n = static_cast<long>(x.size());
  const double m = mean_of(x);
  const double var0 = var_of(x, m);
  fill_common(r, m, var0, n);
  if (n == 1) {
    r.stderr_ = r.tau_int = r.n_eff = kNaN;
    r.reliable = false;
    return r;
  }
  if (var0 == 0.0) {  // constant series: no fluctuation, no correlation to measure
    r.stderr_ = 0;
    r.tau_int = 0.5;
    r.n_eff = static_cast<double>(n);
    r.blocks = n;
    return r;
  }
  // Per level k: n_k, biased variance s_k^2 and lag-1 autocovariance gamma_k of the block means.
  std::vector<double> level(x.begin(), x.end());
  std::vector<long> nk;
  std::vector<double> s2, g;
  while (level.size() >= 2) {
    const std::span<const double> lv(level);
    const double mk = mean_of(lv), vk = var_of(lv, mk);
    double gk = 0;
    for (std::size_t i = 0; i + 1 < level.size(); ++i) gk += (level[i] - mk) * (level[i + 1] - mk);
    nk.push_back(static_cast<long>(level.size()));
    s2.push_back(vk);
    g.push_back(gk / static_cast<double>(level.size()));
    const std::size_t half = level.size() / 2;  // drop a trailing odd sample (Flyvbjerg–Petersen)
    for (std::size_t i = 0; i < half; ++i) level[i] = 0.5 * (level[2 * i] + level[2 * i + 1]);
    level.resize(half);
  }
  const long L = static_cast<long>(nk.size());
  // M_j accumulated from the top level down (Jonsson 2018, eq. for M_j; see header).
  std::vector<double> M(static_cast<std::size_t>(L), 0.0);
  double acc = 0;
  for (long k = L - 1; k >= 0; --k) {
    const auto ku = static_cast<std::size_t>(k);
    // gamma_k + (n_k - 1) s_k^2 / n_k^2 removes the O(1/n_k) bias of the lag-1 autocovariance
    // of uncorrelated data (Jonsson 2018, definition of M_j).
    if (s2[ku] > 0) {
      const double nd = static_cast<double>(nk[ku]);
      const double c = (g[ku] + (nd - 1.0) * s2[ku] / (nd * nd)) / s2[ku];
      acc += nd * c * c;
    }
    M[ku] = acc;
  }
  long j = L - 1;
  for (long k = 0; k < L; ++k)
    if (M[static_cast<std::size_t>(k)] < chi2_q99(L - k)) {
      j = k;
      break;
    }
  const auto ju = static_cast<std::size_t>(j);
  r.stderr_ = std::sqrt(s2[ju] / static_cast<double>(nk[ju] - 1));
  r.blocks = nk[ju];
  r.block_size = 1L << j;
  // Jonsson's test has little power with few blocks: on series much shorter than needed it
  // accepts the level with ~16 blocks whatever the correlation (checked on AR(1), rho = 0.999,
  // n = 512). Only a plateau with >= 32 blocks is called reliable.
  r.reliable = r.blocks >= 32;
  // 2 tau_int = (true variance of the mean) / (naive variance of the mean).
  r.tau_int = 0.5 * (r.stderr_ * r.stderr_) / (r.naive_stderr * r.naive_stderr);
  r.n_eff = static_cast<double>(n) / (2.0 * r.tau_int);
  return r;
}

MeanError autocorrelation_mean(std::span<const double> x) { return autocorrelation_mean(x, 6.0); }

MeanError conservative_mean(std::span<const double> x) {
  MeanError b = block_average(x);
  if (x.size() < 2) return b;
  const MeanError s = autocorrelation_mean(x);
  b.stderr_ = std::max(b.stderr_, s.stderr_);
  b.tau_int = std::max(b.tau_int, s.tau_int);
  b.n_eff = b.tau_int > 0 ? static_cast<double>(b.n) / (2.0 * b.tau_int) : b.n_eff;
  b.reliable = b.reliable && s.reliable;
  return b;
}

MeanError autocorrelation_mean(std::span<const double> x, double c) {
  if (x.empty()) throw std::invalid_argument("autocorrelation_mean: empty series");
  if (!(c > 0)) throw std::invalid_argument("autocorrelation_mean: window factor c = " +
                                            std::to_string(c) + " must be > 0");
  check_finite(x, "autocorrelation_mean", "x");
  MeanError r;
  const long n = static_cast<long>(x.size());
  const double m = mean_of(x);
  const double var0 = var_of(x, m);
  fill_common(r, m, var0, n);
  if (n == 1) {
    r.stderr_ = r.tau_int = r.n_eff = r.tau_int_err = kNaN;
    r.reliable = false;
    return r;
  }
  if (var0 == 0.0) {
    r.stderr_ = 0;
    r.tau_int = 0.5;
    r.n_eff = static_cast<double>(n);
    return r;
  }
  // C(t) for all t by the Wiener–Khinchin theorem on the zero-padded series (no wrap-around).
  std::size_t N2 = 1;
  while (N2 < 2 * x.size()) N2 <<= 1;
  std::vector<double> a(N2, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) a[i] = x[i] - m;
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  fft.fwd(spec, a);  // the full spectrum of the real series
  for (auto& v : spec) v = std::norm(v);
  fft.inv(a, spec);  // back to the (real) autocovariance, times n
  const double c0 = a[0];  // = n var0
  double tau = 0.5;
  long M = 0;
  bool found = false;
  for (long t = 1; t < n / 2; ++t) {
    tau += a[static_cast<std::size_t>(t)] / c0;
    if (static_cast<double>(t) >= c * tau) {
      M = t;
      found = true;
      break;
    }
    M = t;
  }
  if (tau <= 0) tau = kNaN;  // anticorrelation beyond what a variance can express
  r.tau_int = tau;
  r.block_size = M;
  // Sokal: the window estimate needs n >> tau_int (he advises n >~ 1000 tau); below 100 tau the
  // estimate of tau_int itself is biased low (measured on AR(1)), so it is flagged.
  r.reliable = found && static_cast<double>(n) >= 100.0 * tau;
  r.stderr_ = std::sqrt(2.0 * tau * var0 / static_cast<double>(n));
  r.n_eff = static_cast<double>(n) / (2.0 * tau);
  r.tau_int_err = tau * std::sqrt(2.0 * (2.0 * static_cast<double>(M) + 1.0) / static_cast<double>(n));
  return r;
}

double LinearFit::err_at(double x) const {
  const double v = intercept_err * intercept_err + x * x * slope_err * slope_err + 2.0 * x * cov;
  return std::sqrt(std::max(v, 0.0));
}

LinearFit weighted_linear_fit(std::span<const double> x, std::span<const double> y,
                              std::span<const double> sigma) {
  const std::string who = "weighted_linear_fit";
  if (x.size() != y.size())
    throw std::invalid_argument(who + ": x has " + std::to_string(x.size()) + " values, y has " +
                                std::to_string(y.size()));
  if (!sigma.empty() && sigma.size() != x.size())
    throw std::invalid_argument(who + ": sigma has " + std::to_string(sigma.size()) +
                                " values, x has " + std::to_string(x.size()) + " (empty sigma = unweighted)");
  if (x.size() < 2)
    throw std::invalid_argument(who + ": needs at least 2 points, got " + std::to_string(x.size()));
  check_finite(x, who.c_str(), "x");
  check_finite(y, who.c_str(), "y");
  const bool weighted = !sigma.empty();
  if (weighted)
    for (std::size_t i = 0; i < sigma.size(); ++i)
      if (!(sigma[i] > 0) || !std::isfinite(sigma[i]))
        throw std::invalid_argument(who + ": sigma[" + std::to_string(i) + "] = " +
                                    std::to_string(sigma[i]) + " must be finite and > 0");
  auto w = [&](std::size_t i) { return weighted ? 1.0 / (sigma[i] * sigma[i]) : 1.0; };
  // Centred sums (numerically stable when x is far from 0).
  double S = 0, Sx = 0, Sy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    S += w(i);
    Sx += w(i) * x[i];
    Sy += w(i) * y[i];
  }
  const double xb = Sx / S, yb = Sy / S;
  double Sxx = 0, Sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    Sxx += w(i) * (x[i] - xb) * (x[i] - xb);
    Sxy += w(i) * (x[i] - xb) * (y[i] - yb);
  }
  if (!(Sxx > 0)) throw std::invalid_argument(who + ": all x equal (x = " + std::to_string(xb) + ")");
  LinearFit f;
  f.slope = Sxy / Sxx;
  f.intercept = yb - f.slope * xb;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double res = y[i] - f.value_at(x[i]);
    f.chi2 += w(i) * res * res;
  }
  f.dof = static_cast<long>(x.size()) - 2;
  double scale = 1.0;
  if (!weighted) scale = f.dof > 0 ? f.chi2 / static_cast<double>(f.dof) : kNaN;
  f.slope_err = std::sqrt(scale / Sxx);
  f.intercept_err = std::sqrt(scale * (1.0 / S + xb * xb / Sxx));
  f.cov = -scale * xb / Sxx;
  return f;
}

}  // namespace segflux::dem
