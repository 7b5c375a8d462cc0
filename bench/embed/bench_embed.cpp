// Batch evaluation benchmark of the C ABI (segflux.h).
//
// Measures, in one run and on one thread (so "per core"):
//   batch  segflux_evaluate_batch over N points (struct of arrays): F_seg of
//          eq. (3.3) with PCHIP lookups of F(μ, 4) and G(μ, 4), the drag C_d(I)
//          and a(I), and the outputs F_seg, w, D;
//   naive  the same N points through segflux_evaluate, one call per point;
//   err    segflux_evaluate_batch_err with both error outputs (F_seg_err, w_err);
// and reports evaluations/s for each, the ratios batch/naive and batch/err, and
// whether the paths agree bit for bit. Fixed workload: N = 4096 random dense-flow states at R = 4
// (μ ∈ [0.29, 0.44], inside the default law's measured ranges, P ∈ [500, 9500] Pa, both gradients non-zero, γ̇ from the
// provisional rheology), repeated for at least --seconds (default 1) of wall
// time; rates are per CPU-second of the benchmark thread (the machine may be shared).
// Usage: bench_embed [--n N] [--seconds T] [--quick]
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "segflux.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of this thread: on a shared machine the wall clock also counts the
// time other processes held the core; "per core" is per CPU-second.
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

[[noreturn]] void die(const char* what) {
  std::fprintf(stderr, "bench_embed: %s: %s\n", what, segflux_last_error());
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 4096;
  double min_seconds = 1.0;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--quick")) min_seconds = 0.05;
    else if (!std::strcmp(argv[a], "--n") && a + 1 < argc) n = std::strtoull(argv[++a], nullptr, 10);
    else if (!std::strcmp(argv[a], "--seconds") && a + 1 < argc) min_seconds = std::strtod(argv[++a], nullptr);
    else {
      std::fprintf(stderr, "usage: bench_embed [--n N] [--seconds T] [--quick]\n");
      return 2;
    }
  }
  segflux_laws* laws = nullptr;
  if (segflux_laws_load_default(&laws) != SEGFLUX_OK) die("load");
  const segflux_grain grain{1.5e-3, 6e-3, 2500.0};

  std::vector<double> mu(n), P(n), dPdz(n), dtau(n), gd(n), gz(n);
  std::mt19937_64 rng(2016);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    mu[i] = 0.29 + 0.15 * u(rng);  // inside the default law's measured F, G (mu) and C_d, a (I) ranges
    P[i] = 500.0 + 9000.0 * u(rng);
    dPdz[i] = -2500.0 * 0.8 * 9.81 * (0.5 + u(rng));
    dtau[i] = 2e4 * (u(rng) - 0.5);
    gd[i] = (mu[i] - 0.28) / 1.1 * std::sqrt(P[i] / 2500.0) / 1.5e-3;
    gz[i] = -9.81;
  }
  std::vector<double> Fs(n), w(n), D(n), Fs1(n), w1(n), D1(n);

  // batch
  std::size_t reps = 0;
  auto t0 = Clock::now();
  double c0 = thread_cpu_seconds();
  double tb = 0.0;
  do {
    if (segflux_evaluate_batch(laws, &grain, n, mu.data(), P.data(), dPdz.data(), dtau.data(), gd.data(), gz.data(),
                               SEGFLUX_POLICY_ERROR, Fs.data(), w.data(), D.data(), nullptr, nullptr,
                               nullptr) != SEGFLUX_OK)
      die("batch");
    ++reps;
  } while ((tb = seconds_since(t0)) < min_seconds);
  const double cb = thread_cpu_seconds() - c0;
  const double batch_rate = static_cast<double>(reps * n) / cb;

  // naive: one C call per point
  std::size_t reps1 = 0;
  t0 = Clock::now();
  c0 = thread_cpu_seconds();
  double tn = 0.0;
  do {
    for (std::size_t i = 0; i < n; ++i) {
      const segflux_state s{mu[i], P[i], dPdz[i], dtau[i], gd[i], gz[i]};
      segflux_result r;
      if (segflux_evaluate(laws, &grain, &s, SEGFLUX_POLICY_ERROR, &r) != SEGFLUX_OK) die("one point");
      Fs1[i] = r.F_seg;
      w1[i] = r.w;
      D1[i] = r.D;
    }
    ++reps1;
  } while ((tn = seconds_since(t0)) < min_seconds / 2);
  const double cn = thread_cpu_seconds() - c0;
  const double naive_rate = static_cast<double>(reps1 * n) / cn;

  // err: the batch plus the standard errors of F_seg and w
  std::vector<double> Fs2(n), w2(n), D2(n), Fe(n), we(n);
  std::size_t reps2 = 0;
  t0 = Clock::now();
  c0 = thread_cpu_seconds();
  double te = 0.0;
  do {
    if (segflux_evaluate_batch_err(laws, &grain, n, mu.data(), P.data(), dPdz.data(), dtau.data(), gd.data(),
                                   gz.data(), SEGFLUX_POLICY_ERROR, Fs2.data(), w2.data(), D2.data(), nullptr,
                                   nullptr, Fe.data(), we.data(), nullptr) != SEGFLUX_OK)
      die("batch_err");
    ++reps2;
  } while ((te = seconds_since(t0)) < min_seconds / 2);
  const double ce = thread_cpu_seconds() - c0;
  const double err_rate = static_cast<double>(reps2 * n) / ce;

  bool agree = true;
  for (std::size_t i = 0; i < n; ++i) agree &= Fs2[i] == Fs[i] && w2[i] == w[i] && D2[i] == D[i];
  for (std::size_t i = 0; i < n; ++i) agree &= Fs[i] == Fs1[i] && w[i] == w1[i] && D[i] == D1[i];
  double checksum = 0.0;
  for (std::size_t i = 0; i < n; ++i) checksum += w[i];

  std::printf("bench_embed: %zu points at R = 4, eq. (3.3) + w + D with PCHIP tables, 1 thread\n", n);
  std::printf("batch  (segflux_evaluate_batch): %.3e evaluations/s/core (%zu sweeps, %.2f s CPU, %.2f s wall)\n",
              batch_rate, reps, cb, tb);
  std::printf("naive  (segflux_evaluate loop) : %.3e evaluations/s/core (%zu sweeps, %.2f s CPU, %.2f s wall)\n",
              naive_rate, reps1, cn, tn);
  std::printf("err    (segflux_evaluate_batch_err): %.3e evaluations/s/core (%zu sweeps, %.2f s CPU, %.2f s wall)\n",
              err_rate, reps2, ce, te);
  std::printf("ratio batch/err = %.1f (the errors cost one evaluate_local + evaluate_local_errors per point)\n",
              batch_rate / err_rate);
  std::printf("ratio batch/naive = %.1f; target 5e7/s/core: %s\n", batch_rate / naive_rate,
              batch_rate >= 5e7 ? "met" : "NOT met");
  std::printf("agree = %s (batch, one-point and batch_err values bitwise equal); checksum sum(w) = %.6e\n",
              agree ? "yes" : "NO", checksum);
  segflux_laws_free(laws);
  return agree ? 0 : 1;
}
