// The built-in LawSets (default: the embedded DEM calibration; paper: GFP 2016) and LawSet::require.
//
// paper_law_set():
//
// F and G (GFP 2016, eq. 3.3 and figs. 4, 6):
//   R = 4: F = 2.4 + 0.73 exp(−(μ − μ_c)/0.051), G = −(2 + 5.5 exp(−(μ − μ_c)/0.076)), μ_c = 0.28
//          (the paper's fits, §3, for d_c = 4d);
//   R = 1: F = 1/φ(μ), G = 0 (exact: an intruder identical to the bulk feels
//          only buoyancy, §3 fig. 6), φ(μ) from the provisional rheology. The
//          law set has exact_unit_ratio = true, so LawSet::F_at/G_at evaluate
//          these formulas themselves at R = 1; the R = 1 rows are their samples
//          (for Table users and the law file).
// Nothing else: RatioInterpolation::none, so R = 2 is an error listing 1 and 4.
// Fig. 6 shows an extremum of the force near R ≈ 2, so interpolating between
// R = 1 and R = 4 would invent physics the paper does not support.
//
// μ grid: uniform from μ_c = 0.28 to 0.55. The fits are measured in the dense
// regime 4e-3 < I < 0.25 (φ > 0.74, §2); with the provisional linear rheology
// μ(I = 0.25) = 0.28 + 1.1·0.25 = 0.555, so 0.55 (I ≈ 0.245) is the edge of the
// dense regime rounded inwards. Below μ_c the local rheology has no flow and the
// law is not valid: μ < 0.28 is out of range. kMuNodes nodes make PCHIP
// reproduce the formulas to better than 1e-6 relative everywhere (measured
// max 7.6e-8 relative for F and G at R = 4, 1.6e-11 for F at R = 1, with 271 nodes; tested in tests/laws/test_law_set.cpp).
// The F and G nodes are sampled formulas, not measurements: stderr NaN, count 0.
//
// Drag and diffusivity are PROVISIONAL placeholders (see kProvisionalDragCd,
// kProvisionalDiffusivityA in law_set.hpp), tabulated on I ∈ [0, 0.25] (the
// dense regime of the paper), ratio-independent, stderr NaN, count 0.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "segflux/laws/law_set.hpp"
#include "default_law_image.hpp"

#ifndef SEGFLUX_VERSION
#define SEGFLUX_VERSION "unknown"
#endif

namespace segflux::laws {
namespace {

constexpr double kMuC = 0.28;
constexpr double kUnitRatioTol = 1e-12;  // is_unit_ratio

std::string num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}
constexpr double kMuMax = 0.55;
constexpr int kMuNodes = 271;  // step 1e-3
constexpr double kIMax = 0.25;
constexpr int kINodes = 26;    // step 0.01; the placeholders are constant, any grid is exact

std::vector<double> uniform_grid(double a, double b, int n) {
  std::vector<double> g(n);
  for (int i = 0; i < n; ++i) g[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1);
  g.back() = b;
  return g;
}

LawSet make_paper() {
  LawSet s;
  s.rheology = Rheology{};  // linear, μ_c = 0.28, b = 1.1, φ_c = 0.82, a_φ = 0.31 (rheology.hpp)
  s.rheology.validate();

  const std::vector<double> mu = uniform_grid(kMuC, kMuMax, kMuNodes);
  const std::size_t n = mu.size();
  std::vector<double> F(2 * n), G(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    F[i] = 1.0 / s.rheology.phi_of_mu(mu[i]);  // R = 1
    G[i] = 0.0;
    F[n + i] = 2.4 + 0.73 * std::exp(-(mu[i] - kMuC) / 0.051);  // R = 4
    G[n + i] = -(2.0 + 5.5 * std::exp(-(mu[i] - kMuC) / 0.076));
  }
  const std::vector<double> nan2(2 * n, std::nan(""));
  const std::vector<int> zero2(2 * n, 0);
  s.F = Table("F", "mu", mu, {1.0, 4.0}, F, nan2, zero2, RatioInterpolation::none);
  s.G = Table("G", "mu", mu, {1.0, 4.0}, G, nan2, zero2, RatioInterpolation::none);

  const std::vector<double> I = uniform_grid(0.0, kIMax, kINodes);
  const std::vector<double> nan1(I.size(), std::nan(""));
  const std::vector<int> zero1(I.size(), 0);
  s.drag = Table("drag", "I", I, {1.0}, std::vector<double>(I.size(), kProvisionalDragCd), nan1, zero1,
                 RatioInterpolation::none, true);
  s.diffusivity = Table("diffusivity", "I", I, {1.0}, std::vector<double>(I.size(), kProvisionalDiffusivityA),
                        nan1, zero1, RatioInterpolation::none, true);

  s.exact_unit_ratio = true;  // F(mu, 1) = 1/phi(mu), G(mu, 1) = 0 from the rheology, not the R = 1 rows
  s.provisional = true;
  s.provisional_parts =
      "rheology: linear 2D fit mu_c = 0.28, phi_c = 0.82 (GFP 2016), b = 1.1, a_phi = 0.31 (da Cruz et al. 2005), "
      "not calibrated on this DEM; F(mu, 1) = 1/phi(mu) inherits it; "
      "drag: C_d = 3*pi constant placeholder (Stokes-like drag in dense shear after Tripathi & Khakhar 2011, 3D), "
      "not a 2D calibration; diffusivity: a = 0.04 constant placeholder (dense-shear self-diffusivity "
      "0.01-0.1 gammadot d^2, Utter & Behringer 2004, 2D), not calibrated. "
      "F, G at R = 4 are the published fits of GFP 2016.";
  s.provenance.source =
      "built-in: GFP 2016 fits at R = 4, exact constraints at R = 1, provisional rheology, drag, diffusivity";
  s.provenance.command = "segflux::laws::paper_law_set()";
  s.provenance.version = SEGFLUX_VERSION;
  s.provenance.date = "";  // built into the library, not produced by a run
  return s;
}

}  // namespace

