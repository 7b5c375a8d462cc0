// Issue 4's stiff and extreme cases through the whole pipeline: a scene
// (scenes::build_scene) evaluates the laws (laws::LawSet, eq. 3.3 + drag +
// diffusivity) into a solvers::Problem, which the steady and transient solvers
// then solve. The solver-only extremes (synthetic w, D) are in
// tests/solvers/test_extreme.cpp; here every w and D comes from a real scene.
//
// Each case checks: no NaN, c ≥ 0, relative mass drift ≤ 1e-12, and the answer
// against an independent value:
//   * the face Péclet numbers Pe_f = w_f Δ_f / D_f against the closed form
//       w/D = F_net / (C_d a μ P d²),
//       F_net = −(π d_c²/4)(F ∂P/∂z + G ∂|τ|/∂z) + ρ (π d_c²/4) g_z      (docs/numerics.md)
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
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "segflux/laws/law_set.hpp"
#include "segflux/scenes/scene.hpp"
#include "segflux/solvers/steady.hpp"
#include "segflux/solvers/transient.hpp"
#include "work_precision.hpp"

namespace bench = segflux::bench;
namespace scenes = segflux::scenes;
namespace laws = segflux::laws;
namespace solvers = segflux::solvers;

namespace {

constexpr double kMuC = 0.28;  // GFP 2016 §2
// The paper's fits at d_c = 4d (GFP 2016 §3), written out again here so that
// the check does not go through the law set's tables.
double F4(double mu) { return 2.4 + 0.73 * std::exp(-(mu - kMuC) / 0.051); }
double G4(double mu) { return -(2.0 + 5.5 * std::exp(-(mu - kMuC) / 0.076)); }

double area(double dc) { return std::numbers::pi * dc * dc / 4.0; }

// w/D × Δ from local state (docs/numerics.md "w/D does not depend on the shear rate").
double pe_formula(const scenes::Grain& g, double F, double G, double mu, double P, double dPdz, double dabstau_dz,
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
  EXPECT_LT(bench::rel_l1(p, o.r.c, s.c), tol) << what << " " << m;
}

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double min_positive(const std::vector<double>& v) {
  double m = std::numeric_limits<double>::infinity();
  for (double x : v)
    if (x > 0) m = std::min(m, x);
  return m;
}

scenes::SceneSpec chute_spec(double eps, int cells) {
  scenes::SceneSpec s;
  s.name = "chute";
  scenes::Chute c;
  c.theta_deg = std::atan(kMuC * (1.0 + eps)) * 180.0 / std::numbers::pi;
  s.params = c;
  s.cells = cells;
  return s;
}

// Analytic chute (docs/scenes.md "Inclined chute"): μ = tanθ, I = (μ − μ_c)/b, φ = φ_c − a_φ I,
// P = ρφ g cosθ (h − z); ∂P/∂z = −ρφ g cosθ, ∂|τ|/∂z = μ ∂P/∂z, g_z = −g cosθ, so
// w/D = K/(h − z), K = (π d_c²/4)[φ(F + Gμ) − 1] / (C_d a μ φ d²): c ∝ (h − z)^(−K).
std::vector<double> chute_pe_analytic(const scenes::SceneSpec& spec, const solvers::Problem& p) {
  const auto& c = std::get<scenes::Chute>(spec.params);
  const laws::Rheology rh;  // the built-in linear rheology (rheology.hpp)
  const double th = c.theta_deg * std::numbers::pi / 180.0;
  const double mu = std::tan(th);
  const double phi = rh.phi_c - rh.a_phi * (mu - rh.mu_c) / rh.b;
  const scenes::Grain& g = spec.grain;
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
std::vector<double> plane_shear_pe(const scenes::SceneSpec& spec, const scenes::SceneResult& r,
                                   double (*F)(double mu, double R)) {
  const auto& ps = std::get<scenes::PlaneShear>(spec.params);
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
    const scenes::SceneSpec spec = chute_spec(eps, 200);
    const scenes::SceneResult r = scenes::build_scene(spec, laws::paper_law_set());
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
scenes::SceneSpec plane_shear_spec(double V, int cells) {
  scenes::SceneSpec spec;
  scenes::PlaneShear ps;
  ps.V = V;
  spec.params = ps;
  spec.cells = cells;
  return spec;
}
}  // namespace

TEST(ExtremeScene, PlaneShearBottomApproachingPlug) {
  double lo = 0.5, hi = 2.5;  // plug at lo, none at hi (checked)
  auto plugged = [](double V) {
    return scenes::build_scene(plane_shear_spec(V, 200), laws::paper_law_set()).diagnostic("plug_centres") > 0;
  };
  ASSERT_TRUE(plugged(lo));
  ASSERT_FALSE(plugged(hi));
  for (int it = 0; it < 40; ++it) (plugged(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
  double prev_gap = std::numeric_limits<double>::infinity();
  for (double eta : {1e-1, 1e-3, 1e-6, 1e-9, -0.3}) {
    const double V = hi * (1.0 + eta);
    const std::string what = "plane shear V = V_c(1 + " + std::to_string(eta) + ")";
    const scenes::SceneSpec spec = plane_shear_spec(V, 200);
    const scenes::SceneResult r = scenes::build_scene(spec, laws::paper_law_set());
    const double mu_min = *std::min_element(r.cells.mu.begin(), r.cells.mu.end());
    const solvers::Problem& p = r.problem;
    if (eta > 0) {
      EXPECT_EQ(r.diagnostic("plug_centres"), 0) << what;
      EXPECT_GT(mu_min, kMuC) << what;
      EXPECT_LT(mu_min - kMuC, prev_gap) << what;  // approaches μ_c as V decreases
      prev_gap = mu_min - kMuC;
    } else {
      EXPECT_GT(r.diagnostic("plug_centres"), 10) << what;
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
        if (i > 0 && p.D[i - 1] == 0.0 && p.D[i] == 0.0) {
          EXPECT_EQ(s.c[i], c0[i]) << what << " plug cell " << i;
        }
    }
    const double t_end = 1e3 * 0.06 * 0.06 / min_positive(p.D);
    for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, what);
  }
  EXPECT_LT(prev_gap, 1e-3);  // the last flowing V is close to the plug
}

// μ < μ_c (and μ > the table's top) where the user's profile still flows:
// under OutOfRange::error the scene fails naming the point, the value and the
// calibrated range; under clamp it runs with the edge values F(μ_c), G(μ_c).
// A chute with tanθ < μ_c does not flow at all: an error under both policies.
namespace {
scenes::UserProfile linear_profile(double mu_bottom, double mu_top) {
  scenes::UserProfile u;
  u.source = "extreme-mu-profile";
  for (int k = 0; k <= 40; ++k) {
    const double z = 0.04 * k / 40.0, s = z / 0.04;
    const double P = 2000.0 - 25000.0 * z, mu = mu_bottom + (mu_top - mu_bottom) * s;
    u.z.push_back(z);
    u.P.push_back(P);
    u.tau.push_back(mu * P);
    u.gammadot.push_back(20.0);
    u.phi.push_back(0.8);
  }
  u.gz = -9.81;
  return u;
}
}  // namespace

TEST(ExtremeScene, MuBelowMuCUnderEachPolicy) {
  scenes::SceneSpec spec;
  spec.params = linear_profile(0.25, 0.60);
  spec.cells = 40;
  spec.policy = laws::OutOfRange::error;
  try {
    (void)scenes::build_scene(spec, laws::paper_law_set());
    ADD_FAILURE() << "mu = 0.25 < mu_c accepted under policy 'error'";
  } catch (const laws::OutOfRangeError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("mu = 0.25"), std::string::npos) << msg;  // cell 0: μ = 0.25 + 0.35/80
    EXPECT_NE(msg.find("outside the calibrated range [0.28, 0.55]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("z = "), std::string::npos) << msg;
  }
  spec.policy = laws::OutOfRange::clamp;
  const scenes::SceneResult r = scenes::build_scene(spec, laws::paper_law_set());
  const double A = area(spec.grain.dc);
  int below = 0, above = 0;
  for (std::size_t i = 0; i < r.cells.size(); ++i) {
    const double mu = r.cells.mu[i];
    const double F = r.cells.F_pressure[i] / (-A * r.cells.dPdz[i]);
    const double G = r.cells.F_shear[i] / (-A * r.cells.dabstau_dz[i]);
    const double mu_edge = std::clamp(mu, kMuC, 0.55);
    EXPECT_NEAR(F, F4(mu_edge), 1e-6 * F4(mu_edge)) << "cell " << i << " mu = " << mu;
    EXPECT_NEAR(G, G4(mu_edge), 1e-6 * std::fabs(G4(mu_edge))) << "cell " << i << " mu = " << mu;
    below += mu < kMuC;
    above += mu > 0.55;
  }
  EXPECT_GT(below, 2);
  EXPECT_GT(above, 2);
  const solvers::Problem& p = r.problem;
  const std::vector<double> c0(p.cells(), 1.0);
  const solvers::SteadyResult s = solvers::solve_steady(p, c0);
  expect_sane(p, s.c, solvers::mass(p, c0), "clamped profile steady");
  expect_log_steps(s, face_pe(p), 1e-12, "clamped profile");
  const double t_end = 1e3 * 0.04 * 0.04 / min_positive(p.D);
  for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, "clamped");

  for (auto policy : {laws::OutOfRange::error, laws::OutOfRange::clamp}) {
    scenes::SceneSpec c = chute_spec(-1e-3, 20);
    c.policy = policy;
    try {
      (void)scenes::build_scene(c, laws::paper_law_set());
      ADD_FAILURE() << "chute with tan(theta) < mu_c accepted";
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("tan(theta) = 0.2797"), std::string::npos) << msg;
      EXPECT_NE(msg.find("mu_c = 0.28"), std::string::npos) << msg;
    }
  }
}

// A synthetic law set with F, G rows at R = 0.5, 1, 2, 4, 10, linear in ln R
// (so the table's log interpolation is exact between rows):
//   F(μ, R) = 1/φ(μ) + s (F₄(μ) − 1/φ(μ)),  G(μ, R) = s G₄(μ),  s = ln R / ln 4,
// equal to the paper's fits at R = 4 and to the exact constraints at R = 1.
// For R < 1, φF < 1: the net force on a small intruder points down, so the
// steady profile of a plane shear under vertical gravity is enriched at the
// bottom instead of the top.
namespace {
double s_of(double R) { return std::log(R) / std::log(4.0); }
double F_syn(double mu, double R) {
  const double inv_phi = 1.0 / laws::paper_law_set().rheology.phi_of_mu(mu);
  return inv_phi + s_of(R) * (F4(mu) - inv_phi);
}

laws::LawSet synthetic_ratio_laws() {
  const laws::LawSet& def = laws::paper_law_set();
  laws::LawSet s;
  s.rheology = def.rheology;
  const std::vector<double> R{0.5, 1.0, 2.0, 4.0, 10.0};
  std::vector<double> mu;
  for (int i = 0; i <= 270; ++i) mu.push_back(kMuC + 1e-3 * i);
  std::vector<double> F, G;
  for (double r : R)
    for (double m : mu) {
      F.push_back(F_syn(m, r));
      G.push_back(s_of(r) * G4(m));
    }
  const std::vector<double> nan(F.size(), std::nan(""));
  const std::vector<int> zero(F.size(), 0);
  s.F = laws::Table("F", "mu", mu, R, F, nan, zero, laws::RatioInterpolation::log);
  s.G = laws::Table("G", "mu", mu, R, G, nan, zero, laws::RatioInterpolation::log);
  s.drag = def.drag;
  s.diffusivity = def.diffusivity;
  s.provenance.source = "synthetic ratio table (tests/extreme)";
  return s;
}
}  // namespace

TEST(ExtremeScene, SizeRatioEdgesAndReversal) {
  const laws::LawSet L = synthetic_ratio_laws();
  for (double R : {0.5, 3.0, 10.0}) {
    const std::string what = "R = " + std::to_string(R);
    scenes::SceneSpec spec = plane_shear_spec(2.5, 200);
    spec.grain.dc = R * spec.grain.d;
    const scenes::SceneResult r = scenes::build_scene(spec, L);
    const solvers::Problem& p = r.problem;
    const std::vector<double> pe = plane_shear_pe(spec, r, F_syn), got = face_pe(p);
    for (std::size_t j = 0; j < pe.size(); ++j) {
      EXPECT_NEAR(got[j], pe[j], 1e-6 * std::fabs(pe[j])) << what << " face " << j;
      if (R < 1) EXPECT_LT(got[j], 0.0) << what << " face " << j;  // small intruder sinks
      else EXPECT_GT(got[j], 0.0) << what << " face " << j;        // large intruder rises
    }
    const std::vector<double> c0(p.cells(), 1.0);
    const solvers::SteadyResult s = solvers::solve_steady(p, c0);
    expect_sane(p, s.c, solvers::mass(p, c0), what + " steady");
    expect_log_steps(s, pe, 1e-6, what);
    if (R < 1) EXPECT_GT(s.log_c.front(), s.log_c.back() + 0.1) << what;  // enriched at the bottom
    else EXPECT_GT(s.log_c.back(), s.log_c.front() + 0.1) << what;        // enriched at the top
    const double t_end = 1e3 * 0.06 * 0.06 / min_positive(p.D);
    for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, what);
  }
  // Beyond the edges: an error naming R and the calibrated ratios under either policy
  // (the ratio is never clamped: no silent borrowing of the edge row's law).
  for (double R : {0.4, 12.0})
    for (auto policy : {laws::OutOfRange::error, laws::OutOfRange::clamp}) {
      scenes::SceneSpec spec = plane_shear_spec(2.5, 50);
      spec.grain.dc = R * spec.grain.d;
      spec.policy = policy;
      try {
        (void)scenes::build_scene(spec, L);
        ADD_FAILURE() << "R = " << R << " accepted under policy " << laws::to_string(policy);
      } catch (const laws::OutOfRangeError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("R = " + std::string(R < 1 ? "0.4" : "12")), std::string::npos) << msg;
        EXPECT_NE(msg.find("[0.5, 10]"), std::string::npos) << msg;
        EXPECT_NE(msg.find("never clamped"), std::string::npos) << msg;
      }
    }
}

