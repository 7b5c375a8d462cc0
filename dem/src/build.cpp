#include "segflux/dem/build.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace segflux::dem {

void CellSpec::validate() const {
  auto need = [](bool ok, const char* key, double v) {
    if (!ok) throw std::invalid_argument(std::string("cell: ") + key + " = " + std::to_string(v) + " is invalid");
  };
  need(d > 0 && std::isfinite(d), "d", d);
  need(polydispersity >= 0 && polydispersity < 1, "polydispersity", polydispersity);
  need(rho > 0 && std::isfinite(rho), "rho", rho);
  need(width_d >= 3 * (1 + polydispersity) + 1, "width_d", width_d);
  need(particles >= 1, "particles", static_cast<double>(particles));
  need(roughness >= 0 && roughness <= 2, "roughness", roughness);
  need(dc_d >= 0 && dc_d < width_d / 2, "dc_d", dc_d);
  need(intruder_height > 0 && intruder_height < 1, "intruder_height", intruder_height);
  need(intruder_x.size() == intruder_heights.size(), "intruder_x (size against intruder_heights)",
       static_cast<double>(intruder_x.size()));
  for (double x : intruder_x) need(x >= 0 && x < 1, "intruder_x", x);
  for (double h : intruder_heights) need(h > 0 && h < 1, "intruder_heights", h);
}

double lightest_pair_meff(const CellSpec& s) {
  const double rmin = 0.5 * s.d * (1 - s.polydispersity);
  const double m = s.rho * std::numbers::pi * rmin * rmin;
  return 0.5 * m;
}

CellEstimate estimate_cell(const CellSpec& s, double skin_d, int threads) {
  CellEstimate e;
  const double p = s.polydispersity, dmax = 1 + p;  // in units of d
  e.wall_disks = 2 * std::floor(s.width_d);
  const double N = static_cast<double>(s.particles);
  e.disks = e.wall_disks + N + static_cast<double>(s.intruder_count());
  // ⟨d_i²⟩ of diameters uniform in d(1 ± p): d²(1 + p²/3)
  const double area = std::numbers::pi / 4 * (1 + p * p / 3);
  e.gap_d = (N * area + static_cast<double>(s.intruder_count()) * std::numbers::pi / 4 * s.dc_d * s.dc_d) /
            (CellEstimate::kPackingFraction * s.width_d);
  // the loose grid of build_cell: spacing 1.1 dmax, floor(width / spacing) columns
  const double sp = 1.1 * dmax, cols = std::max(1.0, std::floor(s.width_d / sp));
  const double height = std::ceil(N / cols) * sp + s.dc_d + 2 * (2 * dmax + s.roughness) + 2;
  const double cut = dmax + skin_d;
  e.cells = std::max(1.0, std::floor(s.width_d / cut)) * (std::floor(height / cut) + 1);
  e.bytes = (CellEstimate::kBytesPerDisk + CellEstimate::kBytesPerDiskThread * threads) * e.disks +
            CellEstimate::kBytesPerCell * e.cells;
  return e;
}

namespace {
// One row of touching disks closing over the period L; returns their radii and x centres.
void wall_row(const CellSpec& s, double L, std::mt19937_64& rng, std::vector<double>& rad, std::vector<double>& xc) {
  std::uniform_real_distribution<double> U(s.d * (1 - s.polydispersity), s.d * (1 + s.polydispersity));
  double used = 0;
  rad.clear();
  for (;;) {
    const double dd = U(rng);
    if (used + dd > L) break;
    rad.push_back(0.5 * dd);
    used += dd;
  }
  const double gap = (L - used) / static_cast<double>(rad.size());  // spread the rest evenly
  xc.clear();
  double x = 0;
  for (double r : rad) {
    xc.push_back(x + r);
    x += 2 * r + gap;
  }
}
}  // namespace

Particles build_cell(const CellSpec& s, std::mt19937_64& rng) {
  s.validate();
  const double L = s.width_d * s.d;
  const double dmax = s.d * (1 + s.polydispersity);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  std::uniform_real_distribution<double> Ud(s.d * (1 - s.polydispersity), dmax);
  Particles P;
  std::vector<double> rad, xc;
  wall_row(s, L, rng, rad, xc);
  double wall_top = 0;
  for (std::size_t k = 0; k < rad.size(); ++k) {
    const double zc = rad[k] + s.roughness * s.d * U01(rng);
    P.add(xc[k], zc, rad[k], s.rho, Kind::bottom);
    wall_top = std::max(wall_top, zc + rad[k]);
  }
  // loose square grid, spacing 1.1 dmax, with a small random x jitter
  const double sp = 1.1 * dmax;
  const long ncol = static_cast<long>(std::floor(L / sp));
  const double sx = L / static_cast<double>(ncol);
  const long nrow_est = (s.particles + ncol - 1) / ncol;
  const double z0 = wall_top + 0.6 * dmax;
  const double rc = 0.5 * s.dc_d * s.d;
  std::vector<double> xi, zi;  // the intruders' centres
  long extra_rows = 0;
  if (s.dc_d > 0) {
    const std::size_t n = s.intruder_count();
    for (std::size_t k = 0; k < n; ++k) {
      const double fx = s.intruder_x.empty() ? 0.5 : s.intruder_x[k];
      const double fz = s.intruder_heights.empty() ? s.intruder_height : s.intruder_heights[k];
      xi.push_back(fx * L);
      zi.push_back(z0 + fz * static_cast<double>(nrow_est) * sp);
    }
    extra_rows = static_cast<long>(n) * (static_cast<long>(std::ceil((2 * rc + sp) * (2 * rc + sp) / (sx * sp) / ncol)) + 1);
  }
  long placed = 0, row = 0;
  double ztop = z0;
  while (placed < s.particles) {
    const double zr = z0 + static_cast<double>(row) * sp;
    for (long c = 0; c < ncol && placed < s.particles; ++c) {
      const double xr = (static_cast<double>(c) + 0.5 + 0.05 * (U01(rng) - 0.5)) * sx;
      bool inside = false;
      for (std::size_t k = 0; k < xi.size(); ++k) {
        // the minimum image in x (exact: for |xr − xi| ≤ L/2, as with the one intruder at L/2, it is xr − xi)
        const double dx = std::remainder(xr - xi[k], L), dz = zr - zi[k];
        const double lim = rc + 0.5 * sp + 0.05 * s.d;
        if (dx * dx + dz * dz < lim * lim) inside = true;
      }
      if (inside) continue;
      P.add(xr, zr, 0.5 * Ud(rng), s.rho, Kind::bulk);
      ++placed;
      ztop = zr;
    }
    ++row;
    if (row > nrow_est + extra_rows + 1000) throw std::logic_error("build_cell: grid does not close");
  }
  for (double z : zi) ztop = std::max(ztop, z + rc);
  wall_row(s, L, rng, rad, xc);
  // the top wall is the mirror image of the bottom one: the surface it shows
  // the flow (the disks' lower edges) at base − 2r − roughness·d·U
  const double base = ztop + 0.6 * dmax + 2 * dmax + s.roughness * s.d;
  for (std::size_t k = 0; k < rad.size(); ++k) {
    const double zc = base - rad[k] - s.roughness * s.d * U01(rng);
    P.add(xc[k], zc, rad[k], s.rho, Kind::top);
  }
  for (std::size_t k = 0; k < xi.size(); ++k) P.add(xi[k], zi[k], rc, s.rho, Kind::intruder);
  return P;
}

}  // namespace segflux::dem
