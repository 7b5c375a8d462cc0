// The same sheared cell in segflux and in LAMMPS, measured the same way
// (bench/dem/compare_lammps.sh drives it; dem/README.md "Against LAMMPS").
//
//   lammps_compare prepare DIR [seed] [spin_strain] [measure_strain]
//       builds the dense reference cell (40 d, 1700 grains, P0 = 1600 Pa, V = 2.5 m/s,
//       g = 0; compaction, then 1 strain of shear, as dem_bench), saves it (DIR/state.bin)
//       and writes it for LAMMPS (cell.data, masses.in, params.in) with the protocol:
//       spin_strain (default 50) then measure_strain (default 100) strains, counted in
//       steps from the prepared gap h0 (strain = V t / h0), so both codes run the same
//       number of steps; wall forces averaged over every 0.1 strain, a snapshot every 0.5.
//   lammps_compare run DIR DAMPING COULOMB OUT
//       runs segflux from DIR/state.bin with contact.damping = absolute | per_mass
//       (per_mass: γ' = 12 kg/s / m_eff of a mean pair, the value LAMMPS gets) and
//       contact.coulomb = spring | total, and writes OUT/forces.txt and OUT/dump.txt in
//       the format LAMMPS writes them (compare.lmp).
//   lammps_compare analyse DIR OUT
//       one line of results for OUT, from its forces.txt and dump.txt alone:
//       mu = (F_x,bottom − F_x,top)/(F_z,top − F_z,bottom) of the walls' contact forces
//       per sample (both walls; g = 0 makes them equal on average), mu_top the top wall's
//       −F_x/F_z alone; phi = the grains' area in the middle half of the gap (between
//       z_b + h/4 and z_t − h/4, z_b, z_t the mean heights of the wall disks' centres,
//       h = z_t − z_b; exact circle–slab areas) over its area; gdot = the least-squares
//       slope of v_x(z) over the grains whose centres lie in that middle half, per
//       snapshot; slip_b, slip_t = that line's velocity at z_b (minus 0) and V minus its
//       velocity at z_t: what the walls' layers do not transmit. Errors: the larger of
//       blocking and Sokal's τ_int over the series (dem/stats.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "segflux/dem/build.hpp"
#include "segflux/dem/experiment.hpp"
#include "segflux/dem/stats.hpp"
#include "segflux/dem/system.hpp"

using namespace segflux::dem;