// Péclet numbers far beyond a double's range of e^x: a plane shear at R = 4
// with the diffusivity coefficient a lowered (w does not depend on a, D ∝ a),
// (i) Pe across the domain 1e6 on 100 cells, (ii) Pe per cell 1e8 on 4 cells.
// The steady profile puts all the mass in the top cell (the rest is below
// e^{-1e4}); the transient, after 50 transit times, must agree.
namespace {
laws::LawSet with_diffusivity(double a) {
  laws::LawSet s = laws::paper_law_set();
  const laws::Table& d = *s.diffusivity;
  s.diffusivity = laws::Table("diffusivity", "I", d.x(), {1.0}, std::vector<double>(d.x().size(), a),
                              std::vector<double>(d.x().size(), std::nan("")), std::vector<int>(d.x().size(), 0),
                              laws::RatioInterpolation::none, true);
  s.provenance.source = "built-in with a = " + std::to_string(a) + " (tests/extreme)";
  return s;
}
}  // namespace

TEST(ExtremeScene, HugePecletThroughAScene) {
  struct Case {
    int cells;
    double target;
    bool per_cell;
  };
  for (const Case k : {Case{100, 1e6, false}, Case{4, 1e8, true}}) {
    const std::string what = std::string(k.per_cell ? "Pe per cell " : "Pe across ") + std::to_string(k.target);
    const scenes::SceneSpec spec = plane_shear_spec(2.5, k.cells);
    const scenes::SceneResult base = scenes::build_scene(spec, laws::paper_law_set());
    const std::vector<double> pe0 = face_pe(base.problem);
    double sum0 = 0;
    for (double v : pe0) sum0 += v;
    const double scale = (k.per_cell ? max_of(pe0) : sum0) / k.target;
    const scenes::SceneResult r = scenes::build_scene(spec, with_diffusivity(laws::kProvisionalDiffusivityA * scale));
    const solvers::Problem& p = r.problem;
    const std::vector<double> got = face_pe(p);
    double sum = 0;
    for (std::size_t j = 0; j < got.size(); ++j) {
      EXPECT_NEAR(got[j], pe0[j] / scale, 1e-9 * pe0[j] / scale) << what << " face " << j;  // Pe ∝ 1/a
      EXPECT_NEAR(p.w[j], base.problem.w[j], 1e-12 * std::fabs(p.w[j])) << what << " face " << j;  // w independent of a
      sum += got[j];
    }
    EXPECT_NEAR(k.per_cell ? max_of(got) : sum, k.target, 1e-9 * k.target) << what;
    const std::vector<double> c0(p.cells(), 1.0);
    const double m0 = solvers::mass(p, c0);
    const solvers::SteadyResult s = solvers::solve_steady(p, c0);
    expect_sane(p, s.c, m0, what + " steady");
    EXPECT_NEAR(s.log_c.back() - s.log_c.front(), sum, 1e-12 * sum) << what;
    const double top = p.widths().back();
    EXPECT_NEAR(s.c.back() * top / m0, 1.0, 1e-12) << what;
    double transit = 0;
    for (std::size_t j = 0; j < p.w.size(); ++j) transit += (p.faces[j + 2] - p.faces[j]) / std::fabs(p.w[j]);
    for (const std::string m : {"implicit", "cvode", "dopri5"}) {
      const Outcome o = run(p, c0, m, 50.0 * transit);
      std::cout << what << ": " << m << (o.refused ? " refused: " + o.message : " finished") << "\n";
      if (o.refused) {  // explicit: allowed to refuse, naming its limit
        EXPECT_EQ(m, "dopri5") << o.message;
        EXPECT_TRUE(names_limit(o.message)) << o.message;
        continue;
      }
      expect_sane(p, o.r.c, m0, what + " " + m);
      EXPECT_NEAR(o.r.c.back() * top / m0, 1.0, 1e-8) << what << " " << m;
      EXPECT_LT(bench::rel_l1(p, o.r.c, s.c), 1e-8) << what << " " << m;
    }
  }
}

