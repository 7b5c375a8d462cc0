// Throughput of the DEM engine on the dense reference cell (≈ 40 d × 40 d,
// ~1700 grains, g = 0, P0 = 1600 Pa, V = 2.5 m/s, the paper's contact
// parameters, Δt = t_c/50), measured in particle-steps per second with 1 and 2
// threads from the same prepared state. It also writes that state as a LAMMPS
// data file plus the matching parameters, so run_bench.sh can time LAMMPS
// (pair_style gran/hooke/history) on exactly the same cell as the baseline.
//
// usage: dem_bench OUTDIR [steps] [repeats]   (best of `repeats`, default 3)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "segflux/dem/build.hpp"
#include "segflux/dem/experiment.hpp"
#include "segflux/dem/system.hpp"

using namespace segflux::dem;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: dem_bench OUTDIR [steps]\n");
    return 2;
  }
  const std::string out = argv[1];
  const long steps = argc > 2 ? std::stol(argv[2]) : 20000;
  CellSpec spec;  // defaults: d = 1.5 mm ±20 %, 40 d wide, 1700 grains
  std::mt19937_64 rng(1);
  Particles P = build_cell(spec, rng);
  SystemParams p;
  p.Lx = spec.width_d * spec.d;
  p.P0 = 1600;
  p.dt = 0.02 * collision_time(p.contact, lightest_pair_meff(spec));
  p.skin = 0.3 * spec.d;
  p.max_overlap = 0.3;
  p.plate_vmax = 0.25;
  p.sort_every = 8;  // as the experiment driver
  // DEM_BENCH_SORT=N: reorder every N builds (0: never), to measure what the reorder buys
  if (const char* so = std::getenv("DEM_BENCH_SORT")) p.sort_every = std::atoi(so);
  System s(p, std::move(P), 1);
  // DEM_BENCH_STATE=FILE: reuse the prepared state from FILE (written on the first use),
  // to time many builds quickly; the timing itself is unchanged
  const char* cache = std::getenv("DEM_BENCH_STATE");
  bool cached = false;
  if (cache) {
    std::ifstream in(cache, std::ios::binary);
    if (in) {
      s.load(in);
      cached = true;
    }
  }
  // compaction, then 1 strain of shear with V ramped up over 0.2 strain
  double last = s.gap();
  if (!cached) {
    for (int k = 0; k < 400; ++k) {
      s.run(500);
      if (std::fabs(s.gap() - last) < 1e-3 * spec.d) break;
      last = s.gap();
    }
    s.mutable_params().plate_vmax = 0;
    const double t0 = s.time();
    while (s.strain() < 1.0) {
      const double ramp = 0.2 * s.gap() / 2.5;
      s.mutable_params().V = 2.5 * std::min(1.0, std::max(1e-3, (s.time() - t0) / ramp));
      s.step();
    }
  }
  // DEM_BENCH_MIX=STRAIN: shear that much more (2 threads, untimed) before timing, so that
  // the grains have mixed as in a long run (the fresh cell is still ordered row by row);
  // the LAMMPS files below then describe the mixed state (a cached state is used as it is)
  if (const char* mix = std::getenv("DEM_BENCH_MIX"); mix && !cached) {
    s.mutable_params().sort_every = p.sort_every;
    s.set_threads(2);
    const double until = s.strain() + std::atof(mix);
    while (s.strain() < until) s.run(1000);
    s.set_threads(1);
    std::printf("mixed: sheared to strain %.1f first\n", s.strain());
  }
  std::ostringstream state(std::ios::binary);
  s.save(state);
  if (cache && !cached) {
    std::ofstream o(cache, std::ios::binary);
    o << state.str();
  }
  const std::size_t n = s.particles().size();
  std::printf("cell: %zu disks (%ld free), Lx = %.4g m, gap = %.4g m (%.1f d), dt = %.4g s\n", n,
              static_cast<long>(spec.particles), p.Lx, s.gap(), s.gap() / spec.d, p.dt);
  // LAMMPS data file: z of this code is LAMMPS's y; types 1 bulk, 2 bottom, 3 top
  {
    const Particles& q = s.particles();
    double ylo = 1e9, yhi = -1e9;
    for (std::size_t i = 0; i < n; ++i) ylo = std::min(ylo, q.z[i] - q.r[i]), yhi = std::max(yhi, q.z[i] + q.r[i]);
    std::ofstream f(out + "/cell.data");
    f.precision(17);
    f << "segflux dem_bench reference cell\n\n" << n << " atoms\n3 atom types\n\n";
    f << 0.0 << " " << p.Lx << " xlo xhi\n" << ylo - 0.01 << " " << yhi + 0.03 << " ylo yhi\n-0.0015 0.0015 zlo zhi\n\n";
    f << "Atoms # sphere\n\n";
    for (std::size_t i = 0; i < n; ++i) {
      const int type = q.kind[i] == Kind::bottom ? 2 : q.kind[i] == Kind::top ? 3 : 1;
      // density column: mass is reset per atom in masses.in (2D mass per unit depth)
      f << i + 1 << " " << type << " " << 2 * q.r[i] << " " << 2500.0 << " " << q.x[i] << " " << q.z[i] << " 0\n";
    }
    f << "\nVelocities\n\n";
    for (std::size_t i = 0; i < n; ++i)
      f << i + 1 << " " << q.vx[i] << " " << q.vz[i] << " 0 0 0 " << q.w[i] << "\n";
    std::ofstream m(out + "/masses.in");
    m.precision(17);
    for (std::size_t i = 0; i < n; ++i) m << "set atom " << i + 1 << " mass " << q.m[i] << "\n";
    // LAMMPS gran/hooke/history takes damping per unit mass (force = m_eff γ v):
    // γ[1/s] = γ[kg/s] / m_eff, here for a pair of mean disks (m_eff = m/2).
    const double m_mean = 2500 * M_PI * 0.25 * spec.d * spec.d * (1 + spec.polydispersity * spec.polydispersity / 3);
    std::ofstream v(out + "/params.in");
    v.precision(17);
    v << "variable dt equal " << p.dt << "\n";
    v << "variable kn equal " << p.contact.kn << "\nvariable kt equal " << p.contact.kt << "\n";
    v << "variable gn equal " << p.contact.gamma_n / (0.5 * m_mean) << "\n";
    v << "variable gt equal " << p.contact.gamma_t / (0.5 * m_mean) << "\n";
    v << "variable mu equal " << p.contact.mu_g << "\nvariable skin equal " << p.skin << "\n";
    int ntop = 0;
    for (std::size_t i = 0; i < n; ++i) ntop += q.kind[i] == Kind::top;
    v << "variable fy equal " << -p.P0 * p.Lx / ntop << "\nvariable V equal 2.5\n";
    v << "variable steps equal " << steps << "\n";
  }
  // DEM_BENCH_CHECK=N: no timing; from the prepared state, N steps with 1 and 2 threads,
  // once by run(N) and once by N calls of step(), each followed by the state checksum
  // (the one of summary.toml): run(N) must equal the steps, and 1 thread must not change
  if (const char* chk = std::getenv("DEM_BENCH_CHECK")) {
    const long nck = std::atol(chk);
    for (int threads : {1, 2})
      for (int by_run : {1, 0}) {
        std::istringstream in(state.str(), std::ios::binary);
        System t(p, s.particles(), 1);
        t.load(in);
        t.set_threads(threads);
        const long rb0 = t.rebuilds();
        if (by_run) t.run(nck);
        else
          for (long k = 0; k < nck; ++k) t.step();
        std::printf("check threads=%d %s steps=%ld rebuilds=%ld state_checksum=%s top_fz=%.17g max_overlap=%.17g\n",
                    threads, by_run ? "run(N)" : "step()xN", nck, t.rebuilds() - rb0, state_checksum(t).c_str(),
                    t.top_fz(), t.max_overlap_ratio());
      }
    // run(n, stop, records) in chunks ending at strain marks, against step() and the accessors
    for (int threads : {1, 2}) {
      std::vector<StepRecord> got, want;
      std::string ck[2];
      long calls = 0;
      for (int by_run : {1, 0}) {
        std::istringstream in(state.str(), std::ios::binary);
        System t(p, s.particles(), 1);
        t.load(in);
        t.set_threads(threads);
        if (by_run) {
          long left = nck;
          while (left > 0) {
            const double base = t.strain();
            left -= t.run(std::min(left, 700L), [base](const System::StepInfo& i) { return i.strain - base >= 0.01; },
                          &got);
            ++calls;
          }
        } else {
          for (long k = 0; k < nck; ++k) {
            t.step();
            const int c = t.intruder();
            want.push_back({t.time(), t.strain(), t.gap(), t.top_fx(), t.top_fz(), t.bottom_fx(), t.bottom_fz(),
                            c >= 0 ? t.particles().z[c] : 0.0, c >= 0 ? t.particles().vz[c] : 0.0,
                            c >= 0 ? t.intruder_contact_fx() : 0.0, c >= 0 ? t.intruder_contact_fz() : 0.0});
          }
        }
        ck[by_run] = state_checksum(t);
      }
      const bool same = got.size() == want.size() &&
                        std::memcmp(got.data(), want.data(), got.size() * sizeof(StepRecord)) == 0;
      std::printf("check threads=%d run(n, stop, records) in %ld calls: records %s (%zu), state_checksum %s %s\n",
                  threads, calls, same ? "identical" : "DIFFER", got.size(), ck[1].c_str(),
                  ck[1] == ck[0] ? "identical" : "DIFFERS");
    }
    // a small cell with an intruder in a trap, under gravity, from the loose grid
    {
      CellSpec sp;
      sp.width_d = 12;
      sp.particles = 300;
      sp.dc_d = 3;
      std::mt19937_64 rg(5);
      Particles Q = build_cell(sp, rg);
      SystemParams q;
      q.Lx = sp.width_d * sp.d;
      q.dt = 0.02 * collision_time(q.contact, lightest_pair_meff(sp));
      q.skin = 0.3 * sp.d;
      q.P0 = 1600;
      q.V = 1;
      q.gz = -7.5;
      q.max_overlap = 0.3;
      q.plate_vmax = 0.25;
      q.intruder_mode = IntruderMode::trap;
      q.trap_z0 = 0.5 * sp.particles / sp.width_d * sp.d;
      // as the experiment driver does: V ramped up over 0.05 strain (set before each step
      // while the ramp lasts), here by step() while it does and run() in between, the
      // stop test saying when the next step needs the ramp again
      const double Vt = q.V;
      auto ramp_time = [Vt](double gap) { return 0.05 * gap / Vt; };
      for (int threads : {1, 2}) {
        std::vector<StepRecord> got, want;
        std::string ck[2];
        long ramp_steps = 0, calls = 0;
        for (int by_run : {1, 0}) {
          System t(q, Q, threads);
          auto set_v = [&] {
            const double tr = ramp_time(t.gap());
            const bool ramp = t.time() < tr;
            t.mutable_params().V = ramp ? Vt * std::max(1e-3, t.time() / tr) : Vt;
            return ramp;
          };
          auto push = [&](std::vector<StepRecord>& v) {
            const int c = t.intruder();
            v.push_back({t.time(), t.strain(), t.gap(), t.top_fx(), t.top_fz(), t.bottom_fx(), t.bottom_fz(),
                         t.particles().z[c], t.particles().vz[c], t.intruder_contact_fx(), t.intruder_contact_fz()});
          };
          if (by_run) {
            while (t.steps() < nck) {
              if (set_v()) {
                t.step();
                push(got);
                ++ramp_steps;
                continue;
              }
              const double t0 = t.time();
              t.run(std::min(nck - t.steps(), 500L),
                    [t0, ramp_time](const System::StepInfo& i) { return i.time - t0 > 1e-4 || i.time < ramp_time(i.gap); },
                    &got);
              ++calls;
            }
          } else {
            for (long k = 0; k < nck; ++k) {
              set_v();
              t.step();
              push(want);
            }
          }
          ck[by_run] = state_checksum(t);
        }
        const bool same = got.size() == want.size() &&
                          std::memcmp(got.data(), want.data(), got.size() * sizeof(StepRecord)) == 0;
        long touching = 0;
        for (const StepRecord& r : got) touching += r.intruder_fz != 0;
        std::printf("check intruder cell, V ramp, threads=%d: %ld ramp steps + %ld run() calls: records %s (%zu, %ld "
                    "with intruder contacts), state_checksum %s %s\n",
                    threads, ramp_steps, calls, same ? "identical" : "DIFFER", got.size(), touching, ck[1].c_str(),
                    ck[1] == ck[0] ? "identical" : "DIFFERS");
      }
      // blow-ups leave the parallel region and throw the serial message
      for (int kind : {0, 1})
        for (int threads : {1, 2}) {
          SystemParams b = q;
          if (kind == 1) b.max_overlap = 1e-4;
          Particles R = Q;
          if (kind == 0) R.vz[R.size() / 2] = 1e5;  // leaves the cell in one step
          System t(b, R, threads);
          try {
            t.run(nck);
            std::printf("check blow-up %d threads=%d: NOT THROWN\n", kind, threads);
          } catch (const BlowUp& e) {
            std::printf("check blow-up %d threads=%d: %s\n", kind, threads, e.what());
          }
        }
    }
    return 0;
  }
  // best of `repeats` (the machine is shared: the fastest repeat is the least disturbed),
  // alternating 1 and 2 threads so both see the same background load
  const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
  double best[3] = {1e300, 1e300, 1e300};
  double rebuild_every = 0;
  for (int rep = 0; rep < repeats; ++rep)
    for (int threads : {1, 2}) {
      // DEM_BENCH_ONLY=N: time only N threads (profiling)
      if (const char* only = std::getenv("DEM_BENCH_ONLY"); only && std::atoi(only) != threads) continue;
      System t;
      {
        std::istringstream in(state.str(), std::ios::binary);
        t = System(p, s.particles(), 1);
        t.load(in);
        t.mutable_params().sort_every = p.sort_every;
        t.set_threads(threads);
      }
      t.run(200);  // warm-up
      const long rb0 = t.rebuilds();
      const auto a = std::chrono::steady_clock::now();
      t.run(steps);
      rebuild_every = static_cast<double>(steps) / static_cast<double>(std::max(1L, t.rebuilds() - rb0));
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
      best[threads] = std::min(best[threads], el);
    }
  for (int threads : {1, 2})
    if (best[threads] < 1e300)
      std::printf("segflux threads=%d steps=%ld wall_s=%.3f particle_steps_per_s=%.4g\n", threads, steps,
                  best[threads], static_cast<double>(steps) * static_cast<double>(n) / best[threads]);
  std::printf("neighbour list rebuilt every %.1f steps\n", rebuild_every);
  return 0;
}