namespace {

constexpr double kV = 2.5, kP0 = 1600;

struct Protocol {
  long spin = 0, measure = 0, sample = 0, dump = 0;
  double dt = 0, Lx = 0, h0 = 0, gamma_per_mass = 0;
};

Protocol read_protocol(const std::string& dir) {
  std::ifstream f(dir + "/protocol.txt");
  if (!f) throw std::runtime_error("lammps_compare: " + dir + "/protocol.txt is missing (run prepare first)");
  Protocol p;
  std::string key;
  while (f >> key) {
    if (key == "spin") f >> p.spin;
    else if (key == "measure") f >> p.measure;
    else if (key == "sample") f >> p.sample;
    else if (key == "dump") f >> p.dump;
    else if (key == "dt") f >> p.dt;
    else if (key == "Lx") f >> p.Lx;
    else if (key == "h0") f >> p.h0;
    else if (key == "gamma_per_mass") f >> p.gamma_per_mass;
    else throw std::runtime_error("lammps_compare: unknown key '" + key + "' in " + dir + "/protocol.txt");
  }
  return p;
}

SystemParams engine_params(const CellSpec& spec) {
  SystemParams p;
  p.Lx = spec.width_d * spec.d;
  p.P0 = kP0;
  p.dt = 0.02 * collision_time(p.contact, lightest_pair_meff(spec));
  p.skin = 0.3 * spec.d;
  p.max_overlap = 0.3;
  p.plate_vmax = 0.25;
  p.sort_every = 8;
  return p;
}

int prepare(const std::string& dir, unsigned seed, double spin_strain, double measure_strain) {
  CellSpec spec;
  std::mt19937_64 rng(seed);
  Particles P = build_cell(spec, rng);
  const SystemParams p = engine_params(spec);
  System s(p, std::move(P), 1);
  double last = s.gap();
  for (int k = 0; k < 400; ++k) {
    s.run(500);
    if (std::fabs(s.gap() - last) < 1e-3 * spec.d) break;
    last = s.gap();
  }
  s.mutable_params().plate_vmax = 0;
  const double t0 = s.time();
  while (s.strain() < 1.0) {
    const double ramp = 0.2 * s.gap() / kV;
    s.mutable_params().V = kV * std::min(1.0, std::max(1e-3, (s.time() - t0) / ramp));
    s.step();
  }
  s.mutable_params().V = kV;
  {
    std::ofstream o(dir + "/state.bin", std::ios::binary);
    s.save(o);
  }
  const Particles& q = s.particles();
  const std::size_t n = q.size();
  // LAMMPS: this code's z is its y; types 1 bulk, 2 bottom wall, 3 top wall
  double ylo = 1e9, yhi = -1e9;
  int ntop = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ylo = std::min(ylo, q.z[i] - q.r[i]);
    yhi = std::max(yhi, q.z[i] + q.r[i]);
    ntop += q.kind[i] == Kind::top;
  }
  {
    std::ofstream f(dir + "/cell.data");
    f.precision(17);
    f << "segflux lammps_compare reference cell\n\n" << n << " atoms\n3 atom types\n\n";
    f << 0.0 << " " << p.Lx << " xlo xhi\n" << ylo - 0.01 << " " << yhi + 0.03 << " ylo yhi\n-0.0015 0.0015 zlo zhi\n\n";
    f << "Atoms # sphere\n\n";
    for (std::size_t i = 0; i < n; ++i) {
      const int type = q.kind[i] == Kind::bottom ? 2 : q.kind[i] == Kind::top ? 3 : 1;
      f << q.id[i] + 1 << " " << type << " " << 2 * q.r[i] << " " << 2500.0 << " " << q.x[i] << " " << q.z[i] << " 0\n";
    }
    f << "\nVelocities\n\n";
    for (std::size_t i = 0; i < n; ++i)
      f << q.id[i] + 1 << " " << q.vx[i] << " " << q.vz[i] << " 0 0 0 " << q.w[i] << "\n";
  }
  {
    // 2D masses per unit depth, as here (the density column above is overridden)
    std::ofstream m(dir + "/masses.in");
    m.precision(17);
    for (std::size_t i = 0; i < n; ++i) m << "set atom " << q.id[i] + 1 << " mass " << q.m[i] << "\n";
  }
  // γ' [1/s] = γ [kg/s] / m_eff of a pair of mean disks (m_eff = ⟨m⟩/2)
  const double m_mean = spec.rho * std::numbers::pi * 0.25 * spec.d * spec.d *
                        (1 + spec.polydispersity * spec.polydispersity / 3);
  const double gpm = p.contact.gamma_n / (0.5 * m_mean);
  const double h0 = s.gap();
  const long per_strain = std::lround(h0 / (kV * p.dt));
  Protocol pr;
  pr.sample = std::max(1L, std::lround(0.1 * static_cast<double>(per_strain)));
  pr.dump = 5 * pr.sample;
  pr.spin = pr.dump * std::lround(spin_strain * 2);  // whole snapshot intervals, so both codes
  pr.measure = pr.dump * std::lround(measure_strain * 2);  // dump at the same steps
  {
    std::ofstream v(dir + "/params.in");
    v.precision(17);
    v << "variable dt equal " << p.dt << "\nvariable kn equal " << p.contact.kn << "\nvariable kt equal "
      << p.contact.kt << "\nvariable gn equal " << gpm << "\nvariable gt equal " << p.contact.gamma_t / (0.5 * m_mean)
      << "\nvariable mu equal " << p.contact.mu_g << "\nvariable skin equal " << p.skin << "\nvariable fy equal "
      << -kP0 * p.Lx / ntop << "\nvariable P0Lx equal " << kP0 * p.Lx << "\nvariable V equal " << kV
      << "\nvariable spin equal " << pr.spin << "\nvariable measure equal " << pr.measure
      << "\nvariable sample equal " << pr.sample << "\nvariable dump equal " << pr.dump << "\n";
  }
  {
    std::ofstream f(dir + "/protocol.txt");
    f.precision(17);
    f << "spin " << pr.spin << "\nmeasure " << pr.measure << "\nsample " << pr.sample << "\ndump " << pr.dump
      << "\ndt " << p.dt << "\nLx " << p.Lx << "\nh0 " << h0 << "\ngamma_per_mass " << gpm << "\n";
  }
  std::printf("prepared: %zu disks (%d top), Lx = %.5g m, h0 = %.5g m (%.1f d), dt = %.5g s, %ld steps/strain, "
              "gamma' = %.6g 1/s; %ld + %ld steps\n",
              n, ntop, p.Lx, h0, h0 / spec.d, p.dt, per_strain, gpm, pr.spin, pr.measure);
  return 0;
}