// The silo plug of a vertical chute: D = w = 0 where |τ| ≤ μ_c P (the centre),
// γ̇ → 0 linearly towards its edge. Only the G term acts (∂P/∂z = 0) and large
// grains go to the walls. Each flowing region keeps its initial mass, the plug
// cells keep c0 exactly; Pe against the formula with G from the paper.
TEST(ExtremeScene, VerticalChutePlug) {
  scenes::SceneSpec spec;
  spec.params = scenes::VerticalChute{};
  spec.cells = 120;
  const scenes::SceneResult r = scenes::build_scene(spec, laws::paper_law_set());
  const auto& vc = std::get<scenes::VerticalChute>(spec.params);
  const solvers::Problem& p = r.problem;
  const std::size_t nf = p.w.size();
  EXPECT_GT(r.diagnostic("plug_centres"), 10);
  const std::vector<double> dz = centre_gaps(p), got = face_pe(p);
  std::vector<std::size_t> plug;
  for (std::size_t j = 0; j < nf; ++j) {
    const auto& f = r.faces;
    if (f.gammadot[j] == 0.0) {
      EXPECT_EQ(p.w[j], 0.0) << "face " << j;
      EXPECT_EQ(p.D[j], 0.0) << "face " << j;
      plug.push_back(j);
      continue;
    }
    // |τ| = |∫ ρφ g dz| from the centre: ∂|τ|/∂z = sgn(z − W/2) ρ φ |g|.
    const double dabs = (f.z[j] > vc.W / 2 ? 1.0 : -1.0) * spec.grain.rho * f.phi[j] * std::fabs(vc.g);
    const double pe = pe_formula(spec.grain, 0.0, G4(f.mu[j]), f.mu[j], f.P[j], 0.0, dabs, 0.0, dz[j]);
    EXPECT_NEAR(got[j], pe, 1e-6 * std::fabs(pe)) << "face " << j;
    EXPECT_TRUE(f.z[j] < vc.W / 2 ? got[j] < 0 : got[j] > 0) << "face " << j << ": towards the wall";
  }
  ASSERT_GT(plug.size(), 10u);
  // γ̇ → 0 smoothly: D falls monotonically from the wall to the plug edge, to a
  // small fraction of its wall value at the last flowing face.
  const std::size_t first = plug.front(), last = plug.back();
  for (std::size_t j = 1; j < first; ++j) EXPECT_LT(p.D[j], p.D[j - 1]) << "face " << j;
  for (std::size_t j = last + 2; j < nf; ++j) EXPECT_GT(p.D[j], p.D[j - 1]) << "face " << j;
  EXPECT_LT(p.D[first - 1], 0.1 * p.D[0]);
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::sin(7.0 * z / vc.W));
  const solvers::SteadyResult s = solvers::solve_steady(p, c0);
  EXPECT_EQ(s.regions, 2);
  expect_sane(p, s.c, solvers::mass(p, c0), "silo steady");
  const double t_end = 1e3 * vc.W * vc.W / min_positive(p.D);
  for (const std::string m : {"implicit", "cvode"}) {
    const Outcome o = run(p, c0, m, t_end);
    ASSERT_FALSE(o.refused) << m << ": " << o.message;
    expect_sane(p, o.r.c, solvers::mass(p, c0), "silo " + m);
    EXPECT_LT(bench::rel_l1(p, o.r.c, s.c), 1e-6) << m;
    // Mass of the region next to the wall z = 0 (cells 0..first), computed from c0 here.
    const std::vector<double> h = p.widths();
    double m_left0 = 0, m_left = 0;
    for (std::size_t i = 0; i <= first; ++i) {
      m_left0 += c0[i] * h[i];
      m_left += o.r.c[i] * h[i];
    }
    EXPECT_NEAR(m_left, m_left0, 1e-12 * m_left0) << m;
    for (std::size_t i = first + 1; i <= last; ++i) EXPECT_EQ(o.r.c[i], c0[i]) << m << " plug cell " << i;
    EXPECT_GT(o.r.c.front(), o.r.c[first]) << m << ": enriched at the wall";
  }
}

