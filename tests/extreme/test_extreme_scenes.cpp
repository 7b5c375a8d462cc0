// Issue 4's stiff and extreme cases through the whole pipeline: a scene
// (flux::build_scene) evaluates the laws (laws::LawSet, eq. 3.3 + drag +
// diffusivity) into a solvers::Problem, which the steady and transient solvers
// then solve. The solver-only extremes (synthetic w, D) are in
// tests/solvers/test_extreme.cpp; here every w and D comes from a real scene.
//
// Each case checks: no NaN, c ≥ 0, relative mass drift ≤ 1e-12, and the answer
// against an independent value:
//   * the face Péclet numbers Pe_f = w_f Δ_f / D_f against the closed form
//       w/D = F_net / (C_d a μ P d²),
//       F_net = −(π d_c²/4)(F ∂P/∂z + G ∂|τ|/∂z) + ρ (π d_c²/4) g_z      (DESIGN.md)
//     with F and G from the paper's formulas (GFP 2016 §3) or the synthetic
//     table's generating function, never from the Table under test; for the
//     chute also μ, φ, P analytic (P = ρφ g cosθ (h − z), μ = tanθ);
//   * the steady solver's ln c_{i+1} − ln c_i, which must equal Pe_f exactly
//     for the Scharfetter–Gummel flux (solvers/steady.hpp);
//   * a long transient (implicit, CVODE) against the steady state: two methods.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "segflux/flux/scene.hpp"
#include "segflux/laws/law_set.hpp"
#include "segflux/solvers/steady.hpp"
#include "segflux/solvers/transient.hpp"

namespace flux = segflux::flux;
namespace laws = segflux::laws;
namespace solvers = segflux::solvers;

namespace {

constexpr double kMuC = 0.28;  // GFP 2016 §2
// The paper's fits at d_c = 4d (GFP 2016 §3), written out again here so that
// the check does not go through the law set's tables.
double F4(double mu) { return 2.4 + 0.73 * std::exp(-(mu - kMuC) / 0.051); }
double G4(double mu) { return -(2.0 + 5.5 * std::exp(-(mu - kMuC) / 0.076)); }

double area(double dc) { return std::numbers::pi * dc * dc / 4.0; }

// w/D × Δ from local state (DESIGN.md "Segregation velocity and flux").
double pe_formula(const flux::Grain& g, double F, double G, double mu, double P, double dPdz, double dabstau_dz,
                  double gz, double dz) {
  const double A = area(g.dc);
  const double F_net = -A * (F * dPdz + G * dabstau_dz) + g.rho * A * gz;
  return F_net * dz / (laws::kProvisionalDragCd * laws::kProvisionalDiffusivityA * mu * P * g.d * g.d);
}

// Face Péclet numbers of the problem (interior face j between cells j and j+1).
std::vector<double> face_pe(const solvers::Problem& p) {
  const std::vector<double> zc = p.centres();
  std::vector<double> pe(p.w.size());
  for (std::size_t j = 0; j < pe.size(); ++j) pe[j] = p.D[j] > 0 ? p.w[j] * (zc[j + 1] - zc[j]) / p.D[j] : 0.0;
  return pe;
}

std::vector<double> centre_gaps(const solvers::Problem& p) {
  const std::vector<double> zc = p.centres();
  std::vector<double> g(zc.size() - 1);
  for (std::size_t j = 0; j < g.size(); ++j) g[j] = zc[j + 1] - zc[j];
  return g;
}

double rel_l1(const solvers::Problem& p, const std::vector<double>& a, const std::vector<double>& b) {
  const std::vector<double> h = p.widths();
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += std::fabs(a[i] - b[i]) * h[i];
    den += std::fabs(b[i]) * h[i];
  }
  return num / den;
}

// No NaN, c ≥ 0, mass of c equal to m0 to 1e-12 relative (computed here, not
// taken from the solver's own report).
void expect_sane(const solvers::Problem& p, const std::vector<double>& c, double m0, const std::string& what) {
  ASSERT_EQ(c.size(), p.cells()) << what;
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_TRUE(std::isfinite(c[i])) << what << ": c[" << i << "] = " << c[i];
    ASSERT_GE(c[i], 0.0) << what << ": c[" << i << "]";
  }
  EXPECT_LE(std::fabs(solvers::mass(p, c) - m0) / m0, 1e-12) << what;
}

// ln c_{i+1} − ln c_i of the steady state against the expected face Péclet
// numbers; the round-off of a difference of two logs of size L is ~ eps·L.
void expect_log_steps(const solvers::SteadyResult& s, const std::vector<double>& pe, double rtol,
                      const std::string& what) {
  double L = 0;
  for (double v : s.log_c) L = std::max(L, std::fabs(v));
  for (std::size_t j = 0; j < pe.size(); ++j) {
    const double d = s.log_c[j + 1] - s.log_c[j];
    EXPECT_NEAR(d, pe[j], rtol * std::fabs(pe[j]) + 8 * std::numeric_limits<double>::epsilon() * (1 + L))
        << what << ": face " << j + 1;
  }
}