void write_dump(std::ostream& o, const System& s, long step) {
  const Particles& q = s.particles();
  const std::size_t n = q.size();
  o << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ATOMS\n" << n << "\nITEM: ATOMS id type x y vx vy radius\n";
  char line[160];
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = static_cast<std::size_t>(s.index_of(static_cast<int>(k)));
    const int type = q.kind[i] == Kind::bottom ? 2 : q.kind[i] == Kind::top ? 3 : 1;
    std::snprintf(line, sizeof line, "%zu %d %.10g %.10g %.8g %.8g %.8g\n", k + 1, type, q.x[i], q.z[i], q.vx[i],
                  q.vz[i], q.r[i]);
    o << line;
  }
}

int run(const std::string& dir, const std::string& damping, const std::string& coulomb, const std::string& out) {
  const Protocol pr = read_protocol(dir);
  System s;
  {
    std::ifstream in(dir + "/state.bin", std::ios::binary);
    if (!in) throw std::runtime_error("lammps_compare: " + dir + "/state.bin is missing");
    s.load(in);
  }
  ContactParams& c = s.mutable_params().contact;
  if (damping == "per_mass") {
    c.damping = Damping::per_mass;
    c.gamma_n_per_mass = pr.gamma_per_mass;
    c.gamma_t_per_mass = pr.gamma_per_mass;
  } else if (damping != "absolute") {
    throw std::runtime_error("lammps_compare: damping '" + damping + "' is not absolute or per_mass");
  }
  if (coulomb == "total") c.coulomb = Coulomb::total;
  else if (coulomb != "spring") throw std::runtime_error("lammps_compare: coulomb '" + coulomb + "' is not spring or total");
  s.refresh_forces();  // the new law's forces for the first kick
  s.run(pr.spin);
  std::ofstream forces(out + "/forces.txt"), dump(out + "/dump.txt");
  forces.precision(10);
  forces << "# step top_fx top_fz bottom_fx bottom_fz (contact forces, mean over the sample)\n";
  write_dump(dump, s, pr.spin);
  std::vector<StepRecord> rec;
  for (long done = 0; done < pr.measure; done += pr.sample) {
    rec.clear();
    s.run(pr.sample, nullptr, &rec);
    double a[4] = {0, 0, 0, 0};
    for (const StepRecord& r : rec) {
      a[0] += r.top_fx;
      a[1] += r.top_fz;
      a[2] += r.bottom_fx;
      a[3] += r.bottom_fz;
    }
    const double k = 1.0 / static_cast<double>(rec.size());
    const long step = pr.spin + done + pr.sample;
    forces << step << " " << a[0] * k << " " << a[1] * k << " " << a[2] * k << " " << a[3] * k << "\n";
    if ((done + pr.sample) % pr.dump == 0) write_dump(dump, s, step);
  }
  return 0;
}

// area of the disk (centre zc, radius r) between the lines z = a and z = b > a
double slab_area(double zc, double r, double a, double b) {
  auto below = [&](double z) {  // area of the disk under the line z
    const double u = std::clamp(z - zc, -r, r);
    return r * r * std::asin(u / r) + u * std::sqrt(r * r - u * u) + 0.5 * std::numbers::pi * r * r;
  };
  return below(b) - below(a);
}

std::string pm(const MeanError& m, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f ± %.*f", digits, m.mean, digits, m.stderr_);
  return b;
}