// Coefficients with a jump, in a user profile (z, P, τ, γ̇, φ on 201 nodes):
// (i) γ̇ jumps ×100 at mid-height: w/D does not depend on γ̇, so the steady
//     profile equals that of the same profile without the jump, while the
//     transient has time scales 100 apart;
// (ii) τ steps (μ 0.35 → 0.45): a spike of ∂|τ|/∂z one node wide; away from it
//     Pe follows the formula on each side, and both transients reach the steady state.
namespace {
scenes::UserProfile step_profile(double gd_lo, double gd_hi, double mu_lo, double mu_hi) {
  scenes::UserProfile u;
  u.source = "extreme-step-profile";
  for (int k = 0; k <= 200; ++k) {
    const double z = 0.05 * k / 200.0, P = 3000.0 - 40000.0 * z;
    const bool hi = k > 100;
    u.z.push_back(z);
    u.P.push_back(P);
    u.tau.push_back((hi ? mu_hi : mu_lo) * P);
    u.gammadot.push_back(hi ? gd_hi : gd_lo);
    u.phi.push_back(0.8);
  }
  u.gz = -9.81;
  return u;
}
}  // namespace

TEST(ExtremeScene, CoefficientJumps) {
  scenes::SceneSpec spec;
  spec.cells = 150;
  spec.params = step_profile(1.0, 100.0, 0.4, 0.4);
  const scenes::SceneResult jump = scenes::build_scene(spec, laws::paper_law_set());
  spec.params = step_profile(1.0, 1.0, 0.4, 0.4);
  const scenes::SceneResult flat = scenes::build_scene(spec, laws::paper_law_set());
  const solvers::Problem& p = jump.problem;
  EXPECT_GT(max_of(p.D), 50.0 * min_positive(p.D));
  const std::vector<double> pe = face_pe(p), pe_flat = face_pe(flat.problem), dz = centre_gaps(p);
  for (std::size_t j = 0; j < pe.size(); ++j) {
    EXPECT_NEAR(pe[j], pe_flat[j], 1e-12 * std::fabs(pe_flat[j])) << "face " << j;
    const auto& f = jump.faces;
    const double formula = pe_formula(spec.grain, F4(0.4), G4(0.4), 0.4, f.P[j], -40000.0, -0.4 * 40000.0, -9.81, dz[j]);
    EXPECT_NEAR(pe[j], formula, 1e-6 * std::fabs(formula)) << "face " << j;
  }
  std::vector<double> c0;
  for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::cos(120.0 * z));
  const solvers::SteadyResult s = solvers::solve_steady(p, c0), sf = solvers::solve_steady(flat.problem, c0);
  expect_sane(p, s.c, solvers::mass(p, c0), "gammadot jump steady");
  EXPECT_LT(bench::rel_l1(p, s.c, sf.c), 1e-12);
  const double t_end = 1e3 * 0.05 * 0.05 / min_positive(p.D);
  for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(p, c0, m, t_end, 1e-6, "gammadot jump");

  spec.params = step_profile(10.0, 10.0, 0.35, 0.45);
  const scenes::SceneResult tj = scenes::build_scene(spec, laws::paper_law_set());
  const solvers::Problem& q = tj.problem;
  const std::vector<double> pq = face_pe(q);
  double spike = 0;
  for (std::size_t j = 0; j < pq.size(); ++j) {
    const auto& f = tj.faces;
    if (std::fabs(f.z[j] - 0.025) < 3 * 0.05 / 200.0) {  // within the node interval of the step
      spike = std::max(spike, std::fabs(pq[j]));
      continue;
    }
    const double mu = f.z[j] < 0.025 ? 0.35 : 0.45;
    const double formula = pe_formula(spec.grain, F4(mu), G4(mu), mu, f.P[j], -40000.0, -mu * 40000.0, -9.81, dz[j]);
    EXPECT_NEAR(pq[j], formula, 1e-6 * std::fabs(formula)) << "tau step, face " << j;
  }
  EXPECT_GT(spike, 5.0 * std::fabs(pq.front()));  // the step is seen as a large local force
  const solvers::SteadyResult st = solvers::solve_steady(q, c0);
  expect_sane(q, st.c, solvers::mass(q, c0), "tau step steady");
  const double t2 = 1e3 * 0.05 * 0.05 / min_positive(q.D);
  for (const std::string m : {"implicit", "cvode"}) expect_transient_reaches_steady(q, c0, m, t2, 1e-6, "tau step");
}

