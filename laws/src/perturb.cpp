// LawPerturbation (perturb.hpp): the blocks of coordinates and the law at ξ.
//
// Eigen-directions. A covariance C (rheology: the parameters the form uses; a fit: its
// parameters) is decomposed as its correlation matrix, R = S⁻¹ C S⁻¹ with S = diag(√C_ii)
// (parameters with C_ii = 0 left out), R = Σ λ_k v_k v_kᵀ (Eigen's SelfAdjointEigenSolver),
// and each direction with λ_k > kEigenTol λ_max becomes one coordinate with the step
// d_k = S v_k √λ_k, so θ = θ₀ + Σ ξ_k d_k has covariance Σ d_k d_kᵀ = C (up to the dropped
// directions, which carry less than kEigenTol of the largest variance). Working on R, not
// on C, keeps the threshold independent of the parameters' units (μ_c ~ 1e-3, a fit's
// curvature ~ 40 in the default law). Directions are numbered from 1 by decreasing λ, and
// v_k's sign is fixed so that its largest component is positive (the names stay the same
// from run to run).
//
// The default law's F and G rows at R = 4 are sampled from their chosen fits (their node
// standard errors are the fits' stderr_at: the same error, already counted), so a row with
// a chosen fit contributes the fit's directions and none of its nodes.
//
// At ξ = 0 the law is bit-identical to the base: every perturbed number is written as
// base + (shift), and every shift is exactly 0 there (θ₀ + 0·d, value·exp(0),
// value + fit(p₀) − fit(p₀), value + (1/φ₀ − 1/φ₀) for an exact R = 1 row).
#include "segflux/laws/perturb.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace segflux::laws {
namespace {

/// Directions whose eigenvalue of the correlation matrix is below this fraction of the
/// largest are numerically zero (a correlation matrix of n ≤ 6 parameters computed as
/// (JᵀWJ)⁻¹ is accurate to ~1e-13 of its largest eigenvalue).
constexpr double kEigenTol = 1e-10;
/// Relative tolerance of "this fit describes that row" (as Table's ratio tolerance).
constexpr double kRatioTol = 1e-9;

std::string num(double v) {  // shortest text that reads back as v, then at most 6 digits
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  return std::string(buf, r.ptr);
}

const char* const kRheologyNames[6] = {"mu_c", "b", "mu_2", "I_0", "phi_c", "a_phi"};

std::vector<double> rheology_params(const Rheology& r) {
  return {r.mu_c, r.b, r.mu_2, r.I_0, r.phi_c, r.a_phi};
}

void set_rheology_params(Rheology& r, const std::vector<double>& p) {
  r.mu_c = p[0];
  r.b = p[1];
  r.mu_2 = p[2];
  r.I_0 = p[3];
  r.phi_c = p[4];
  r.a_phi = p[5];
}

/// Indices (into the 6 parameters) a form uses.
std::vector<int> used_rheology_params(RheologyForm f) {
  if (f == RheologyForm::jop) return {0, 2, 3, 4, 5};
  return {0, 1, 4, 5};
}

struct Direction {
  std::vector<double> step;  // d_k, in the full parameter vector of the block
  int main = 0;              // index of the largest component of v_k
};

/// The directions of the covariance `cov` (n × n, row-major) restricted to `use`.
std::vector<Direction> directions(const std::vector<double>& cov, std::size_t n, const std::vector<int>& use) {
  std::vector<int> idx;
  for (int i : use)
    if (cov[static_cast<std::size_t>(i) * n + static_cast<std::size_t>(i)] > 0.0) idx.push_back(i);
  std::vector<Direction> out;
  if (idx.empty()) return out;
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  Eigen::VectorXd s(m);
  for (Eigen::Index a = 0; a < m; ++a) s(a) = std::sqrt(cov[static_cast<std::size_t>(idx[a]) * (n + 1)]);
  Eigen::MatrixXd R(m, m);
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b < m; ++b) {
      // symmetrised: validate() allows a relative asymmetry of round-off size
      const double c = 0.5 * (cov[static_cast<std::size_t>(idx[a]) * n + static_cast<std::size_t>(idx[b])] +
                              cov[static_cast<std::size_t>(idx[b]) * n + static_cast<std::size_t>(idx[a])]);
      R(a, b) = c / (s(a) * s(b));
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(R);
  if (es.info() != Eigen::Success) throw std::invalid_argument("eigen-decomposition of a covariance failed");
  const Eigen::VectorXd& lam = es.eigenvalues();  // increasing
  const double lmax = lam(m - 1);
  for (Eigen::Index k = m - 1; k >= 0; --k) {
    if (!(lam(k) > kEigenTol * lmax)) break;
    Eigen::VectorXd v = es.eigenvectors().col(k);
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v(imax) < 0) v = -v;
    Direction d;
    d.step.assign(n, 0.0);
    for (Eigen::Index a = 0; a < m; ++a) d.step[static_cast<std::size_t>(idx[a])] = s(a) * v(a) * std::sqrt(lam(k));
    d.main = idx[imax];
    out.push_back(std::move(d));
  }
  return out;
}

