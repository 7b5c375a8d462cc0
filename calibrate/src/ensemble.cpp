#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "segflux/calibrate/fits.hpp"

namespace segflux::calibrate {

std::string ensemble_key(const toml::table& config, int intruder) {
  toml::table c = config;
  c.erase("seed");
  c.erase("threads");
  std::ostringstream os;
  os << c << "\n#intruder " << intruder;
  return os.str();
}

GroupMean group_mean(const std::vector<double>& y, const std::vector<double>& err) {
  GroupMean g;
  double sw = 0, swy = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!(std::isfinite(y[i]) && std::isfinite(err[i]) && err[i] > 0)) continue;
    const double w = 1.0 / (err[i] * err[i]);
    sw += w, swy += w * y[i], ++g.n;
  }
  if (g.n == 0) return g;
  g.mean = swy / sw;
  g.err_internal = 1.0 / std::sqrt(sw);
  g.err = g.err_internal;
  if (g.n >= 2) {
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      if (!(std::isfinite(y[i]) && std::isfinite(err[i]) && err[i] > 0)) continue;
      s += (y[i] - g.mean) * (y[i] - g.mean) / (err[i] * err[i]);
    }
    g.err_external = std::sqrt(s / ((g.n - 1) * sw));
    g.err = std::max(g.err_internal, g.err_external);
  }
  return g;
}

EnsembleStats ensemble_stats(const std::vector<EnsembleMember>& members) {
  std::map<std::string, std::vector<const EnsembleMember*>> groups;
  for (const auto& m : members)
    if (std::isfinite(m.y) && std::isfinite(m.err) && m.err > 0) groups[m.group].push_back(&m);
  EnsembleStats s;
  for (const auto& [key, v] : groups) {
    if (v.size() < 2) continue;
    double sw = 0, swy = 0;
    for (const auto* m : v) sw += 1 / (m->err * m->err), swy += m->y / (m->err * m->err);
    const double mean = swy / sw;
    for (const auto* m : v) s.chi2 += (m->y - mean) * (m->y - mean) / (m->err * m->err);
    s.dof += static_cast<int>(v.size()) - 1;
    s.members += static_cast<int>(v.size());
    ++s.groups;
  }
  if (s.dof > 0) {
    const double q = std::sqrt(s.chi2 / s.dof);
    s.r = std::max(1.0, q);
    s.r_err = q / std::sqrt(2.0 * s.dof);
  }
  return s;
}

}  // namespace segflux::calibrate