// Very coarse (N = 4) and very fine (N = 1e5) grids of a chute against the
// analytic face Péclet numbers. N = 4: all five back ends to the steady state
// (an explicit one may refuse, naming its limit). N = 1e5: the steady state,
// and the two implicit back ends over 0.05 s (the profile has moved by 4 % by then:
// checked), which must agree to 100·rtol.
TEST(ExtremeScene, CoarseAndFineGrids) {
  for (int n : {4, 100000}) {
    const std::string what = "chute N = " + std::to_string(n);
    const scenes::SceneSpec spec = chute_spec(0.2, n);
    const scenes::SceneResult r = scenes::build_scene(spec, laws::paper_law_set());
    const solvers::Problem& p = r.problem;
    const std::vector<double> pe = chute_pe_analytic(spec, p), got = face_pe(p);
    for (std::size_t j = 0; j < pe.size(); ++j) ASSERT_NEAR(got[j], pe[j], 1e-6 * std::fabs(pe[j])) << what << " face " << j;
    std::vector<double> c0;
    for (double z : p.centres()) c0.push_back(1.0 + 0.5 * std::cos(200.0 * z));
    const double m0 = solvers::mass(p, c0);
    const solvers::SteadyResult s = solvers::solve_steady(p, c0);
    expect_sane(p, s.c, m0, what + " steady");
    expect_log_steps(s, pe, 1e-6, what);
    if (n == 4) {
      const double t_end = 1e3 * 0.03 * 0.03 / min_positive(p.D);
      for (const std::string& m : solvers::transient_methods()) {
        const Outcome o = run(p, c0, m, t_end);
        if (o.refused) {
          EXPECT_TRUE(m == "dopri5" || m == "arkode-imex") << what << " " << m << ": " << o.message;
          EXPECT_TRUE(names_limit(o.message)) << o.message;
          continue;
        }
        expect_sane(p, o.r.c, m0, what + " " + m);
        EXPECT_LT(bench::rel_l1(p, o.r.c, s.c), 1e-6) << what << " " << m;
      }
      continue;
    }
    std::vector<std::vector<double>> answers;
    for (const std::string m : {"implicit", "cvode"}) {
      const Outcome o = run(p, c0, m, 0.05, 1e-6, 1e-10, 25.0);
      ASSERT_FALSE(o.refused) << what << " " << m << ": " << o.message;
      expect_sane(p, o.r.c, m0, what + " " + m);
      answers.push_back(o.r.c);
    }
    EXPECT_LT(bench::rel_l1(p, answers[0], answers[1]), 100 * 1e-6) << what;
    EXPECT_GT(bench::rel_l1(p, answers[0], c0), 1e-2) << what;
  }
}