std::optional<Table>& table_of(LawSet& s, const std::string& name) {
  if (name == "F") return s.F;
  if (name == "G") return s.G;
  if (name == "drag") return s.drag;
  return s.diffusivity;
}

const std::optional<Table>& table_of(const LawSet& s, const std::string& name) {
  if (name == "F") return s.F;
  if (name == "G") return s.G;
  if (name == "drag") return s.drag;
  return s.diffusivity;
}

bool same_ratio(double a, double b) { return std::abs(a - b) <= kRatioTol * std::max(std::abs(a), std::abs(b)); }

}  // namespace

LawPerturbation::LawPerturbation(const LawSet& base, const std::vector<std::string>& tables) : base_(base) {
  for (const std::string& t : tables)
    if (t != "F" && t != "G" && t != "drag" && t != "diffusivity")
      throw std::invalid_argument("LawPerturbation: unknown table name \"" + t + "\" (known: F, G, drag, diffusivity)");
  // Rheology: the full covariance, or the standard errors as independent.
  std::vector<double> cov = base_.rheology.covariance;
  if (cov.empty()) {
    const double err[6] = {base_.rheology.mu_c_err, base_.rheology.b_err,     base_.rheology.mu_2_err,
                           base_.rheology.I_0_err,  base_.rheology.phi_c_err, base_.rheology.a_phi_err};
    cov.assign(36, 0.0);
    for (int i = 0; i < 6; ++i) cov[static_cast<std::size_t>(i) * 7] = std::isfinite(err[i]) ? err[i] * err[i] : 0.0;
  }
  if (cov.size() != 36)
    throw std::invalid_argument("rheology: covariance has " + std::to_string(cov.size()) + " values, expected 36");
  int k = 0;
  for (Direction& d : directions(cov, 6, used_rheology_params(base_.rheology.form))) {
    sources_.push_back({"rheology", "rheology direction " + std::to_string(++k) + " (mainly " +
                                        kRheologyNames[d.main] + ")"});
    rheology_steps_.push_back(std::move(d.step));
    Coordinate c;
    c.kind = Kind::rheology;
    c.step = rheology_steps_.size() - 1;
    coordinates_.push_back(c);
  }

  for (const char* name : {"F", "G", "drag", "diffusivity"}) {
    if (std::find(tables.begin(), tables.end(), name) == tables.end()) continue;
    const std::optional<Table>& t = table_of(base_, name);
    if (!t) continue;
    const bool force = std::string(name) == "F" || std::string(name) == "G";
    const std::size_t nx = t->x().size();
    for (std::size_t r = 0; r < t->ratios().size(); ++r) {
      const double ratio = t->ratios()[r];
      // An exact R = 1 row of F or G is a sample of the rheology's constraint, not a measurement.
      if (force && base_.exact_unit_ratio && is_unit_ratio(ratio)) continue;
      bool fitted = false;
      if (force)
        for (std::size_t f = 0; f < base_.fits.size(); ++f) {
          const SmoothFit& fit = base_.fits[f];
          if (!fit.chosen || fit.table != name || !same_ratio(fit.ratio, ratio)) continue;
          fitted = true;
          const std::size_t np = fit.params.size();
          std::vector<int> all(np);
          for (std::size_t i = 0; i < np; ++i) all[i] = static_cast<int>(i);
          int j = 0;
          for (Direction& d : directions(fit.covariance, np, all)) {
            sources_.push_back({name, std::string(name) + " R=" + num(ratio) + " " + to_string(fit.form) +
                                          " direction " + std::to_string(++j) + " (mainly " +
                                          smooth_param_names(fit.form)[static_cast<std::size_t>(d.main)] + ")"});
            fit_steps_.push_back(std::move(d.step));
            Coordinate c;
            c.kind = Kind::fit;
            c.table = name;
            c.fit = f;
            c.row = r;
            c.step = fit_steps_.size() - 1;
            coordinates_.push_back(c);
          }
          break;
        }
      if (fitted) continue;
      for (std::size_t i = 0; i < nx; ++i) {
        const std::size_t node = r * nx + i;
        const double se = t->stderrs()[node];
        if (!(std::isfinite(se) && se > 0.0)) continue;
        const double value = t->values()[node];
        if (!force && !(value > 0.0))
          throw std::invalid_argument("table " + std::string(name) + ": value[ratio " + num(ratio) + ", " +
                                      t->x_name() + " " + num(t->x()[i]) + "] = " + num(value) +
                                      ": a log-normal error needs a value > 0");
        sources_.push_back({name, std::string(name) + " R=" + num(ratio) + " " + t->x_name() + "=" + num(t->x()[i])});
        Coordinate c;
        c.kind = force ? Kind::node_shift : Kind::node_scale;
        c.table = name;
        c.row = r;
        c.node = node;
        c.sigma = force ? se : se / value;
        coordinates_.push_back(c);
      }
    }
  }
}

