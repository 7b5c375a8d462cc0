// Steady state of the zero-flux SG problem in log space (see steady.hpp).
#include "segflux/solvers/steady.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sum.hpp"

namespace segflux::solvers {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Pe of interior face f (between cells f and f+1), as sg_weights sees it:
// ±∞ for a pure-advection face, 0 for a plug face (which the caller treats apart).
double face_pe(const Problem& p, std::size_t f) {
  const double dz = 0.5 * (p.faces[f + 2] - p.faces[f]);
  if (p.D[f] > 0) return p.w[f] * dz / p.D[f];  // may overflow to ±∞: same as D = 0
  if (p.w[f] == 0) return 0.0;
  return std::copysign(kInf, p.w[f]);
}

bool plug_face(const Problem& p, std::size_t f) { return p.D[f] == 0 && p.w[f] == 0; }

// Log-space march over cells [s, e] whose interior faces all have finite Pe,
// normalised to mass m with log-sum-exp.
void march(const Problem& p, const std::vector<double>& h, std::size_t s, std::size_t e, double m,
           SteadyResult& r) {
  if (!(m > 0)) {
    for (std::size_t i = s; i <= e; ++i) {
      r.c[i] = 0.0;
      r.log_c[i] = -kInf;
    }
    return;
  }
  // L_i = Σ_{f<i} Pe_f (compensated: a million cells of Pe ~ 1 must keep 1e-10 in L).
  detail::NeumaierSum acc;
  r.log_c[s] = 0.0;
  for (std::size_t i = s + 1; i <= e; ++i) {
    acc.add(face_pe(p, i - 1));
    r.log_c[i] = acc.value();
  }
  // Normalise relative to the peak: e_i = exp(L_i − L_max) ∈ (0, 1] and
  // c_i = e_i·m/S with S = Σ e_j h_j, so Σ h c = m to round-off whatever the span
  // of L (adding a shift of order L_max to ln c first would lose digits).
  double top = -kInf;
  for (std::size_t i = s; i <= e; ++i) top = std::max(top, r.log_c[i]);
  detail::NeumaierSum se;
  for (std::size_t i = s; i <= e; ++i) se.add(std::exp(r.log_c[i] - top) * h[i]);
  const double scale = m / se.value(), log_scale = std::log(m) - std::log(se.value());
  for (std::size_t i = s; i <= e; ++i) {
    const double rel = r.log_c[i] - top;
    r.c[i] = std::exp(rel) * scale;  // underflows to 0 far below the peak: log_c keeps it
    r.log_c[i] = rel + log_scale;
  }
}

// One connected region [s, e] (no plug face inside) holding mass m.
void solve_region(const Problem& p, const std::vector<double>& h, const std::vector<double>& c0,
                  std::size_t s, std::size_t e, SteadyResult& r, bool& split_source) {
  // Sub-segments between pure-advection faces.
  std::vector<std::size_t> cut;  // face index f: cut between cell f and f+1
  for (std::size_t f = s; f < e; ++f)
    if (std::isinf(face_pe(p, f))) cut.push_back(f);
  r.drained_faces += static_cast<int>(cut.size());
  const std::size_t nseg = cut.size() + 1;
  std::vector<std::size_t> lo(nseg), hi(nseg);
  std::vector<double> m(nseg, 0.0);
  for (std::size_t j = 0; j < nseg; ++j) {
    lo[j] = (j == 0) ? s : cut[j - 1] + 1;
    hi[j] = (j + 1 == nseg) ? e : cut[j];
    detail::NeumaierSum ms;
    for (std::size_t i = lo[j]; i <= hi[j]; ++i) ms.add(c0[i] * h[i]);
    m[j] = ms.value();
  }
  // Direction of each cut: +1 drains to the right (w > 0), −1 to the left.
  auto right_drains = [&](std::size_t j) { return j + 1 < nseg && p.w[cut[j]] > 0; };
  auto left_drains = [&](std::size_t j) { return j > 0 && p.w[cut[j - 1]] < 0; };
  std::vector<double> sink_mass(nseg, 0.0);
  for (std::size_t j = 0; j < nseg; ++j) {
    const bool r_out = right_drains(j), l_out = left_drains(j);
    if (!r_out && !l_out) {
      sink_mass[j] += m[j];
      continue;
    }
    const double share = (r_out && l_out) ? 0.5 * m[j] : m[j];
    if (r_out && l_out && m[j] > 0) split_source = true;
    if (r_out) {  // walk right to the first sink (one exists: see steady.hpp)
      std::size_t k = j + 1;
      while (right_drains(k)) ++k;
      sink_mass[k] += share;
    }
    if (l_out) {
      std::size_t k = j - 1;
      while (left_drains(k)) --k;
      sink_mass[k] += share;
    }
  }
  for (std::size_t j = 0; j < nseg; ++j) {
    const bool sink = !right_drains(j) && !left_drains(j);
    march(p, h, lo[j], hi[j], sink ? sink_mass[j] : 0.0, r);
  }
}

}  // namespace

SteadyResult solve_steady(const Problem& p, const std::vector<double>& c0) {
  const auto t0 = std::chrono::steady_clock::now();
  p.validate();
  const std::size_t n = p.cells();
  if (c0.size() != n)
    throw std::invalid_argument("solvers::solve_steady: c0 has " + std::to_string(c0.size()) +
                                " entries, the problem has " + std::to_string(n) + " cells");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(c0[i]) || c0[i] < 0) {
      std::ostringstream os;
      os << "solvers::solve_steady: c0[" << i << "] = " << c0[i] << ": must be finite and >= 0";
      throw std::invalid_argument(os.str());
    }
  const std::vector<double> h = p.widths();
  SteadyResult r;
  r.c.assign(n, 0.0);
  r.log_c.assign(n, -kInf);
  r.regions = 0;
  bool split_source = false;
  std::size_t s = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + 1 < n && !plug_face(p, i)) continue;
    // Region [s, i]: a single cell between plug faces is isolated and keeps c0.
    if (i == s && n > 1) {
      r.c[i] = c0[i];
      r.log_c[i] = (c0[i] > 0) ? std::log(c0[i]) : -kInf;
      ++r.isolated_cells;
    } else {
      solve_region(p, h, c0, s, i, r, split_source);
      ++r.regions;
    }
    s = i + 1;
  }
  if (r.regions > 1 || r.isolated_cells > 0) {
    std::ostringstream os;
    os << "plug faces (D = w = 0) cut the domain into " << r.regions << " flowing region(s) and "
       << r.isolated_cells << " isolated cell(s) (plug faces on both sides); the steady state is not "
       << "unique: each region keeps the mass of the initial profile and isolated cells keep their "
       << "initial concentration";
    r.note = os.str();
  }
  if (split_source) {
    if (!r.note.empty()) r.note += "; ";
    r.note += "a segment drained by pure-advection faces (D = 0) on both sides gave half its mass to "
              "each side (a convention; integrate in time for the exact split)";
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace segflux::solvers