// An explicit method given a stiff scene (chute, 400 cells, run to steady
// state: Δt ≤ Δz²/(2D) needs ~1e8 steps): it must refuse fast with a message
// naming the limit and suggesting "implicit", or finish with the right answer.
TEST(ExtremeScene, ExplicitMethodOnAStiffScene) {
  const scenes::SceneSpec spec = chute_spec(1e-2, 400);
  const solvers::Problem p = scenes::build_scene(spec, laws::paper_law_set()).problem;
  const std::vector<double> c0(p.cells(), 1.0);
  const double t_end = 1e3 * 0.03 * 0.03 / min_positive(p.D);
  for (const std::string m : {"dopri5", "arkode-imex"}) {
    const Outcome o = run(p, c0, m, t_end, 1e-8, 1e-14, 2.0);
    EXPECT_LT(o.wall_s, 10.0) << m;  // never hangs: max_wall_s = 2 s, projected or extrapolated
    std::cout << m << (o.refused ? " refused" : " finished") << " after " << o.wall_s << " s" << (o.refused ? ": " : "")
              << o.message << "\n";
    if (o.refused) {
      EXPECT_TRUE(names_limit(o.message)) << m << ": " << o.message;
      continue;
    }
    expect_sane(p, o.r.c, solvers::mass(p, c0), m);
    EXPECT_LT(bench::rel_l1(p, o.r.c, solvers::solve_steady(p, c0).c), 1e-6) << m;
  }
}

