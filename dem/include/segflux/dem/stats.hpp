#pragma once
// Statistics of correlated time series from DEM runs: the mean with its
// standard error, and weighted straight-line fits.
//
// Samples from a DEM run (the wall stress every few steps, the intruder's
// height, a slab's P) are correlated over many samples, so the naive standard
// error std/sqrt(n) underestimates the error of the mean by a factor
// sqrt(2 tau_int). Two estimators of the true error are given:
//
//  * block_average — Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989):
//    repeatedly average neighbouring pairs, x'_i = (x_{2i} + x_{2i+1})/2
//    (a trailing odd sample is dropped at each level); at level k the n_k
//    block means give the estimate  sigma_k^2 = s_k^2 / (n_k - 1), with s_k^2
//    the biased variance of the block means. It rises with k until the blocks
//    are longer than the correlation time and then stays on a plateau.
//    The plateau level is chosen automatically by the criterion of
//    M. Jonsson, Phys. Rev. E 98, 043304 (2018): with gamma_k the lag-1
//    autocovariance of the level-k block means (divisor n_k),
//        M_j = sum_{k >= j} n_k (gamma_k / s_k^2)^2 ,
//    which is chi^2-distributed with (L - j) degrees of freedom when the block
//    means of all levels k >= j are uncorrelated (L = number of levels with
//    n_k >= 2); the chosen level is the smallest j with
//    M_j < chi^2_{0.99}(L - j).
//
//  * autocorrelation_mean — A. D. Sokal, "Monte Carlo methods in statistical
//    mechanics", Cargese lectures (1996), §3: normalised autocorrelation
//    rho(t) = C(t)/C(0), C(t) = (1/n) sum_{i<n-t} (x_i - xbar)(x_{i+t} - xbar)
//    (computed by FFT, O(n log n)); tau_int(M) = 1/2 + sum_{t=1}^{M} rho(t);
//    window: the smallest M with M >= c tau_int(M) (c = 6 by default);
//    stderr^2 = 2 tau_int C(0) / n;  var(tau_int) ~ 2 (2M+1) tau_int^2 / n.
//
// Accuracy measured on AR(1) (tests/dem/test_stats.cpp and the module note): with
// n = 2^17, rho = 0.9 (tau_int = 9.5) both are within 6 % of the exact error. On short
// series both err low: blocking by 10-25 % at n = 4096 (~430 tau_int), because the plateau
// test cannot see the residual correlation of few blocks; Sokal's window is unbiased there
// but noisier (±20 %). Aim for n >~ 1000 tau_int and compare the two.
//
// For an AR(1) process x_{t+1} = rho x_t + eps, tau_int = (1+rho)/(2(1-rho)).
// tau_int is "in samples": n_eff = n / (2 tau_int) independent samples.
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

namespace segflux::dem {

// Mean of a correlated time series with its statistical error.
struct MeanError {
  double mean = 0, stderr_ = 0;  // standard error of the mean (NOT the naive std/sqrt(n))
  double tau_int = 0;            // integrated autocorrelation time, in samples
  long n = 0;                    // samples
  double n_eff = 0;              // n / (2 tau_int)
  // Added members (diagnostics):
  double naive_stderr = 0;       // sqrt(s^2/(n-1)), for comparison only
  double tau_int_err = 0;        // Sokal's estimate of the error of tau_int (autocorrelation_mean only)
  long block_size = 1;           // block_average: samples per block at the chosen level;
                                 // autocorrelation_mean: the window M
  long blocks = 0;               // block_average: number of blocks at the chosen level
  bool reliable = true;          // false when the series is too short for the estimator:
                                 // block_average: fewer than 32 blocks at the chosen level;
                                 // autocorrelation_mean: no window found or n < 100 tau_int
};

// Flyvbjerg–Petersen blocking with the plateau chosen by Jonsson's (2018) test.
// Throws std::invalid_argument if x is empty or holds a non-finite value (names the index).
// n == 1: stderr_ = NaN, reliable = false. A constant series gives stderr_ = 0, tau_int = 0.5.
MeanError block_average(std::span<const double> x);

// Sokal's automatic windowing of the integrated autocorrelation time, window
// factor c (Sokal recommends 4–10; 6 is adequate for nearly exponential decay).
MeanError autocorrelation_mean(std::span<const double> x);
MeanError autocorrelation_mean(std::span<const double> x, double c);

// The error every DEM summary reports: the larger of the blocking and the Sokal
// estimates (in runs only a few correlation times long both tend to
// underestimate). mean and blocks from block_average; tau_int the larger of the
// two; reliable only when both are.
MeanError conservative_mean(std::span<const double> x);

// Straight line y = intercept + slope x by (weighted) least squares.
//   weights w_i = 1/sigma_i^2; xbar = sum w x / sum w; Sxx = sum w (x - xbar)^2
//   slope = sum w (x - xbar) y / Sxx, intercept = ybar - slope xbar
//   var(slope) = 1/Sxx, var(intercept) = 1/sum w + xbar^2/Sxx, cov = -xbar/Sxx
// With sigma given these are the absolute errors (sigma taken as known); with
// sigma empty, w = 1 and the variances are multiplied by the residual variance
// s^2 = sum r^2 / (n - 2) (errors NaN when n == 2: no residual degree of freedom).
struct LinearFit {
  double slope = 0, intercept = 0, slope_err = 0, intercept_err = 0;
  double value_at(double x) const { return intercept + slope * x; }
  double err_at(double x) const;  // sqrt(var(a) + x^2 var(b) + 2 x cov(a,b)), uses covariance
  double cov = 0;                 // covariance of (intercept, slope)
  // Added members:
  double chi2 = 0;                // sum w r^2 (weighted) or sum r^2 (unweighted)
  long dof = 0;                   // n - 2
};
// sigma empty → unweighted, errors from residuals. Throws std::invalid_argument on
// size mismatch, n < 2, a non-finite value, sigma_i <= 0, or all x equal.
LinearFit weighted_linear_fit(std::span<const double> x, std::span<const double> y,
                              std::span<const double> sigma);

// A time series that keeps its samples (doubles) and reports MeanError; cheap to append.
class Series {
 public:
  void push(double v) { v_.push_back(v); }
  std::size_t size() const { return v_.size(); }
  std::span<const double> values() const { return v_; }
  MeanError mean_error() const { return block_average(v_); }  // block_average
  void clear() { v_.clear(); }
  void reserve(std::size_t n) { v_.reserve(n); }
 private:
  std::vector<double> v_;
};

}  // namespace segflux::dem