struct Outcome {
  bool refused = false;
  std::string message;
  solvers::TransientResult r;
  double wall_s = 0;
};

Outcome run(const solvers::Problem& p, const std::vector<double>& c0, const std::string& m, double t_end,
            double rtol = 1e-8, double atol = 1e-14, double max_wall_s = 3.0) {
  solvers::TransientOptions opt;
  opt.t_end = t_end;
  opt.rtol = rtol;
  opt.atol = atol;
  opt.max_wall_s = max_wall_s;  // keeps the suite fast: a slow explicit run refuses instead
  Outcome o;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    o.r = solvers::integrate(p, c0, m, opt);
  } catch (const solvers::SolverError& e) {
    o.refused = true;
    o.message = e.what();
  }
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

bool names_limit(const std::string& msg) {
  return (msg.find("dz^2/(2D)") != std::string::npos || msg.find("CFL") != std::string::npos) &&
         msg.find("\"implicit\"") != std::string::npos;
}

// The transient from c0 to t_end against the steady state of the same problem.
void expect_transient_reaches_steady(const solvers::Problem& p, const std::vector<double>& c0,
                                     const std::string& m, double t_end, double tol, const std::string& what) {
  const Outcome o = run(p, c0, m, t_end);
  ASSERT_FALSE(o.refused) << what << " " << m << ": " << o.message;
  expect_sane(p, o.r.c, solvers::mass(p, c0), what + " " + m);
  const solvers::SteadyResult s = solvers::solve_steady(p, c0);
  EXPECT_LT(rel_l1(p, o.r.c, s.c), tol) << what << " " << m;
}

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double min_positive(const std::vector<double>& v) {
  double m = std::numeric_limits<double>::infinity();
  for (double x : v)
    if (x > 0) m = std::min(m, x);
  return m;
}

flux::SceneSpec chute_spec(double eps, int cells) {
  flux::SceneSpec s;
  s.name = "chute";
  flux::Chute c;
  c.theta_deg = std::atan(kMuC * (1.0 + eps)) * 180.0 / std::numbers::pi;
  s.params = c;
  s.cells = cells;
  return s;
}

// Analytic chute (DESIGN.md "Scenes"): μ = tanθ, I = (μ − μ_c)/b, φ = φ_c − a_φ I,
// P = ρφ g cosθ (h − z); ∂P/∂z = −ρφ g cosθ, ∂|τ|/∂z = μ ∂P/∂z, g_z = −g cosθ, so
// w/D = K/(h − z), K = (π d_c²/4)[φ(F + Gμ) − 1] / (C_d a μ φ d²): c ∝ (h − z)^(−K).
std::vector<double> chute_pe_analytic(const flux::SceneSpec& spec, const solvers::Problem& p) {
  const auto& c = std::get<flux::Chute>(spec.params);
  const laws::Rheology rh;  // the built-in linear rheology (rheology.hpp)
  const double th = c.theta_deg * std::numbers::pi / 180.0;
  const double mu = std::tan(th);
  const double phi = rh.phi_c - rh.a_phi * (mu - rh.mu_c) / rh.b;
  const flux::Grain& g = spec.grain;
  const std::vector<double> dz = centre_gaps(p);
  std::vector<double> pe(dz.size());
  for (std::size_t j = 0; j < pe.size(); ++j) {
    const double zf = p.faces[j + 1];
    const double P = g.rho * phi * c.g * std::cos(th) * (c.h - zf);
    const double dPdz = -g.rho * phi * c.g * std::cos(th);
    pe[j] = pe_formula(g, F4(mu), G4(mu), mu, P, dPdz, mu * dPdz, -c.g * std::cos(th), dz[j]);
  }
  return pe;
}

// Plane shear with vertical gravity: ∂|τ|/∂z = 0, ∂P/∂z = ρφ g_z at each face.
std::vector<double> plane_shear_pe(const flux::SceneSpec& spec, const flux::SceneResult& r,
                                   double (*F)(double mu, double R)) {
  const auto& ps = std::get<flux::PlaneShear>(spec.params);
  const std::vector<double> dz = centre_gaps(r.problem);
  std::vector<double> pe(dz.size());
  for (std::size_t j = 0; j < pe.size(); ++j) {
    const auto& f = r.faces;
    pe[j] = pe_formula(spec.grain, F(f.mu[j], spec.grain.ratio()), 0.0, f.mu[j], f.P[j],
                       spec.grain.rho * f.phi[j] * ps.gz, 0.0, ps.gz, dz[j]);
  }
  return pe;
}

double F4_of(double mu, double) { return F4(mu); }

}  // namespace

