// The user-profile scene: CSV reading (profile_csv.hpp) and the fields on the
// uniform grid spanning the nodes.
//
// Gradients at the nodes: the three-point second-order finite difference on a
// non-uniform grid (Fornberg 1988; e.g. LeVeque, "Finite Difference Methods",
// §1.5). With h₋ = z_i − z_{i−1}, h₊ = z_{i+1} − z_i, interior:
//   f'(z_i) ≈ −h₊/(h₋(h₋+h₊)) f_{i−1} + (h₊−h₋)/(h₋h₊) f_i + h₋/(h₊(h₋+h₊)) f_{i+1},
// and the one-sided three-point formulas at the two ends. All are exact for
// quadratics. Values and gradients are then interpolated linearly in z.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mechanics.hpp"
#include "segflux/common/format.hpp"
#include "segflux/scenes/bounds.hpp"
#include "segflux/scenes/profile_csv.hpp"

namespace segflux::scenes {
namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

UserProfile read_profile_csv(const std::string& path) {
  using common::visible;
  using common::visible_path;
  // An ifstream opens a directory and reads it as empty ("empty profile CSV").
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::runtime_error(visible_path(path) + ": is a directory (a profile CSV file is expected)");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(visible_path(path) + ": cannot open the profile CSV");
  UserProfile p;
  p.source = path;
  const std::vector<std::string> known = {"z", "P", "tau", "gammadot", "phi"};
  // Magnitudes refused at read time (bounds.hpp says why), so that a value such as
  // P = 1e308 is named with its row instead of overflowing the gradients.
  const double bound[5] = {bounds::length, bounds::stress, bounds::stress, bounds::shear_rate, HUGE_VAL};  // phi: (0, 1] below
  const char* kind_of[5] = {"a depth", "a pressure", "a shear stress", "a shear rate", "a volume fraction"};
  std::vector<int> col_of(known.size(), -1);  // column index of each known name
  std::string line;
  int lineno = 0;
  bool header = false;
  std::size_t ncols = 0;
  std::vector<std::vector<double>*> target;
  auto fail = [&](const std::string& what) -> void { throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + what); };
  while (std::getline(in, line)) {
    ++lineno;
    // A UTF-8 byte-order mark before the first line (spreadsheets write one) is not
    // part of the header, as toml++ skips it in a scene.
    if (lineno == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto cells = split(t);
    if (!header) {
      ncols = cells.size();
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const auto it = std::find(known.begin(), known.end(), cells[c]);
        if (it == known.end())
          fail("unknown column '" + visible(cells[c]) + "' in the header (expected z,P,tau,gammadot and optionally phi)");
        const auto k = static_cast<std::size_t>(it - known.begin());
        if (col_of[k] >= 0) fail("column '" + visible(cells[c]) + "' appears twice in the header");
        col_of[k] = static_cast<int>(c);
      }
      for (std::size_t k = 0; k < 4; ++k)
        if (col_of[k] < 0)
          fail("header row lacks the column '" + known[k] + "' (required: z,P,tau,gammadot; optional: phi)");
      header = true;
      continue;
    }
    if (cells.size() != ncols)
      fail("expected " + std::to_string(ncols) + " fields, found " + std::to_string(cells.size()));
    double v[5] = {0, 0, 0, 0, 0};
    for (std::size_t k = 0; k < known.size(); ++k) {
      if (col_of[k] < 0) continue;
      const std::string& s = cells[static_cast<std::size_t>(col_of[k])];
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (s.empty() || used != s.size()) fail("column '" + known[k] + "' = '" + visible(s) + "' is not a number");
      if (!std::isfinite(x)) fail("column '" + known[k] + "' = " + visible(s) + " must be finite");
      if (std::abs(x) > bound[k])
        fail("column '" + known[k] + "' = " + visible(s) + ": |value| > " + detail::num(bound[k]) +
             ": no dense granular flow has such " + kind_of[k] + " (bound in scenes/bounds.hpp)");
      v[k] = x;
    }
    if (!p.z.empty() && !(v[0] > p.z.back()))
      fail("z = " + detail::num(v[0]) + " must be greater than the previous z = " + detail::num(p.z.back()));
    if (!(v[1] > 0.0)) fail("P = " + detail::num(v[1]) + " must be > 0");
    if ((v[2] > 0.0 && v[3] < 0.0) || (v[2] < 0.0 && v[3] > 0.0))
      fail("gammadot = " + detail::num(v[3]) + " has the opposite sign of tau = " + detail::num(v[2]) +
           " (gammadot = du/dz has the sign of tau)");
    if (col_of[4] >= 0 && !(v[4] > 0.0 && v[4] <= 1.0)) fail("phi = " + detail::num(v[4]) + " must be in (0, 1]");
    p.z.push_back(v[0]);
    p.P.push_back(v[1]);
    p.tau.push_back(v[2]);
    p.gammadot.push_back(v[3]);
    if (col_of[4] >= 0) p.phi.push_back(v[4]);
  }
  if (!header) throw std::runtime_error(path + ": empty profile CSV (a header row z,P,tau,gammadot[,phi] is required)");
  if (p.z.size() < 3)
    throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + std::to_string(p.z.size()) +
                             " data rows; at least 3 are needed (second-order gradients)");
  return p;
}

