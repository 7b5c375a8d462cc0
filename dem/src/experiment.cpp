// Experiment driver: TOML → configuration → phases (compaction, shear to
// steady state, measurement) → run.h5 + summary.toml. See experiment.hpp.
#include "segflux/dem/experiment.hpp"

#include <omp.h>

#include <H5Cpp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "segflux/common/config.hpp"
#include "segflux/common/h5.hpp"
#include "segflux/common/output.hpp"
#include "segflux/dem/profiles.hpp"
#include "segflux/dem/stats.hpp"
#include "segflux/laws/segregation.hpp"

namespace segflux::dem {

// ---------------------------------------------------------------- config ---
namespace {
ExperimentConfig from_document(const common::Document& doc) {
  ExperimentConfig c;
  const common::Section root = doc.root();
  c.kind_name = root.choice("experiment", {"rheology", "segregation", "drag", "diffusion"});
  c.kind = c.kind_name == "rheology"      ? ExperimentKind::rheology
           : c.kind_name == "segregation" ? ExperimentKind::segregation
           : c.kind_name == "drag"        ? ExperimentKind::drag
                                          : ExperimentKind::diffusion;
  c.seed = static_cast<unsigned long long>(root.integer("seed", 1));
  if (root.integer("seed", 1) < 0) root.fail("seed", "must be >= 0");
  if (auto m = root.optional_table("material")) {
    c.cell.d = m->positive("d", c.cell.d);
    c.cell.polydispersity = m->non_negative("polydispersity", c.cell.polydispersity);
    if (c.cell.polydispersity >= 0.5) m->fail("polydispersity", "must be < 0.5");
    c.cell.rho = m->positive("rho", c.cell.rho);
  }
  if (auto k = root.optional_table("contact")) {
    c.contact.kn = k->positive("kn", c.contact.kn);
    c.contact.kt = k->non_negative("kt", c.contact.kt);
    c.contact.gamma_n = k->non_negative("gamma_n", c.contact.gamma_n);
    c.contact.gamma_t = k->non_negative("gamma_t", c.contact.gamma_t);
    c.contact.mu_g = k->non_negative("mu_g", c.contact.mu_g);
  }
  if (auto s = root.optional_table("cell")) {
    c.cell.width_d = s->positive("width_d", c.cell.width_d);
    if (c.cell.width_d < 6) s->fail("width_d", "must be >= 6 (three neighbour cells)");
    c.cell.particles = s->integer("particles", c.cell.particles);
    if (c.cell.particles < 10) s->fail("particles", "must be >= 10");
    c.cell.roughness = s->non_negative("roughness", c.cell.roughness);
    if (c.cell.roughness > 2) s->fail("roughness", "must be <= 2 (in units of d)");
    c.P0 = s->positive("P0", c.P0);
    c.V = s->non_negative("V", c.V);
    const auto g = s->numbers("gravity", 2, {0.0, 0.0});
    c.gx = g[0];
    c.gz = g[1];
  }
  if (auto n = root.optional_table("numerics")) {
    c.dt_fraction = n->positive("dt_fraction", c.dt_fraction);
    if (c.dt_fraction > 0.2) n->fail("dt_fraction", "must be <= 0.2 of the collision time");
    c.skin_d = n->positive("skin_d", c.skin_d);
    c.max_overlap = n->positive("max_overlap", c.max_overlap);
    c.sort_every = static_cast<int>(n->integer("sort_every", c.sort_every));
    if (c.sort_every < 0) n->fail("sort_every", "must be >= 0 (0: never reorder the disks)");
    c.compact_max_steps = n->integer("compact_max_steps", c.compact_max_steps);
    c.compact_plate_vmax = n->positive("compact_plate_vmax", c.compact_plate_vmax);
    if (c.compact_max_steps < 1) n->fail("compact_max_steps", "must be >= 1");
  }
  // intruder: required for segregation and drag, optional for rheology/diffusion
  const bool needs = c.kind == ExperimentKind::segregation || c.kind == ExperimentKind::drag;
  auto in = root.optional_table("intruder");
  if (needs || in) {
    c.cell.dc_d = 4.0;
    if (in) {
      c.cell.dc_d = in->positive("diameter_d", 4.0);
      if (c.cell.dc_d >= c.cell.width_d / 2) in->fail("diameter_d", "must be below half the cell width");
      // a fraction of the gap; a soft trap may need its centre outside the cell (−1..2)
      // so that the intruder's equilibrium k(z̄ − z0) = F_seg − weight lies inside it
      c.z0_frac = in->number("z0", c.z0_frac);
      if (c.z0_frac < -1 || c.z0_frac > 2) in->fail("z0", "must be in [-1, 2] (a fraction of the gap)");
    }
    if (c.kind == ExperimentKind::drag) {
      c.intruder_mode = IntruderMode::force;
      if (!in) root.fail("intruder", "the drag experiment needs [intruder] with force = ... (N)");
      c.pull_force = in->number("force");
      if (c.pull_force == 0) in->fail("force", "must be non-zero");
      c.drag_stop_frac = in->positive("stop", c.pull_force > 0 ? 0.8 : 0.2);
      if (c.drag_stop_frac >= 1) in->fail("stop", "must be in (0, 1)");
      c.trap_k = in->positive("k", c.trap_k);  // holds it at z0 until the measurement starts
    } else {
      const std::string mode = in ? in->choice("mode", {"trap", "free"}, "trap") : "trap";
      c.intruder_mode = mode == "trap" ? IntruderMode::trap : IntruderMode::free;
      if (in && c.intruder_mode == IntruderMode::trap) {
        c.trap_k = in->positive("k", c.trap_k);
        // a soft trap relaxes over ≈ C_d μ P / k strains (hundreds at k/k_n = 1e-5): starting
        // the intruder near its expected equilibrium height saves most of that transient
        if (in->has("start")) {
          c.start_frac = in->number("start");
          if (!(c.start_frac > 0.05 && c.start_frac < 0.95)) in->fail("start", "must be in (0.05, 0.95) (a fraction of the gap)");
          c.cell.intruder_height = c.start_frac;
        }
        // a soft trap's intruder settles where its own (wandering) force puts it, by
        // ΔF/k: ±0.2 h for ±0.1 N at k/k_n = 1e-5 in the 40 d cell. The clamp holds its
        // mean height; its time must exceed the trap's relaxation (≥ 2 C_d μ P / k
        // strains: an integral controller on a first-order lag, damping ½√(hold_strain/τ))
        if (in->has("hold")) {
          c.hold_frac = in->number("hold");
          if (!(c.hold_frac > 0.05 && c.hold_frac < 0.95)) in->fail("hold", "must be in (0.05, 0.95) (a fraction of the gap)");
          if (!in->has("hold_strain"))
            in->fail("hold", "needs hold_strain, the clamp's time in strains (≥ 2 C_d μ P / k, the trap's relaxation)");
          c.hold_strain = in->positive("hold_strain");
        }
      }
    }
  }
  if (auto r = root.optional_table("run")) {
    c.steady_window = r->positive("steady_window", c.steady_window);
    c.ramp_strain = r->non_negative("ramp_strain", c.ramp_strain);
    c.steady_min = r->non_negative("steady_min", c.steady_min);
    c.steady_max = r->positive("steady_max", c.steady_max);
    if (c.steady_max < c.steady_min) r->fail("steady_max", "must be >= steady_min");
    c.steady_tol_gap_d = r->positive("steady_tol_gap_d", c.steady_tol_gap_d);
    c.steady_tol_tau = r->positive("steady_tol_tau", c.steady_tol_tau);
    c.measure_strain = r->positive("measure_strain", c.measure_strain);
    c.sample_strain = r->positive("sample_strain", c.sample_strain);
    if (c.sample_strain * 4 > c.measure_strain) r->fail("sample_strain", "must be below measure_strain / 4");
  }
  if (auto m = root.optional_table("measure")) {
    c.bin_width_d = m->positive("bin_width_d", c.bin_width_d);
    c.fit_half_width_d = m->positive("fit_half_width_d", c.fit_half_width_d);
    c.wall_skip_d = m->non_negative("wall_skip_d", c.wall_skip_d);
    c.exclusion_margin_d = m->non_negative("exclusion_margin_d", c.exclusion_margin_d);
    c.msd_lag1 = m->positive("msd_lag1", c.msd_lag1);
    c.msd_lag2 = m->positive("msd_lag2", c.msd_lag2);
    if (c.msd_lag2 <= c.msd_lag1) m->fail("msd_lag2", "must be > msd_lag1");
  }
  if (c.V == 0 && c.kind != ExperimentKind::rheology) root.fail("cell", "V = 0: the experiment needs a shear flow");
  if (c.V == 0) root.fail("cell", "V = 0: no shear, the run would never reach its strain");
  if (c.kind == ExperimentKind::diffusion && c.msd_lag2 * 2 > c.measure_strain)
    root.fail("run", "measure_strain must be at least twice measure.msd_lag2");
  doc.finish();
  return c;
}

toml::table config_table(const ExperimentConfig& c, int threads) {
  toml::table t;
  t.insert("experiment", c.kind_name);
  t.insert("seed", static_cast<int64_t>(c.seed));
  t.insert("threads", static_cast<int64_t>(threads));
  t.insert("material", toml::table{{"d", c.cell.d}, {"polydispersity", c.cell.polydispersity}, {"rho", c.cell.rho}});
  t.insert("contact", toml::table{{"kn", c.contact.kn}, {"kt", c.contact.kt}, {"gamma_n", c.contact.gamma_n},
                                  {"gamma_t", c.contact.gamma_t}, {"mu_g", c.contact.mu_g}});
  t.insert("cell", toml::table{{"width_d", c.cell.width_d}, {"particles", static_cast<int64_t>(c.cell.particles)},
                               {"roughness", c.cell.roughness}, {"P0", c.P0}, {"V", c.V},
                               {"gravity", toml::array{c.gx, c.gz}}});
  t.insert("numerics", toml::table{{"dt_fraction", c.dt_fraction}, {"skin_d", c.skin_d},
                                   {"max_overlap", c.max_overlap}, {"sort_every", static_cast<int64_t>(c.sort_every)},
                                   {"compact_max_steps", static_cast<int64_t>(c.compact_max_steps)},
                                   {"compact_plate_vmax", c.compact_plate_vmax}});
  if (c.cell.dc_d > 0) {
    const char* mode = c.intruder_mode == IntruderMode::trap    ? "trap"
                       : c.intruder_mode == IntruderMode::force ? "force"
                                                                : "free";
    toml::table in{{"diameter_d", c.cell.dc_d}, {"mode", mode}, {"k", c.trap_k},
                   {"z0", c.z0_frac}, {"force", c.pull_force}, {"stop", c.drag_stop_frac}};
    if (std::isfinite(c.start_frac)) in.insert("start", c.start_frac);
    if (std::isfinite(c.hold_frac)) in.insert("hold", c.hold_frac), in.insert("hold_strain", c.hold_strain);
    t.insert("intruder", std::move(in));
  }
  t.insert("run", toml::table{{"steady_window", c.steady_window}, {"ramp_strain", c.ramp_strain}, {"steady_min", c.steady_min},
                              {"steady_max", c.steady_max}, {"steady_tol_gap_d", c.steady_tol_gap_d},
                              {"steady_tol_tau", c.steady_tol_tau}, {"measure_strain", c.measure_strain},
                              {"sample_strain", c.sample_strain}});
  t.insert("measure", toml::table{{"bin_width_d", c.bin_width_d}, {"fit_half_width_d", c.fit_half_width_d},
                                  {"wall_skip_d", c.wall_skip_d}, {"exclusion_margin_d", c.exclusion_margin_d},
                                  {"msd_lag1", c.msd_lag1}, {"msd_lag2", c.msd_lag2}});
  return t;
}
}  // namespace

ExperimentConfig load_experiment(const std::string& path) { return from_document(common::Document::load(path)); }
ExperimentConfig parse_experiment(const std::string& text, const std::string& name) {
  return from_document(common::Document::parse(text, name));
}

std::string state_checksum(const System& s) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::vector<double>& v) {
    for (double x : v) {
      std::uint64_t b;
      std::memcpy(&b, &x, sizeof b);
      for (int k = 0; k < 8; ++k) {
        h ^= (b >> (8 * k)) & 0xffu;
        h *= 1099511628211ull;
      }
    }
  };
  // in identity order, so that the storage order (SystemParams::sort_every) does not count
  const Particles& P = s.particles();
  auto by_id = [&](const std::vector<double>& v) {
    std::vector<double> o(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) o[static_cast<std::size_t>(P.id[i])] = v[i];
    return o;
  };
  mix(by_id(P.x)), mix(by_id(P.z)), mix(by_id(P.vx)), mix(by_id(P.vz)), mix(by_id(P.w));
  mix({s.plate_z(), s.plate_vz(), s.time()});
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// ---------------------------------------------------------------- driver ---
namespace {
enum Phase : int { kCompact = 0, kSteady = 1, kMeasure = 2, kDone = 3 };

template <class T>
void wr(std::ostream& o, const T& v) { o.write(reinterpret_cast<const char*>(&v), sizeof(T)); }
template <class T>
void wr(std::ostream& o, const std::vector<T>& v) {
  wr(o, static_cast<std::uint64_t>(v.size()));
  if (!v.empty()) o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
void wr(std::ostream& o, const std::string& s) {
  wr(o, static_cast<std::uint64_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}
template <class T>
void rd(std::istream& in, T& v) {
  in.read(reinterpret_cast<char*>(&v), sizeof(T));
  if (!in) throw std::runtime_error("dem checkpoint: truncated");
}
template <class T>
void rd(std::istream& in, std::vector<T>& v) {
  std::uint64_t n;
  rd(in, n);
  if (n > (1ull << 34)) throw std::runtime_error("dem checkpoint: corrupt length");
  v.resize(n);
  if (n) in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  if (!in) throw std::runtime_error("dem checkpoint: truncated");
}
void rd(std::istream& in, std::string& s) {
  std::uint64_t n;
  rd(in, n);
  if (n > (1ull << 30)) throw std::runtime_error("dem checkpoint: corrupt length");
  s.resize(n);
  in.read(s.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error("dem checkpoint: truncated");
}

struct Accum {  // per-step sums over one sampling interval
  long n = 0;
  double gap = 0, tau_top = 0, P_top = 0, tau_bot = 0, P_bot = 0, iz = 0, ifz = 0, ifx = 0, ivz = 0, bulk_vz = 0;
};

struct Driver {
  ExperimentConfig c;
  std::string source;
  RunOptions opt;
  System sys;
  std::mt19937_64 rng;
  double d = 0, Lx = 0, m_c = 0, rc = 0;
  int phase = kCompact;
  // compaction
  long compact_steps = 0;
  double compact_last_gap = 0;
  // steady
  double win_start = 0, shear_start_time = 0;
  Accum win;
  std::vector<double> win_gap, win_tau, win_end, win_imb, win_iz;
  double bulk_mass = 0;
  double steady_strain = -1;
  bool steady = false;
  double z0 = 0;
  double hold_shift = 0;  // the clamp's displacement of the trap centre [m]
  // The clamp's move of the trap centre over dstrain, from the intruder's mean height z
  // in a gap g: dz0 = dstrain (hold·g − (z − bottom)) / hold_strain; 0 without the clamp.
  double hold_step(double dstrain, double g, double z) const {
    if (!std::isfinite(c.hold_frac) || sys.intruder() < 0) return 0;
    return dstrain / c.hold_strain * (sys.bottom_surface() + c.hold_frac * g - z);
  }
  // measurement
  double meas_start = 0, meas_start_time = 0;
  long meas_start_step = 0;
  long samples = 0;
  Accum acc;
  std::vector<double> s_t, s_strain, s_gap, s_tau_top, s_P_top, s_tau_bot, s_P_bot, s_iz, s_ifz, s_ifx, s_ivz, s_bvz;
  std::vector<double> s_z0;  // the trap centre during each sample
  std::vector<int> bulk_ids;
  std::vector<double> zsnap;  // samples × bulk_ids.size()
  double prof_lo = 0, prof_hi = 0;
  double next_ckpt = 0;
  double wall_s = 0;           // accumulated over resumed sessions
  long steps_this_session = 0;
  std::unique_ptr<SlabAverager> prof;

  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);
  void setup();
  void loop();
  // System::run up to stop_here (or a due checkpoint), the steps' sums added to a
  long run_until(Accum& a, const System::StopFn& stop_here);
  std::vector<StepRecord> records;
  RunResult finish();
  void write_outputs(const RunResult& r);
};

void Driver::setup() {
  d = c.cell.d;
  Lx = c.cell.width_d * d;
  rng.seed(c.seed);
  Particles P = build_cell(c.cell, rng);
  SystemParams p;
  p.contact = c.contact;
  p.Lx = Lx;
  p.gx = c.gx;
  p.gz = c.gz;
  p.V = 0;  // compaction first
  p.P0 = c.P0;
  p.dt = c.dt_fraction * collision_time(c.contact, lightest_pair_meff(c.cell));
  p.skin = c.skin_d * d;
  p.max_overlap = c.max_overlap;
  p.sort_every = c.sort_every;
  p.intruder_mode = c.cell.dc_d > 0 ? IntruderMode::free : IntruderMode::none;
  p.trap_k = c.trap_k;
  // Compaction: the plate would otherwise fall freely onto the loose packing and
  // hit it at metres per second (overlaps of ~10 % d); its speed is capped
  // (numerics.compact_plate_vmax, 0.25 m/s by default) during compaction only.
  p.plate_vmax = c.compact_plate_vmax;
  sys = System(p, std::move(P), opt.threads);
  rc = 0.5 * c.cell.dc_d * d;
  m_c = c.cell.rho * std::numbers::pi * rc * rc;
  compact_last_gap = sys.gap();
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    if (sys.particles().kind[i] == Kind::bulk) bulk_ids.push_back(sys.particles().id[i]);
  for (std::size_t i = 0; i < sys.particles().size(); ++i)
    if (sys.particles().kind[i] == Kind::bulk || sys.particles().kind[i] == Kind::intruder)
      bulk_mass += sys.particles().m[i];
}

void Driver::save(const std::filesystem::path& path) const {
  std::ostringstream o(std::ios::binary);
  o.write("SFDEMCK3", 8);
  wr(o, source);
  wr(o, opt.threads);
  std::ostringstream rs;
  rs << rng;
  wr(o, rs.str());
  wr(o, phase); wr(o, compact_steps); wr(o, compact_last_gap);
  wr(o, win_start); wr(o, shear_start_time); wr(o, win); wr(o, win_gap); wr(o, win_tau); wr(o, win_end); wr(o, win_imb); wr(o, win_iz); wr(o, bulk_mass);
  wr(o, steady_strain); wr(o, steady); wr(o, z0); wr(o, hold_shift);
  wr(o, meas_start); wr(o, meas_start_time); wr(o, meas_start_step); wr(o, samples); wr(o, acc);
  for (auto* v : {&s_t, &s_strain, &s_gap, &s_tau_top, &s_P_top, &s_tau_bot, &s_P_bot, &s_iz, &s_ifz, &s_ifx,
                  &s_ivz, &s_bvz, &s_z0})
    wr(o, *v);
  wr(o, bulk_ids); wr(o, zsnap); wr(o, prof_lo); wr(o, prof_hi); wr(o, next_ckpt); wr(o, wall_s);
  wr(o, static_cast<bool>(prof));
  if (prof) prof->save(o);
  sys.save(o);
  std::ofstream f;
  const std::filesystem::path tmp = path.string() + ".tmp";
  f.open(tmp, std::ios::binary);
  const std::string s = o.str();
  f.write(s.data(), static_cast<std::streamsize>(s.size()));
  f.close();
  if (!f) throw std::runtime_error("dem: cannot write checkpoint " + tmp.string());
  std::filesystem::rename(tmp, path);
}

void Driver::load(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("dem: --resume: no checkpoint at " + path.string());
  char magic[8];
  in.read(magic, 8);
  if (!in || std::string(magic, 8) != "SFDEMCK3") throw std::runtime_error("dem: " + path.string() + " is not a segflux DEM checkpoint");
  std::string src;
  rd(in, src);
  if (src != source)
    throw std::runtime_error("dem: checkpoint " + path.string() +
                             " was written for a different experiment file (its text differs); refusing to resume");
  int threads;
  rd(in, threads);
  if (threads != opt.threads && opt.progress)
    std::fprintf(stderr, "segflux dem: warning: checkpoint written with %d threads, resuming with %d: the trajectory "
                 "will differ in round-off from an uninterrupted run\n", threads, opt.threads);
  std::string rs;
  rd(in, rs);
  std::istringstream(rs) >> rng;
  rd(in, phase); rd(in, compact_steps); rd(in, compact_last_gap);
  rd(in, win_start); rd(in, shear_start_time); rd(in, win); rd(in, win_gap); rd(in, win_tau); rd(in, win_end); rd(in, win_imb); rd(in, win_iz); rd(in, bulk_mass);
  rd(in, steady_strain); rd(in, steady); rd(in, z0); rd(in, hold_shift);
  rd(in, meas_start); rd(in, meas_start_time); rd(in, meas_start_step); rd(in, samples); rd(in, acc);
  for (auto* v : {&s_t, &s_strain, &s_gap, &s_tau_top, &s_P_top, &s_tau_bot, &s_P_bot, &s_iz, &s_ifz, &s_ifx,
                  &s_ivz, &s_bvz, &s_z0})
    rd(in, *v);
  rd(in, bulk_ids); rd(in, zsnap); rd(in, prof_lo); rd(in, prof_hi); rd(in, next_ckpt); rd(in, wall_s);
  bool have_prof = false;
  rd(in, have_prof);
  if (have_prof) {
    const double dd = c.cell.d;
    prof = std::make_unique<SlabAverager>(prof_lo, prof_hi, c.bin_width_d * dd, c.cell.width_d * dd, dd, c.cell.rho);
    prof->load(in);
  }
  sys.load(in);
  sys.set_threads(opt.threads);
  d = c.cell.d;
  Lx = c.cell.width_d * d;
  rc = 0.5 * c.cell.dc_d * d;
  m_c = c.cell.rho * std::numbers::pi * rc * rc;
}

// The sums of one step, from its record of System::run (the values of the accessors after it).
void accumulate(Accum& a, const StepRecord& r, bool intruder, double Lx) {
  ++a.n;
  a.gap += r.gap;
  a.tau_top += -r.top_fx / Lx;
  a.P_top += r.top_fz / Lx;
  a.tau_bot += r.bottom_fx / Lx;
  a.P_bot += -r.bottom_fz / Lx;
  if (intruder) {
    a.iz += r.intruder_z;
    a.ifz += r.intruder_fz;
    a.ifx += r.intruder_fx;
    a.ivz += r.intruder_vz;
  }
}

long Driver::run_until(Accum& a, const System::StopFn& stop_here) {
  // at most kChunk steps in one parallel region; also stop where a checkpoint is due
  constexpr long kChunk = 4096;
  const double ck = opt.checkpoint_every > 0 ? next_ckpt : std::numeric_limits<double>::infinity();
  records.clear();
  const long k = sys.run(kChunk, [&](const System::StepInfo& i) { return stop_here(i) || i.strain >= ck; }, &records);
  steps_this_session += k;
  const bool intruder = sys.intruder() >= 0;
  for (const StepRecord& r : records) accumulate(a, r, intruder, Lx);
  return k;
}

void Driver::loop() {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_print = t0;
  const double wall0 = wall_s;
  const long steps0 = sys.steps();
  const std::filesystem::path ckpt = opt.out_dir / "checkpoint.bin";
  const double total_strain = c.steady_max + c.measure_strain;
  double strain0 = sys.strain(), shear_el0 = 0;
  bool shear_seen = phase != kCompact;
  auto progress = [&](bool force) {
    const auto now = clock::now();
    if (!shear_seen && phase != kCompact) {  // the shear just started: time the strain from here
      shear_seen = true;
      strain0 = sys.strain();
      shear_el0 = std::chrono::duration<double>(now - t0).count();
    }
    if (!opt.progress || (!force && now - last_print < std::chrono::seconds(2))) return;
    last_print = now;
    const double el = std::chrono::duration<double>(now - t0).count();
    const double ps = el > 0 ? static_cast<double>(sys.steps() - steps0) * static_cast<double>(sys.particles().size()) / el : 0;
    const char* names[] = {"compaction", "shear to steady state", "measurement", "done"};
    double planned = phase == kMeasure ? meas_start + c.measure_strain
                     : steady            ? sys.strain() + c.measure_strain
                                         : total_strain;
    // strain per wall second: measured since shearing started in this session, else
    // predicted from V/h and the step rate (compaction has no strain)
    const double sheared = sys.strain() - strain0;
    const double step_rate = el > 0 ? static_cast<double>(sys.steps() - steps0) / el : 0;
    const double strain_rate_wall = sheared > 0 && el > shear_el0
                                        ? sheared / (el - shear_el0)
                                        : c.V / std::max(sys.gap(), 1e-12) * sys.params().dt * step_rate;
    const double eta = strain_rate_wall > 0 ? (planned - sys.strain()) / strain_rate_wall : 0;
    std::fprintf(stderr, "segflux dem: %-22s step %ld  strain %.3f / %.3f  %.3g particle-steps/s  ETA %.0f s\n",
                 names[phase], sys.steps(), sys.strain(), planned, ps, std::max(eta, 0.0));
  };
  auto maybe_checkpoint = [&]() -> bool {
    if (opt.checkpoint_every > 0 && sys.strain() >= next_ckpt && phase != kCompact) {
      next_ckpt = sys.strain() + opt.checkpoint_every;
      wall_s = wall0 + std::chrono::duration<double>(clock::now() - t0).count();
      save(ckpt);
      if (opt.stop_after_steps > 0 && sys.steps() >= opt.stop_after_steps) return true;
    }
    return false;
  };
  try {
    while (phase != kDone) {
      if (phase == kCompact) {
        // compaction under P0 with V = 0; done when the gap stops moving
        const long chunk = 500;
        if (c.cell.dc_d > 0 && c.intruder_mode != IntruderMode::free) {
          // hold the intruder near its final trap height while the packing settles: by the
          // trap at z0, or at `start` with the trap centre raised by the weight's sag
          sys.mutable_params().intruder_mode = IntruderMode::trap;
          sys.mutable_params().trap_z0 =
              std::isfinite(c.start_frac)
                  ? sys.bottom_surface() + c.start_frac * sys.gap() -
                        laws::intruder_weight_z(c.cell.rho, 2 * rc, c.gz) / c.trap_k
                  : sys.bottom_surface() + c.z0_frac * sys.gap();
        }
        sys.run(chunk);
        steps_this_session += chunk;
        compact_steps += chunk;
        const double g = sys.gap();
        const bool settled = std::fabs(g - compact_last_gap) < 1e-3 * d && std::fabs(sys.plate_vz()) * 1e-3 < 1e-3 * d * 10;
        compact_last_gap = g;
        progress(false);
        if (settled || compact_steps >= c.compact_max_steps) {
          if (!settled && opt.progress)
            std::fprintf(stderr, "segflux dem: warning: compaction not settled after %ld steps; shearing anyway\n",
                         compact_steps);
          SystemParams& p = sys.mutable_params();
          p.V = 0;
          p.plate_vmax = 0;
          shear_start_time = sys.time();
          z0 = sys.bottom_surface() + c.z0_frac * sys.gap();
          if (c.cell.dc_d > 0) {
            p.intruder_mode = c.intruder_mode == IntruderMode::force ? IntruderMode::trap : c.intruder_mode;
            p.trap_z0 = z0;
          }
          sys.refresh_forces();
          phase = kSteady;
          win_start = sys.strain();
          next_ckpt = sys.strain() + opt.checkpoint_every;
        }
        continue;
      }
      if (phase == kSteady) {
        // start the plate smoothly: V ramps up linearly over the first
        // ramp_strain (an impulsive start slams the top layer into the plate)
        const double t_ramp = c.ramp_strain * sys.gap() / c.V;
        if (sys.time() - shear_start_time < t_ramp) {
          sys.mutable_params().V = c.V * std::max(1e-3, (sys.time() - shear_start_time) / t_ramp);
          run_until(win, [](const System::StepInfo&) { return true; });  // one step: V changes every step
        } else {
          // whole steps in one region, up to the window's end (or where the ramp's
          // condition holds again, which needs the step-by-step path above)
          sys.mutable_params().V = c.V;
          const double w0 = win_start, win_len = c.steady_window, ramp = c.ramp_strain, V = c.V, t0s = shear_start_time;
          run_until(win, [=](const System::StepInfo& i) {
            return i.strain - w0 >= win_len || i.time - t0s < ramp * i.gap / V;
          });
        }
        if (sys.strain() - win_start >= c.steady_window) {
          win_gap.push_back(win.gap / win.n);
          win_tau.push_back(win.tau_top / win.n);
          // momentum balance of the grains along x: τ_top − τ_bottom + M g_x / L = 0 when steady
          win_imb.push_back((win.tau_top - win.tau_bot) / win.n + bulk_mass * c.gx / Lx);
          win_iz.push_back(sys.intruder() >= 0 ? win.iz / win.n : 0.0);
          // the trap centre is a fraction of the *sheared* gap: follow the dilation; the
          // clamp moves it by its integral of the height error
          hold_shift += hold_step(c.steady_window, win_gap.back(), win_iz.back());
          z0 = sys.bottom_surface() + c.z0_frac * win_gap.back() + hold_shift;
          if (c.cell.dc_d > 0) sys.mutable_params().trap_z0 = z0;
          win_end.push_back(sys.strain());
          win = Accum{};
          win_start = sys.strain();
          const std::size_t nw = win_gap.size();
          if (sys.strain() >= c.steady_min && nw >= 4) {
            std::vector<double> x(win_end.end() - 4, win_end.end()), yg(win_gap.end() - 4, win_gap.end()),
                yt(win_tau.end() - 4, win_tau.end());
            std::vector<double> yi(win_iz.end() - 4, win_iz.end());
            const LinearFit fg = weighted_linear_fit(x, yg, {});
            const LinearFit ft = weighted_linear_fit(x, yt, {});
            const LinearFit fi = weighted_linear_fit(x, yi, {});
            double imb = 0;
            for (std::size_t k = nw - 4; k < nw; ++k) imb += win_imb[k] / 4;
            const double span = x.back() - x.front();
            double tmean = 0;
            for (double v : yt) tmean += v / 4;
            const bool gap_ok = std::fabs(fg.slope * span) < c.steady_tol_gap_d * d ||
                                std::fabs(fg.slope) < 2 * fg.slope_err;
            const bool tau_ok = std::fabs(ft.slope * span) < c.steady_tol_tau * std::fabs(tmean) ||
                                std::fabs(ft.slope) < 2 * ft.slope_err;
            // the intruder has stopped drifting (it relaxes slowly where the flow creeps)
            const bool iz_ok = sys.intruder() < 0 || std::fabs(fi.slope * span) < c.steady_tol_gap_d * d ||
                               std::fabs(fi.slope) < 2 * fi.slope_err;
            // The x-momentum balance of the grains must close to 2·steady_tol_tau of the larger
            // wall stress. No escape through the windows' scatter (imb_se): at high I the walls
            // disagree by 20 % for ≈ 200 strains while the velocity profile spins up, and the
            // scatter of 1-strain windows hid it (μ_wall ≠ μ_bulk in 40 d cells at I ≈ 0.17).
            // Noisy cells may then reach steady_max: they are measured anyway, with a warning.
            const double tbot = tmean + bulk_mass * c.gx / Lx - imb;
            const bool balance_ok = std::fabs(imb) < 2 * c.steady_tol_tau * std::max(std::fabs(tmean), std::fabs(tbot));
            if (gap_ok && tau_ok && iz_ok && balance_ok) {
              steady = true;
              steady_strain = sys.strain();
            }
          }
          if (steady || sys.strain() >= c.steady_max) {
            if (!steady && opt.progress)
              std::fprintf(stderr, "segflux dem: warning: not steady after strain %.2f (steady_max); measuring anyway\n",
                           sys.strain());
            phase = kMeasure;
            meas_start = sys.strain();
            meas_start_time = sys.time();
            meas_start_step = sys.steps();
            prof_lo = sys.bottom_surface();
            const double bw = c.bin_width_d * d;
            const double nb = std::floor(sys.gap() / bw);
            prof_hi = prof_lo + nb * bw;
            prof = std::make_unique<SlabAverager>(prof_lo, prof_hi, bw, Lx, d, c.cell.rho);
            sys.reset_max_overlap();  // report the measurement's largest overlap
            if (c.kind == ExperimentKind::drag) {
              sys.mutable_params().intruder_mode = IntruderMode::force;
              sys.mutable_params().pull_fz = c.pull_force;
              sys.refresh_forces();
            }
          }
        }
        progress(false);
        if (maybe_checkpoint()) return;
        continue;
      }
      // measurement: whole steps in one region up to the next sample
      {
        const double m0 = meas_start, thr = static_cast<double>(samples + 1) * c.sample_strain;
        run_until(acc, [=](const System::StepInfo& i) { return i.strain - m0 >= thr; });
      }
      const double into = sys.strain() - meas_start;
      if (into >= static_cast<double>(samples + 1) * c.sample_strain) {
        const double n = static_cast<double>(acc.n);
        s_t.push_back(sys.time());
        s_strain.push_back(sys.strain());
        s_gap.push_back(acc.gap / n);
        s_tau_top.push_back(acc.tau_top / n);
        s_P_top.push_back(acc.P_top / n);
        s_tau_bot.push_back(acc.tau_bot / n);
        s_P_bot.push_back(acc.P_bot / n);
        s_iz.push_back(acc.iz / n);
        s_z0.push_back(z0);
        if (const double dz0 = hold_step(c.sample_strain, s_gap.back(), s_iz.back()); dz0 != 0) {
          hold_shift += dz0;
          z0 += dz0;
          sys.mutable_params().trap_z0 = z0;
        }
        s_ifz.push_back(acc.ifz / n);
        s_ifx.push_back(acc.ifx / n);
        s_ivz.push_back(acc.ivz / n);
        double bvz = 0;
        for (int id : bulk_ids) bvz += sys.particles().vz[sys.index_of(id)];
        s_bvz.push_back(bvz / static_cast<double>(bulk_ids.size()));
        acc = Accum{};
        ++samples;
        // profile snapshot
        const Particles& P = sys.particles();
        const auto cs = sys.contacts();
        std::vector<int> ci(cs.size()), cj(cs.size());
        std::vector<double> cfx(cs.size()), cfz(cs.size()), cbx(cs.size()), cbz(cs.size());
        for (std::size_t k = 0; k < cs.size(); ++k) {
          ci[k] = cs[k].i, cj[k] = cs[k].j, cfx[k] = cs[k].fx, cfz[k] = cs[k].fz, cbx[k] = cs[k].bx, cbz[k] = cs[k].bz;
        }
        Exclusion ex;
        if (sys.intruder() >= 0 && c.kind == ExperimentKind::segregation) {
          ex.x = P.x[sys.intruder()];
          ex.z = P.z[sys.intruder()];
          ex.radius = rc + c.exclusion_margin_d * d;
        }
        prof->add(ParticleView{P.x, P.z, P.vx, P.vz, P.r, P.m}, ContactView{ci, cj, cfx, cfz, cbx, cbz}, ex);
        if (c.kind == ExperimentKind::diffusion)
          for (int id : bulk_ids) zsnap.push_back(P.z[sys.index_of(id)]);
        bool stop = into >= c.measure_strain;
        if (c.kind == ExperimentKind::drag) {
          const double zi = P.z[sys.intruder()];
          const double frac = (zi - sys.bottom_surface()) / sys.gap();
          if ((c.pull_force > 0 && frac >= c.drag_stop_frac) || (c.pull_force < 0 && frac <= c.drag_stop_frac))
            stop = true;
        }
        if (stop) phase = kDone;
      }
      progress(false);
      if (phase != kDone && maybe_checkpoint()) return;
    }
  } catch (const BlowUp& e) {
    const std::filesystem::path bp = opt.out_dir / "blowup_state.bin";
    try {
      save(bp);
    } catch (...) {
    }
    throw std::runtime_error(std::string(e.what()) + "; state saved to " + bp.string());
  }
  wall_s = wall0 + std::chrono::duration<double>(clock::now() - t0).count();
  progress(true);
}

struct Stat {
  double mean, err;
  bool reliable = false;  ///< both estimators judged the series long enough
  double tau_int = NAN;   ///< in samples
};
// The conservative error of stats.hpp (larger of blocking and Sokal).
Stat stat(const std::vector<double>& v) {
  if (v.size() < 2) return {v.empty() ? NAN : v[0], NAN, false, NAN};
  const MeanError m = conservative_mean(v);
  return {m.mean, m.stderr_, m.reliable, m.tau_int};
}

RunResult Driver::finish() {
  RunResult r;
  auto& V = r.values;
  r.text["experiment"] = c.kind_name;
  r.text["state_checksum"] = state_checksum(sys);
  V["particles"] = static_cast<double>(sys.particles().size());
  V["steps"] = static_cast<double>(sys.steps());
  V["wall_s"] = wall_s;
  V["particle_steps_per_s"] = wall_s > 0 ? static_cast<double>(sys.steps()) * static_cast<double>(sys.particles().size()) / wall_s : 0;
  V["dt"] = sys.params().dt;
  V["strain"] = sys.strain();
  V["measure_strain"] = sys.strain() - meas_start;
  V["steady_strain"] = steady_strain;
  r.flags["steady"] = steady;
  V["samples"] = static_cast<double>(samples);
  V["profile_snapshots"] = prof ? static_cast<double>(prof->snapshots()) : 0;
  V["max_overlap"] = sys.max_overlap_ratio();
  const Stat gap = stat(s_gap), Pt = stat(s_P_top), tt = stat(s_tau_top);
  V["gap"] = gap.mean, V["gap_err"] = gap.err;
  V["P_wall"] = Pt.mean, V["P_wall_err"] = Pt.err;
  V["tau_wall"] = tt.mean, V["tau_wall_err"] = tt.err;
  // μ at the wall as a ratio of means, μ = ⟨|τ|⟩/⟨P⟩ (a sample with the plate briefly out of
  // contact has P = 0, so the mean of ratios is not defined); its error is that of the
  // mean of q_k = |τ_k| − μ P_k divided by ⟨P⟩ (the ratio estimator, correlations kept).
  Stat mw{NAN, NAN};
  if (!s_P_top.empty() && Pt.mean > 0) {
    double tabs = 0;
    for (double t : s_tau_top) tabs += std::fabs(t);
    mw.mean = tabs / static_cast<double>(s_tau_top.size()) / Pt.mean;
    std::vector<double> q(s_P_top.size());
    for (std::size_t k = 0; k < q.size(); ++k) q[k] = std::fabs(s_tau_top[k]) - mw.mean * s_P_top[k];
    const Stat sq = stat(q);
    mw.err = sq.err / Pt.mean;
    mw.reliable = sq.reliable;
  }
  V["mu_wall"] = mw.mean, V["mu_wall_err"] = mw.err;
  r.flags["mu_wall_err_reliable"] = mw.reliable;
  // bulk region of the profile
  const SlabProfile pr = prof->result();
  const double zlo = prof_lo + c.wall_skip_d * d, zhi = prof_hi - c.wall_skip_d * d;
  std::vector<double> bz, bvx, bvxe;
  double phi = 0, phie = 0, mub = 0, mube = 0, Pb = 0, Pbe = 0;
  int nbulk = 0;
  for (std::size_t k = 0; k < pr.z.size(); ++k)
    if (pr.z[k] > zlo && pr.z[k] < zhi) {
      bz.push_back(pr.z[k]);
      bvx.push_back(pr.vx[k]);
      bvxe.push_back(pr.vx_err[k] > 0 ? pr.vx_err[k] : 1e-12);
      phi += pr.phi[k], phie += pr.phi_err[k], mub += pr.mu[k], mube += pr.mu_err[k], Pb += pr.P[k], Pbe += pr.P_err[k];
      ++nbulk;
    }
  double gdot = NAN, gdot_err = NAN;
  if (nbulk >= 3) {
    const LinearFit f = weighted_linear_fit(bz, bvx, bvxe);
    gdot = std::fabs(f.slope);
    gdot_err = f.slope_err;
    // the velocity errors are per-bin block averages; scatter about the line also counts
    const LinearFit fu = weighted_linear_fit(bz, bvx, {});
    gdot_err = std::max(gdot_err, fu.slope_err);
    phi /= nbulk, phie /= nbulk, mub /= nbulk, mube /= nbulk, Pb /= nbulk, Pbe /= nbulk;
  }
  V["gamma_dot"] = gdot, V["gamma_dot_err"] = gdot_err;
  V["gamma_dot_global"] = c.V / gap.mean;
  V["phi"] = phi, V["phi_err"] = phie;  // mean over bulk bins; error: mean bin error (bins fully correlated)
  V["mu_bulk"] = mub, V["mu_bulk_err"] = mube;
  V["P_bulk"] = Pb, V["P_bulk_err"] = Pbe;
  const double Pref = c.kind == ExperimentKind::segregation ? NAN : Pt.mean;
  // rheology/drag/diffusion: μ and P from the top wall (uniform stress at g = 0)
  V["mu"] = mw.mean, V["mu_err"] = mw.err;
  auto inertial = [&](double P, double Perr) {
    const double I = gdot * d / std::sqrt(P / c.cell.rho);
    const double rel = std::hypot(gdot_err / gdot, 0.5 * Perr / P);
    return Stat{I, I * rel};
  };
  const Stat Iw = inertial(Pt.mean, Pt.err);
  V["I"] = Iw.mean, V["I_err"] = Iw.err;
  (void)Pref;

  if (c.kind == ExperimentKind::segregation) {
    // the spring's extension z − z0 sample by sample (z0 moves only under the clamp)
    std::vector<double> ext(s_iz.size());
    for (std::size_t k = 0; k < ext.size(); ++k) ext[k] = s_iz[k] - s_z0[k];
    const Stat zm = stat(s_iz), xm = stat(ext), fc = stat(s_ifz);
    const double gz = c.gz;
    V["z0"] = z0;
    if (std::isfinite(c.hold_frac)) V["hold_shift"] = hold_shift;
    V["z_mean"] = zm.mean, V["z_mean_err"] = zm.err;
    V["z_mean_over_h"] = (zm.mean - sys.bottom_surface()) / gap.mean;
    V["F_seg_spring"] = c.trap_k * xm.mean - laws::intruder_weight_z(c.cell.rho, 2 * rc, gz);
    V["F_seg_spring_err"] = c.trap_k * xm.err;
    V["F_seg_contact"] = fc.mean, V["F_seg_contact_err"] = fc.err;
    // false: the run is too short for the errors to be trusted (few correlation times)
    r.flags["F_seg_spring_err_reliable"] = xm.reliable;
    r.flags["F_seg_contact_err_reliable"] = fc.reliable;
    V["intruder_tau_int_strain"] = xm.tau_int * c.sample_strain;
    // Drift check: the trap relaxes over ≈ C_d μ P / k strains (the intruder's drag
    // against the spring; ≈ 50 with k = 70 N/m at P = 1900 Pa). A run that starts
    // before the intruder has settled, or is not much longer than that time, shows it
    // as a difference between the mean spring forces of its two halves.
    {
      const std::size_t h = ext.size() / 2;
      const Stat a = stat(std::vector<double>(ext.begin(), ext.begin() + static_cast<long>(h)));
      const Stat b = stat(std::vector<double>(ext.begin() + static_cast<long>(h), ext.end()));
      const double dz = b.mean - a.mean, dz_err = std::hypot(a.err, b.err);
      V["F_seg_halves_diff"] = c.trap_k * dz, V["F_seg_halves_diff_err"] = c.trap_k * dz_err;
      r.flags["intruder_settled"] = std::isfinite(dz_err) && std::fabs(dz) <= 3 * dz_err;
    }
    V["weight"] = -laws::intruder_weight_z(c.cell.rho, 2 * rc, gz);  // m_c g_z of the paper (> 0 for g downward)
    V["m_c"] = m_c;
    V["dc"] = 2 * rc;
    // stresses at z̄ measured away from the intruder
    GradientWindow w;
    w.fit_half_width = c.fit_half_width_d * d;
    w.z_wall_lo = prof_lo, w.z_wall_hi = prof_hi, w.skip_near_walls = c.wall_skip_d * d;
    std::vector<double> at(pr.tau.size());
    for (std::size_t k = 0; k < at.size(); ++k) at[k] = std::fabs(pr.tau[k]);
    const LocalGradient gP = local_gradient(pr.z, pr.P, pr.P_err, zm.mean, w);
    const LocalGradient gT = local_gradient(pr.z, at, pr.tau_err, zm.mean, w);
    V["P"] = gP.value, V["P_err"] = gP.value_err;
    V["tau"] = gT.value, V["tau_err"] = gT.value_err;
    V["dPdz"] = gP.slope, V["dPdz_err"] = gP.slope_err;
    V["dtaudz"] = gT.slope, V["dtaudz_err"] = gT.slope_err;
    const double mu = gT.value / gP.value;
    V["mu"] = mu, V["mu_err"] = mu * std::hypot(gT.value_err / gT.value, gP.value_err / gP.value);
    const Stat Il = inertial(gP.value, gP.value_err);
    V["I"] = Il.mean, V["I_err"] = Il.err;
  }
  if (c.kind == ExperimentKind::drag) {
    std::vector<double> rel(s_ivz.size());
    for (std::size_t k = 0; k < rel.size(); ++k) rel[k] = s_ivz[k] - s_bvz[k];
    const Stat v = stat(rel);
    const double xi = c.pull_force / v.mean;
    const double xi_err = std::fabs(xi) * v.err / std::fabs(v.mean);
    V["v_rel"] = v.mean, V["v_rel_err"] = v.err;
    r.flags["v_rel_err_reliable"] = v.reliable;
    V["xi"] = xi, V["xi_err"] = xi_err;
    const double Cd = xi * gdot / (mw.mean * Pt.mean);
    V["C_d"] = Cd;
    V["C_d_err"] = std::fabs(Cd) * std::sqrt(std::pow(xi_err / xi, 2) + std::pow(gdot_err / gdot, 2) +
                                             std::pow(mw.err / mw.mean, 2) + std::pow(Pt.err / Pt.mean, 2));
    V["force"] = c.pull_force;
    V["dc"] = 2 * rc;
  }
  if (c.kind == ExperimentKind::diffusion) {
    const std::size_t nb = bulk_ids.size(), ns = static_cast<std::size_t>(samples);
    const long L1 = std::max(1L, std::lround(c.msd_lag1 / c.sample_strain));
    const long L2 = std::max(L1 + 1, std::lround(c.msd_lag2 / c.sample_strain));
    std::vector<double> Dk;
    const double zmid = prof_lo + 0.5 * (prof_hi - prof_lo), half = 0.25 * (prof_hi - prof_lo);
    for (std::size_t k = 0; k + static_cast<std::size_t>(L2) < ns; ++k) {
      double m1 = 0, m2 = 0;
      long cnt = 0;
      for (std::size_t p = 0; p < nb; ++p) {
        const double z_0 = zsnap[k * nb + p];
        if (std::fabs(z_0 - zmid) > half) continue;
        const double d1 = zsnap[(k + L1) * nb + p] - z_0, d2 = zsnap[(k + L2) * nb + p] - z_0;
        m1 += d1 * d1, m2 += d2 * d2;
        ++cnt;
      }
      if (!cnt) continue;
      const double dt1 = s_t[k + L1] - s_t[k], dt2 = s_t[k + L2] - s_t[k];
      Dk.push_back((m2 - m1) / static_cast<double>(cnt) / (2 * (dt2 - dt1)));
    }
    const Stat D = stat(Dk);
    V["D"] = D.mean, V["D_err"] = D.err;
    r.flags["D_err_reliable"] = D.reliable;
    const double a = D.mean / (gdot * d * d);
    V["a"] = a;
    V["a_err"] = std::fabs(a) * std::hypot(D.err / D.mean, gdot_err / gdot);
  }
  return r;
}

void Driver::write_outputs(const RunResult& r) {
  common::OutputSet out(opt.out_dir);
  const toml::table cfg = config_table(c, opt.threads);
  {
    const auto path = out.temp_path("run.h5");
    H5::H5File f(path.string(), H5F_ACC_TRUNC);
    H5::Group root = f.openGroup("/");
    common::h5::toml_attributes(root, cfg, "config");
    common::h5::attr(root, "source", source);
    common::h5::attr(root, "created", common::utc_now_iso8601());
    H5::Group sg = f.createGroup("summary");
    for (const auto& [k, v] : r.values) common::h5::attr(sg, k, v);
    for (const auto& [k, v] : r.text) common::h5::attr(sg, k, v);
    for (const auto& [k, v] : r.flags) common::h5::attr(sg, k, v);
    H5::Group ts = f.createGroup("series");
    common::h5::dataset(ts, "t", s_t, "s");
    common::h5::dataset(ts, "strain", s_strain, "1");
    common::h5::dataset(ts, "gap", s_gap, "m");
    common::h5::dataset(ts, "tau_top", s_tau_top, "Pa");
    common::h5::dataset(ts, "P_top", s_P_top, "Pa");
    common::h5::dataset(ts, "tau_bottom", s_tau_bot, "Pa");
    common::h5::dataset(ts, "P_bottom", s_P_bot, "Pa");
    if (sys.intruder() >= 0) {
      common::h5::dataset(ts, "intruder_z", s_iz, "m");
      if (c.intruder_mode == IntruderMode::trap) common::h5::dataset(ts, "trap_z0", s_z0, "m");
      common::h5::dataset(ts, "intruder_contact_fz", s_ifz, "N");
      common::h5::dataset(ts, "intruder_contact_fx", s_ifx, "N");
      common::h5::dataset(ts, "intruder_vz", s_ivz, "m/s");
    }
    common::h5::dataset(ts, "steady_window_strain", win_end, "1");
    common::h5::dataset(ts, "steady_window_gap", win_gap, "m");
    common::h5::dataset(ts, "steady_window_tau", win_tau, "Pa");
    common::h5::dataset(ts, "steady_window_imbalance", win_imb, "Pa");
    common::h5::dataset(ts, "steady_window_intruder_z", win_iz, "m");
    H5::Group pg = f.createGroup("profiles");
    const SlabProfile p = prof->result();
    common::h5::attr(pg, "snapshots", static_cast<long>(prof->snapshots()));
    const std::pair<const char*, const std::vector<double>*> cols[] = {
        {"z", &p.z},         {"phi", &p.phi},       {"vx", &p.vx},       {"vz", &p.vz},         {"sxx_c", &p.sxx_c},
        {"sxz_c", &p.sxz_c}, {"szz_c", &p.szz_c},   {"sxx_k", &p.sxx_k}, {"sxz_k", &p.sxz_k},   {"szz_k", &p.szz_k},
        {"P", &p.P},         {"tau", &p.tau},       {"mu", &p.mu},       {"I", &p.I},           {"P_err", &p.P_err},
        {"tau_err", &p.tau_err}, {"mu_err", &p.mu_err}, {"phi_err", &p.phi_err}, {"vx_err", &p.vx_err}};
    for (const auto& [name, v] : cols) common::h5::dataset(pg, name, *v);
  }
  {
    toml::table s;
    s.insert("experiment", c.kind_name);
    for (const auto& [k, v] : r.text)
      if (k != "experiment") s.insert(k, v);
    for (const auto& [k, v] : r.flags) s.insert(k, v);
    for (const auto& [k, v] : r.values) {
      if (k == "particles" || k == "steps" || k == "samples" || k == "profile_snapshots")
        s.insert(k, static_cast<int64_t>(v));
      else
        s.insert(k, v);
    }
    s.insert("config", cfg);
    std::ostringstream os;
    os << "# segflux dem summary (" << common::utc_now_iso8601() << ")\n" << s << "\n";
    std::ofstream f(out.temp_path("summary.toml"));
    f << os.str();
    if (!f) throw std::runtime_error("dem: cannot write summary.toml in " + opt.out_dir.string());
  }
  out.commit();
}
}  // namespace

RunResult run_experiment(const ExperimentConfig& cfg, const std::string& source_text, const RunOptions& opt) {
  Driver drv;
  drv.c = cfg;
  drv.source = source_text;
  drv.opt = opt;
  std::filesystem::create_directories(opt.out_dir);
  if (opt.resume) {
    drv.load(opt.out_dir / "checkpoint.bin");
  } else {
    drv.setup();
  }
  drv.loop();
  if (drv.phase != kDone) {
    RunResult r;
    r.stopped_early = true;
    r.text["state_checksum"] = state_checksum(drv.sys);
    r.values["steps"] = static_cast<double>(drv.sys.steps());
    return r;
  }
  RunResult r = drv.finish();
  drv.write_outputs(r);
  return r;
}

}  // namespace segflux::dem