LawSet LawPerturbation::at(const std::vector<double>& xi) const {
  if (xi.size() != sources_.size())
    throw std::invalid_argument("LawPerturbation::at: " + std::to_string(xi.size()) + " coordinates given, the law has " +
                                std::to_string(sources_.size()) + " error sources");
  LawSet s = base_;
  // Rheology.
  std::vector<double> theta = rheology_params(base_.rheology);
  std::size_t kr = 0;
  for (std::size_t k = 0; k < xi.size(); ++k) {
    if (coordinates_[k].kind != Kind::rheology) continue;
    for (std::size_t i = 0; i < 6; ++i) theta[i] += xi[k] * rheology_steps_[kr][i];
    ++kr;
  }
  set_rheology_params(s.rheology, theta);
  try {
    s.rheology.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("perturbed law: ") + e.what());
  }

  // Tables: the new node values, then one Table per table that changed.
  for (const char* name : {"F", "G", "drag", "diffusivity"}) {
    const std::optional<Table>& t = table_of(base_, name);
    if (!t) continue;
    std::vector<double> v = t->values();
    bool changed = false;
    const std::size_t nx = t->x().size();
    const bool force = std::string(name) == "F" || std::string(name) == "G";
    // Fitted rows: base + fit(p) − fit(p₀) at the nodes; the fit itself gets p.
    for (std::size_t f = 0; f < base_.fits.size(); ++f) {
      const SmoothFit& fit = base_.fits[f];
      std::vector<double> p = fit.params;
      std::size_t row = 0;
      bool any = false;
      for (std::size_t k = 0; k < xi.size(); ++k) {
        const Coordinate& c = coordinates_[k];
        if (c.kind != Kind::fit || c.fit != f) continue;
        for (std::size_t i = 0; i < p.size(); ++i) p[i] += xi[k] * fit_steps_[c.step][i];
        row = c.row;
        any = true;
      }
      if (!any || fit.table != name) continue;
      if (fit.form == SmoothForm::gfp_exp && !(p[2] > 0.0))
        throw std::invalid_argument("perturbed law: smooth fit " + fit.table + " at R = " + num(fit.ratio) +
                                    " (gfp_exp): lambda = " + num(p[2]) + " must be > 0");
      for (std::size_t i = 0; i < nx; ++i) {
        const double x = t->x()[i];
        v[row * nx + i] += smooth_eval(fit.form, fit.x_ref, p, x) - smooth_eval(fit.form, fit.x_ref, fit.params, x);
      }
      s.fits[f].params = p;
      changed = true;
    }
    // Independent nodes.
    for (std::size_t k = 0; k < xi.size(); ++k) {
      const Coordinate& c = coordinates_[k];
      if ((c.kind != Kind::node_shift && c.kind != Kind::node_scale) || c.table != name) continue;
      if (c.kind == Kind::node_shift) v[c.node] += xi[k] * c.sigma;
      else v[c.node] *= std::exp(xi[k] * c.sigma);
      changed = true;
    }
    // Exact R = 1 rows of F follow the rheology (G's stay 0): base + 1/φ(μ) − 1/φ₀(μ).
    if (force && base_.exact_unit_ratio && std::string(name) == "F" && kr > 0)
      for (std::size_t r = 0; r < t->ratios().size(); ++r) {
        if (!is_unit_ratio(t->ratios()[r])) continue;
        for (std::size_t i = 0; i < nx; ++i) {
          const double mu = t->x()[i];
          try {
            v[r * nx + i] += 1.0 / s.rheology.phi_of_mu(mu) - 1.0 / base_.rheology.phi_of_mu(mu);
          } catch (const std::exception& e) {
            throw std::invalid_argument(std::string("perturbed law: F(mu, 1) = 1/phi(mu) at mu = ") + num(mu) +
                                        ": " + e.what());
          }
        }
        changed = true;
      }
    if (!changed) continue;
    try {
      table_of(s, name) = Table(t->name(), t->x_name(), t->x(), t->ratios(), std::move(v), t->stderrs(), t->counts(),
                                t->ratio_interpolation(), t->ratio_independent());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("perturbed law: ") + e.what());
    }
  }
  return s;
}

std::vector<double> LawPerturbation::draw(std::mt19937_64& rng) const {
  std::vector<double> xi(sources_.size());
  for (double& x : xi) {
    std::normal_distribution<double> n(0.0, 1.0);  // a fresh one per value: no state carried between draws
    x = n(rng);
  }
  return xi;
}

}  // namespace segflux::laws