int analyse(const std::string& dir, const std::string& out) {
  const Protocol pr = read_protocol(dir);
  std::vector<double> mu, mu_top, phi, gdot, slip_b, slip_t, h;
  {
    std::ifstream f(out + "/forces.txt");
    if (!f) throw std::runtime_error("lammps_compare: " + out + "/forces.txt is missing");
    for (std::string line; std::getline(f, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream is(line);
      double step, tx, tz, bx, bz;
      if (!(is >> step >> tx >> tz >> bx >> bz)) continue;
      mu.push_back((bx - tx) / (tz - bz));
      mu_top.push_back(-tx / tz);
    }
  }
  {
    std::ifstream f(out + "/dump.txt");
    if (!f) throw std::runtime_error("lammps_compare: " + out + "/dump.txt is missing");
    std::string line;
    struct Disk {
      int type;
      double x, z, vx, r;
    };
    std::vector<Disk> d;
    long snapshots = 0;
    while (std::getline(f, line)) {
      if (line.rfind("ITEM: NUMBER OF ATOMS", 0) != 0) continue;
      long n = 0;
      f >> n;
      while (std::getline(f, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
      }  // LAMMPS writes the box bounds in between
      d.assign(static_cast<std::size_t>(n), Disk{});
      for (long k = 0; k < n; ++k) {
        long id;
        double vz;
        Disk& q = d[static_cast<std::size_t>(k)];
        f >> id >> q.type >> q.x >> q.z >> q.vx >> vz >> q.r;
      }
      std::getline(f, line);
      if (snapshots++ == 0) continue;  // the first is the state at the start of the measurement
      double zb = 0, zt = 0;
      int nb = 0, nt = 0;
      for (const Disk& q : d) {
        if (q.type == 2) zb += q.z, ++nb;
        if (q.type == 3) zt += q.z, ++nt;
      }
      zb /= nb;
      zt /= nt;
      const double H = zt - zb, lo = zb + 0.25 * H, hi = zt - 0.25 * H;
      double area = 0, sw = 0, sz = 0, sv = 0, szz = 0, szv = 0;
      for (const Disk& q : d) {
        if (q.type != 1) continue;
        area += slab_area(q.z, q.r, lo, hi);
        if (q.z >= lo && q.z < hi) {
          sw += 1;
          sz += q.z;
          sv += q.vx;
          szz += q.z * q.z;
          szv += q.z * q.vx;
        }
      }
      const double zm = sz / sw, vm = sv / sw;
      const double slope = (szv / sw - zm * vm) / (szz / sw - zm * zm);
      phi.push_back(area / (pr.Lx * (hi - lo)));
      gdot.push_back(slope);
      slip_b.push_back(vm + slope * (zb - zm));
      slip_t.push_back(kV - (vm + slope * (zt - zm)));
      h.push_back(H);
    }
  }
  if (mu.size() < 10 || gdot.size() < 10)
    throw std::runtime_error("lammps_compare: " + out + " holds too few samples (" + std::to_string(mu.size()) +
                             " force samples, " + std::to_string(gdot.size()) + " snapshots)");
  const MeanError m = conservative_mean(mu), mt = conservative_mean(mu_top), p = conservative_mean(phi),
                  g = conservative_mean(gdot), sb = conservative_mean(slip_b), st = conservative_mean(slip_t),
                  hh = conservative_mean(h);
  std::printf("mu = %s | mu_top = %s | phi = %s | gdot = %s 1/s | V/h = %.2f 1/s | slip_b = %s m/s | "
              "slip_t = %s m/s | h = %.3f d | samples %zu, snapshots %zu\n",
              pm(m, 4).c_str(), pm(mt, 4).c_str(), pm(p, 4).c_str(), pm(g, 2).c_str(), kV / hh.mean,
              pm(sb, 3).c_str(), pm(st, 3).c_str(), hh.mean / 1.5e-3, mu.size(), gdot.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "prepare" && argc >= 3)
      return prepare(argv[2], argc > 3 ? static_cast<unsigned>(std::atoi(argv[3])) : 1u,
                     argc > 4 ? std::atof(argv[4]) : 50.0, argc > 5 ? std::atof(argv[5]) : 100.0);
    if (cmd == "run" && argc == 6) return run(argv[2], argv[3], argv[4], argv[5]);
    if (cmd == "analyse" && argc == 4) return analyse(argv[2], argv[3]);
    std::fprintf(stderr,
                 "usage: lammps_compare prepare DIR [seed] [spin_strain] [measure_strain]\n"
                 "       lammps_compare run DIR absolute|per_mass spring|total OUT\n"
                 "       lammps_compare analyse DIR OUT\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