// μ → μ_c from above: tanθ = μ_c(1 + ε). The exponential terms of F and G are
// at their largest, I → 0 and γ̇, D, w → 0 together; w/D stays finite, so the
// steady profile is the same power law, and the time to reach it grows like 1/ε.
TEST(ExtremeScene, ChuteApproachingMuC) {
  for (double eps : {1e-2, 1e-4, 1e-6, 1e-8}) {
    const std::string what = "chute eps = " + std::to_string(eps);
    const flux::SceneSpec spec = chute_spec(eps, 200);
    const flux::SceneResult r = flux::build_scene(spec, laws::default_law_set());
    const solvers::Problem& p = r.problem;
    const std::vector<double> pe = chute_pe_analytic(spec, p), got = face_pe(p);
    for (std::size_t j = 0; j < pe.size(); ++j) EXPECT_NEAR(got[j], pe[j], 1e-6 * std::fabs(pe[j])) << what << " face " << j;
    const std::vector<double> c0(p.cells(), 1.0);
    const double m0 = solvers::mass(p, c0);
    const solvers::SteadyResult s = solvers::solve_steady(p, c0);
    expect_sane(p, s.c, m0, what + " steady");
    expect_log_steps(s, pe, 1e-6, what);
    // Long time (t → ∞ in units of the slowest diffusion time h²/D_min).
    const double t_end = 1e3 * 0.03 * 0.03 / min_positive(p.D);
    for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, what);
  }
}

// A plane shear with vertical gravity whose bottom approaches the plug: with
// g_x = 0, τ is uniform and μ = τ/P is smallest at the bottom; lowering V
// brings μ(0) down to μ_c (found here by bisection on V: the largest V with a
// plug cell), then below it, where a plug (γ̇ = D = w = 0) covers the bottom.
// Pe against the formula with F from the paper wherever the grid flows.
namespace {
flux::SceneSpec plane_shear_spec(double V, int cells) {
  flux::SceneSpec spec;
  flux::PlaneShear ps;
  ps.V = V;
  spec.params = ps;
  spec.cells = cells;
  return spec;
}
}  // namespace

TEST(ExtremeScene, PlaneShearBottomApproachingPlug) {
  double lo = 0.5, hi = 2.5;  // plug at lo, none at hi (checked)
  auto plugged = [](double V) {
    return flux::build_scene(plane_shear_spec(V, 200), laws::default_law_set()).diagnostic("plug_cells") > 0;
  };
  ASSERT_TRUE(plugged(lo));
  ASSERT_FALSE(plugged(hi));
  for (int it = 0; it < 40; ++it) (plugged(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
  double prev_gap = std::numeric_limits<double>::infinity();
  for (double eta : {1e-1, 1e-3, 1e-6, 1e-9, -0.3}) {
    const double V = hi * (1.0 + eta);
    const std::string what = "plane shear V = V_c(1 + " + std::to_string(eta) + ")";
    const flux::SceneSpec spec = plane_shear_spec(V, 200);
    const flux::SceneResult r = flux::build_scene(spec, laws::default_law_set());
    const double mu_min = *std::min_element(r.cells.mu.begin(), r.cells.mu.end());
    const solvers::Problem& p = r.problem;
    if (eta > 0) {
      EXPECT_EQ(r.diagnostic("plug_cells"), 0) << what;
      EXPECT_GT(mu_min, kMuC) << what;
      EXPECT_LT(mu_min - kMuC, prev_gap) << what;  // approaches μ_c as V decreases
      prev_gap = mu_min - kMuC;
    } else {
      EXPECT_GT(r.diagnostic("plug_cells"), 10) << what;
    }
    const std::vector<double> pe = plane_shear_pe(spec, r, F4_of), got = face_pe(p);
    for (std::size_t j = 0; j < pe.size(); ++j) {
      if (r.faces.gammadot[j] == 0.0) {  // plug face: no exchange at all
        EXPECT_EQ(p.w[j], 0.0) << what << " face " << j;
        EXPECT_EQ(p.D[j], 0.0) << what << " face " << j;
        continue;
      }
      EXPECT_NEAR(got[j], pe[j], 1e-6 * std::fabs(pe[j])) << what << " face " << j;
    }
    std::vector<double> c0;
    for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::cos(100.0 * z));
    const solvers::SteadyResult s = solvers::solve_steady(p, c0);
    expect_sane(p, s.c, solvers::mass(p, c0), what + " steady");
    if (eta > 0) {
      expect_log_steps(s, pe, 1e-6, what);
    } else {
      for (std::size_t i = 0; i + 1 < p.cells(); ++i)
        if (i > 0 && p.D[i - 1] == 0.0 && p.D[i] == 0.0) EXPECT_EQ(s.c[i], c0[i]) << what << " plug cell " << i;
    }
    const double t_end = 1e3 * 0.06 * 0.06 / min_positive(p.D);
    for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, what);
  }
  EXPECT_LT(prev_gap, 1e-3);  // the last flowing V is close to the plug
}