namespace detail {
namespace {

// Second-order derivative of f at the nodes z (formulas in the file comment).
std::vector<double> gradient(const std::vector<double>& z, const std::vector<double>& f) {
  const std::size_t n = z.size();
  std::vector<double> g(n);
  auto three = [&](std::size_t i0, double at) {
    // Derivative at `at` of the quadratic through nodes i0, i0+1, i0+2 (Lagrange form).
    const double x0 = z[i0], x1 = z[i0 + 1], x2 = z[i0 + 2];
    const double l0 = ((at - x1) + (at - x2)) / ((x0 - x1) * (x0 - x2));
    const double l1 = ((at - x0) + (at - x2)) / ((x1 - x0) * (x1 - x2));
    const double l2 = ((at - x0) + (at - x1)) / ((x2 - x0) * (x2 - x1));
    return l0 * f[i0] + l1 * f[i0 + 1] + l2 * f[i0 + 2];
  };
  g[0] = three(0, z[0]);
  for (std::size_t i = 1; i + 1 < n; ++i) g[i] = three(i - 1, z[i]);
  g[n - 1] = three(n - 3, z[n - 1]);
  return g;
}

// Linear interpolation of f (at nodes z) at x inside [z.front(), z.back()].
double lerp_at(const std::vector<double>& z, const std::vector<double>& f, double x) {
  auto it = std::upper_bound(z.begin(), z.end(), x);
  std::size_t i = it == z.begin() ? 0 : static_cast<std::size_t>(it - z.begin()) - 1;
  i = std::min(i, z.size() - 2);
  const double t = (x - z[i]) / (z[i + 1] - z[i]);
  return f[i] + t * (f[i + 1] - f[i]);
}

}  // namespace

Mechanics mechanics(const UserProfile& s, const Grain& g, const laws::Rheology& rh, int cells) {
  const std::string scene = "profile " + s.source;
  const std::size_t n = s.z.size();
  if (n < 3 || s.P.size() != n || s.tau.size() != n || s.gammadot.size() != n || (!s.phi.empty() && s.phi.size() != n))
    throw std::invalid_argument(scene + ": z, P, tau, gammadot (and phi) need the same number (>= 3) of nodes");
  if (!std::isfinite(s.gz)) throw std::invalid_argument(scene + ": gz = " + num(s.gz) + ": must be finite");
  const std::vector<double> dP = gradient(s.z, s.P), dtau = gradient(s.z, s.tau);
  const std::vector<double> zh = half_grid(s.z.front(), s.z.back(), cells);
  Mechanics m;
  m.resize(zh.size());
  for (std::size_t k = 0; k < zh.size(); ++k) {
    const double x = zh[k];
    m.z[k] = x;
    m.P[k] = lerp_at(s.z, s.P, x);
    m.tau[k] = lerp_at(s.z, s.tau, x);
    m.gammadot[k] = lerp_at(s.z, s.gammadot, x);
    m.dPdz[k] = lerp_at(s.z, dP, x);
    m.dtaudz[k] = lerp_at(s.z, dtau, x);
    if (!s.phi.empty()) {
      m.phi[k] = lerp_at(s.z, s.phi, x);
    } else {
      const double I = std::abs(m.gammadot[k]) * g.d / std::sqrt(m.P[k] / g.rho);
      m.phi[k] = rh.phi(I);
      if (!(m.phi[k] > 0.0))
        throw std::invalid_argument(scene + ": phi(I) = " + num(m.phi[k]) + " <= 0 at z = " + num(x) + " m (I = " +
                                    num(I) + "); give a phi column");
    }
    // u = ∫ γ̇ dz from the first node (trapezoid on the half grid), for the output only.
    if (k > 0) m.u[k] = m.u[k - 1] + 0.5 * (zh[k] - zh[k - 1]) * (m.gammadot[k] + m.gammadot[k - 1]);
  }
  m.gz = s.gz;
  m.diagnostics = {{"nodes", static_cast<long>(n)}};
  return m;
}

}  // namespace detail
}  // namespace segflux::scenes