const Table& LawSet::require(const std::string& name) const {
  const std::string src = provenance.source.empty() ? std::string("(no source)") : provenance.source;
  const std::optional<Table>* t = nullptr;
  if (name == "F") t = &F;
  else if (name == "G") t = &G;
  else if (name == "drag") t = &drag;
  else if (name == "diffusivity") t = &diffusivity;
  else
    throw std::invalid_argument("law set " + src + ": unknown table name \"" + name +
                                "\" (known: F, G, drag, diffusivity)");
  if (!t->has_value()) throw std::runtime_error("law set " + src + " has no " + name + " table");
  return **t;
}

bool is_unit_ratio(double ratio) { return std::abs(ratio - 1.0) <= kUnitRatioTol; }

bool LawSet::exact_at(double ratio) const { return exact_unit_ratio && is_unit_ratio(ratio); }

namespace {

// μ for the exact R = 1 path of table t (see LawSet::F_at): the table's μ range,
// with the error/clamp policy of a table row.
double exact_mu(const Table& t, double mu, double ratio, OutOfRange policy) {
  const std::string F_or_G = t.name() == "G" ? "G(mu, 1) = 0" : "F(mu, 1) = 1/phi(mu)";
  if (std::isnan(mu))
    throw OutOfRangeError("table " + t.name() + ": " + t.x_name() + " is NaN (R = " + num(ratio) + ", exact " +
                          F_or_G + ")");
  if (mu >= t.x_min() && mu <= t.x_max()) return mu;
  if (policy == OutOfRange::clamp) return mu < t.x_min() ? t.x_min() : t.x_max();
  throw OutOfRangeError("table " + t.name() + ": " + t.x_name() + " = " + num(mu) +
                        " is outside the calibrated range [" + num(t.x_min()) + ", " + num(t.x_max()) +
                        "] at R = " + num(ratio) + " (the exact " + F_or_G +
                        " holds over the table's range; policy 'error', use 'clamp' to evaluate at the edge)");
}

}  // namespace

double LawSet::F_at(double mu, double ratio, OutOfRange policy) const {
  const Table& t = require("F");
  if (!exact_at(ratio)) return t(mu, ratio, policy);
  return 1.0 / rheology.phi_of_mu(exact_mu(t, mu, ratio, policy));
}

double LawSet::G_at(double mu, double ratio, OutOfRange policy) const {
  const Table& t = require("G");
  if (!exact_at(ratio)) return t(mu, ratio, policy);
  (void)exact_mu(t, mu, ratio, policy);
  return 0.0;
}

const LawSet& paper_law_set() {
  static const LawSet s = make_paper();  // thread-safe initialisation (C++11 magic static)
  return s;
}

const LawSet& default_law_set() {
  static const LawSet s = [] {
    LawSet l = read_law_image(detail::kDefaultLawImage, detail::kDefaultLawImageSize, "built-in default_laws.h5");
    l.provenance.source = "built-in (laws/data/default_laws.h5): " + l.provenance.source;
    return l;
  }();
  return s;
}

LawSet load_law_set(const std::string& name) {
  if (name == "builtin:default") return default_law_set();
  if (name == "builtin:paper") return paper_law_set();
  if (is_builtin_law_name(name))
    throw std::invalid_argument("law set \"" + name + "\": unknown built-in (known: builtin:default, builtin:paper)");
  return read_law_file(name);
}

}  // namespace segflux::laws
