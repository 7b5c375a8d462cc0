// The mechanical fields of the analytic scenes (plane shear, chute, vertical
// chute): momentum balance dP/dz = ρφ g_z, dτ/dz = −ρφ g_x with φ = φ(I(|τ|/P))
// (conventions and formulas in scene.hpp and README.md).
//
// Why RK4 on a fine sub-grid rather than the closed forms: φ depends on I and
// hence on the local stress ratio, so P and τ are linear only when a_φ = 0; the
// ODE covers both, and for a_φ = 0 RK4 reproduces the linear P, τ exactly. The
// velocity u is integrated as a third component (u' = γ̇). At a plug edge
// (|τ| = μ_c P) γ̇ and φ have a kink, across which an RK4 step is only 2nd-order
// accurate (~1e-10 relative in ∫γ̇ dz with kMinSteps sub-steps): a sub-step that
// crosses one is split at the edge (found by root finding on the RK4 step length),
// so that the integration is 4th-order everywhere.
//
// Plane shear's `velocity_residual` is |∫₀ʰ γ̇ dz − V|/V for the final τ_h, by an
// independent quadrature rather than the RK4 that found τ_h (which reaches V by
// construction): in the weight coordinate m(z) = ∫_z^h ρφ dz', P = P₀ − g_z m and
// τ = τ_h + g_x m are linear, the plug edges are the roots of linear equations, and
//   h = ∫₀^M dm/(ρφ),   ∫₀ʰ γ̇ dz = ∫₀^M γ̇/(ρφ) dm
// are adaptive Gauss–Kronrod integrals split at those edges (M = m(0) by Newton).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/tools/toms748_solve.hpp>

#include "mechanics.hpp"

namespace segflux::scenes::detail {

std::vector<double> half_grid(double a, double b, int cells) {
  const int n = 2 * cells;
  std::vector<double> z(n + 1);
  for (int k = 0; k <= n; ++k) z[k] = a + (b - a) * static_cast<double>(k) / static_cast<double>(n);
  z.back() = b;
  return z;
}

namespace {

constexpr int kMinSteps = 8192;  // RK4 sub-steps across the whole layer, at least

[[noreturn]] void bad(const std::string& scene, const std::string& key, double v, const std::string& why) {
  throw std::invalid_argument(scene + ": " + key + " = " + num(v) + ": " + why);
}

void check_finite(const std::string& scene, const std::string& key, double v) {
  if (!std::isfinite(v)) bad(scene, key, v, "must be finite");
}
void check_positive(const std::string& scene, const std::string& key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) bad(scene, key, v, "must be finite and > 0");
}

struct Local {
  double I = 0, phi = 0, gammadot = 0;
};

// The local rheology at (P, τ); nullopt outside its domain (P ≤ 0, μ ≥ μ_2 for
// `jop`, φ ≤ 0), which only a trial τ_h of the root finder should reach.
std::optional<Local> local_rheology(const laws::Rheology& rh, const Grain& g, double P, double tau) {
  if (!(P > 0.0) || !std::isfinite(P) || !std::isfinite(tau)) return std::nullopt;
  const double mu = std::abs(tau) / P;
  if (rh.form == laws::RheologyForm::jop && mu >= rh.mu_2) return std::nullopt;
  Local l;
  l.I = rh.I_of_mu(mu);
  l.phi = rh.phi(l.I);
  if (!(l.phi > 0.0)) return std::nullopt;
  // In a plug (I = 0) γ̇ is +0 whatever the sign of τ: no −0 in any output.
  const double s = tau > 0.0 ? 1.0 : -1.0;
  l.gammadot = l.I > 0.0 ? s * l.I * std::sqrt(P / g.rho) / g.d : 0.0;
  return l;
}

struct Y {
  double P, tau, u;
};

struct Ode {
  const laws::Rheology& rh;
  const Grain& g;
  double gx, gz;

  bool rhs(const Y& y, Y& dy) const {
    const auto l = local_rheology(rh, g, y.P, y.tau);
    if (!l) return false;
    dy = {g.rho * l->phi * gz, -g.rho * l->phi * gx, l->gammadot};
    return true;
  }
  bool rk4(Y& y, double dz) const {
    Y k1, k2, k3, k4;
    if (!rhs(y, k1)) return false;
    if (!rhs({y.P + 0.5 * dz * k1.P, y.tau + 0.5 * dz * k1.tau, y.u + 0.5 * dz * k1.u}, k2)) return false;
    if (!rhs({y.P + 0.5 * dz * k2.P, y.tau + 0.5 * dz * k2.tau, y.u + 0.5 * dz * k2.u}, k3)) return false;
    if (!rhs({y.P + dz * k3.P, y.tau + dz * k3.tau, y.u + dz * k3.u}, k4)) return false;
    y.P += dz / 6.0 * (k1.P + 2.0 * k2.P + 2.0 * k3.P + k4.P);
    y.tau += dz / 6.0 * (k1.tau + 2.0 * k2.tau + 2.0 * k3.tau + k4.tau);
    y.u += dz / 6.0 * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u);
    return true;
  }
  // > 0 where the layer flows, < 0 in a plug, 0 at its edge (the kink of γ̇ and φ).
  double edge(const Y& y) const { return std::abs(y.tau) - rh.mu_c * y.P; }
  // One sub-step of length dz; one that crosses a plug edge is split there: the
  // fraction θ of dz with edge(rk4(y, θ dz)) = 0 (TOMS 748, to full precision),
  // then the rest. The RK4 steps on either side see no kink.
  bool step(Y& y, double dz) const {
    Y y1 = y;
    if (!rk4(y1, dz)) return false;
    const double e0 = edge(y), e1 = edge(y1);
    if (!(e0 * e1 < 0.0)) {
      y = y1;
      return true;
    }
    bool ok = true;
    auto f = [&](double theta) {
      Y t = y;
      ok = ok && rk4(t, theta * dz);
      return ok ? edge(t) : e1;
    };
    std::uintmax_t iters = 100;
    const auto r = boost::math::tools::toms748_solve(f, 0.0, 1.0, e0, e1,
                                                     boost::math::tools::eps_tolerance<double>(52), iters);
    if (!ok) {  // cannot happen where the whole step stayed in the domain; keep the plain step
      y = y1;
      return true;
    }
    const double theta = 0.5 * (r.first + r.second);
    Y ym = y;
    if (!rk4(ym, theta * dz) || !rk4(ym, (1.0 - theta) * dz)) return false;
    y = ym;
    return true;
  }
};

// Integrate from half-grid point k0 (state y0) to k1, writing the state at every
// half-grid point on the way into out[k]. False when the state leaves the domain.
bool integrate(const Ode& ode, const std::vector<double>& zh, int k0, int k1, Y y0, std::vector<Y>& out) {
  const int n = static_cast<int>(zh.size()) - 1;
  const int sub = std::max(1, (kMinSteps + n - 1) / n);
  const int dir = k1 > k0 ? 1 : -1;
  out[k0] = y0;
  Y y = y0;
  for (int k = k0; k != k1; k += dir) {
    const double dz = (zh[k + dir] - zh[k]) / sub;
    for (int s = 0; s < sub; ++s)
      if (!ode.step(y, dz)) return false;
    out[k + dir] = y;
  }
  return true;
}

// Fill the Mechanics from the integrated states (local fields from the rheology).
Mechanics fill(const Ode& ode, const std::vector<double>& zh, const std::vector<Y>& ys, const std::string& scene) {
  Mechanics m;
  m.resize(zh.size());
  for (std::size_t k = 0; k < zh.size(); ++k) {
    const auto l = local_rheology(ode.rh, ode.g, ys[k].P, ys[k].tau);
    if (!l)
      throw std::invalid_argument(scene + ": the stress state at z = " + num(zh[k]) + " m (P = " + num(ys[k].P) +
                                  " Pa, tau = " + num(ys[k].tau) + " Pa) is outside the rheology's domain");
    m.z[k] = zh[k];
    m.P[k] = ys[k].P;
    m.tau[k] = ys[k].tau;
    m.u[k] = ys[k].u;
    m.phi[k] = l->phi;
    m.gammadot[k] = l->gammadot;
    m.dPdz[k] = ode.g.rho * l->phi * ode.gz;
    m.dtaudz[k] = -ode.g.rho * l->phi * ode.gx;
  }
  return m;
}

// ∫₀ʰ γ̇ dz of plane shear for the top stress tau_h, by quadrature in the weight
// coordinate m (see the header comment), independent of the RK4 integration.
// M_guess: m(0) from the RK4 profile, refined here by Newton on h(M) = h.
double plane_shear_flow_quadrature(const Ode& ode, const PlaneShear& s, double tau_h, double M_guess,
                                   const std::string& scene) {
  using GK = boost::math::quadrature::gauss_kronrod<double, 31>;
  const Grain& g = ode.g;
  auto at = [&](double m) {
    const double P = s.P0 - s.gz * m, tau = tau_h + s.gx * m;
    const auto l = local_rheology(ode.rh, g, P, tau);
    if (!l)
      throw std::invalid_argument(scene + ": velocity residual: the stress state P = " + num(P) +
                                  " Pa, tau = " + num(tau) + " Pa (weight above m = " + num(m) +
                                  " kg/m^2) is outside the rheology's domain");
    return *l;
  };
  auto dz = [&](double m) { return 1.0 / (g.rho * at(m).phi); };
  auto du = [&](double m) {
    const Local l = at(m);
    return l.gammadot / (g.rho * l.phi);
  };
  // Plug edges: τ_h + g_x m = ±μ_c (P₀ − g_z m), linear in m; and τ = 0 (the kink of |τ|).
  std::vector<double> knots;
  for (double sg : {1.0, -1.0}) {
    const double den = s.gx + sg * ode.rh.mu_c * s.gz;
    if (den != 0.0) knots.push_back((sg * ode.rh.mu_c * s.P0 - tau_h) / den);
  }
  if (s.gx != 0.0) knots.push_back(-tau_h / s.gx);
  std::sort(knots.begin(), knots.end());
  auto integral = [&](auto f, double M) {
    double sum = 0.0, a = 0.0;
    for (double k : knots)
      if (k > a && k < M) {
        sum += GK::integrate(f, a, k, 15, 1e-15);
        a = k;
      }
    return sum + GK::integrate(f, a, M, 15, 1e-15);
  };
  double M = M_guess;
  for (int it = 0; it < 4; ++it) M -= (integral(dz, M) - s.h) / dz(M);  // dh/dM = 1/(ρφ(M))
  return integral(du, M);
}

void check_grain(const std::string& scene, const Grain& g) {
  check_positive(scene, "grain.d", g.d);
  check_positive(scene, "grain.dc", g.dc);
  check_positive(scene, "grain.rho", g.rho);
}

}  // namespace

Mechanics mechanics(const PlaneShear& s, const Grain& g, const laws::Rheology& rh, int cells) {
  const std::string scene = "plane_shear";
  check_grain(scene, g);
  check_positive(scene, "h", s.h);
  check_positive(scene, "P0", s.P0);
  check_positive(scene, "V", s.V);
  check_finite(scene, "g_x", s.gx);
  check_finite(scene, "g_z", s.gz);
  // φ ≤ φ_c, so P(0) ≥ P₀ − ρφ_c g_z h: gravity towards the top plate must not
  // lift the layer off the bottom plate.
  if (s.gz > 0.0 && !(s.P0 > g.rho * rh.phi_c * s.gz * s.h))
    bad(scene, "P0", s.P0,
        "must exceed rho*phi_c*g_z*h = " + num(g.rho * rh.phi_c * s.gz * s.h) +
            " Pa when gravity points to the top plate (g_z = " + num(s.gz) + "), or P would vanish");

  const Ode ode{rh, g, s.gx, s.gz};
  const std::vector<double> zh = half_grid(0.0, s.h, cells);
  const int top = 2 * cells;
  std::vector<Y> ys(zh.size());
  // ∫₀ʰ γ̇ dz for a trial τ_h (u integrated downwards from u(h) = 0).
  auto flow = [&](double tau_h) -> std::optional<double> {
    if (!integrate(ode, zh, top, 0, {s.P0, tau_h, 0.0}, ys)) return std::nullopt;
    return -ys[0].u;
  };
  auto f = [&](double tau_h) -> std::optional<double> {
    const auto q = flow(tau_h);
    return q ? std::optional<double>(*q - s.V) : std::nullopt;
  };

  // Initial guess: uniform shear V/h at P₀; scale: that stress or the weight of the layer.
  const double I_guess = s.V * g.d / (s.h * std::sqrt(s.P0 / g.rho));
  double guess = rh.form == laws::RheologyForm::jop ? rh.mu_c * s.P0 : rh.mu(I_guess) * s.P0;
  const double scale = std::max(guess, g.rho * rh.phi_c * std::hypot(s.gx, s.gz) * s.h);
  auto f0 = f(guess);
  if (!f0) {
    guess = 0.0;
    f0 = f(guess);
  }
  if (!f0)
    throw std::invalid_argument(scene + ": no admissible stress profile found (P0 = " + num(s.P0) +
                                " Pa, g = [" + num(s.gx) + ", " + num(s.gz) + "] m/s^2, h = " + num(s.h) + " m)");
  double a = guess, b = guess, fa = *f0, fb = *f0;
  // Expand the bracket from the guess in the direction of the root; a step
  // that leaves the rheology's domain is halved.
  auto expand = [&](double& x, double& fx, double sign) {
    double step = scale;
    for (int it = 0; it < 400; ++it) {
      const double cand = x + sign * step;
      const auto fc = f(cand);
      if (!fc) {
        step *= 0.5;
        continue;
      }
      x = cand;
      fx = *fc;
      if (sign * fx >= 0.0) return;
      step *= 2.0;
    }
    throw std::invalid_argument(scene + ": V = " + num(s.V) +
                                " m/s cannot be reached with the rheology inside its domain (P0 = " + num(s.P0) +
                                " Pa, h = " + num(s.h) + " m); reduce V or increase P0");
  };
  if (fa > 0.0) expand(a, fa, -1.0);
  else if (fb < 0.0) expand(b, fb, +1.0);
  double tau_h = a;
  if (fa == 0.0) tau_h = a;
  else if (fb == 0.0) tau_h = b;
  else {
    auto fs = [&](double t) {
      const auto v = f(t);
      if (!v)
        throw std::invalid_argument(scene + ": trial top stress tau_h = " + num(t) +
                                    " Pa left the rheology's domain while solving int gammadot dz = V");
      return *v;
    };
    std::uintmax_t iters = 200;
    const auto r = boost::math::tools::toms748_solve(fs, a, b, fa, fb,
                                                     boost::math::tools::eps_tolerance<double>(50), iters);
    tau_h = 0.5 * (r.first + r.second);
  }
  const auto U = flow(tau_h);
  if (!U) throw std::invalid_argument(scene + ": the root tau_h = " + num(tau_h) + " Pa is not admissible");
  Mechanics m = fill(ode, zh, ys, scene);
  for (double& u : m.u) u += *U;  // u(0) = 0: the bottom plate is fixed
  m.gz = s.gz;
  // The weight of the layer per unit area from the RK4 profile, the quadrature's start.
  const double M_guess = std::abs(s.gz) >= std::abs(s.gx) && s.gz != 0.0 ? (s.P0 - ys[0].P) / s.gz
                         : s.gx != 0.0                                    ? (ys[0].tau - tau_h) / s.gx
                                                                          : g.rho * m.phi[0] * s.h;
  const double U_quad = plane_shear_flow_quadrature(ode, s, tau_h, M_guess, scene);
  m.diagnostics = {{"tau_top", tau_h}, {"velocity_residual", std::abs(U_quad - s.V) / s.V}};
  return m;
}

Mechanics mechanics(const Chute& s, const Grain& g, const laws::Rheology& rh, int cells) {
  const std::string scene = "chute";
  check_grain(scene, g);
  check_positive(scene, "h", s.h);
  check_positive(scene, "g", s.g);
  if (!(s.theta_deg > 0.0 && s.theta_deg < 90.0)) bad(scene, "theta_deg", s.theta_deg, "must be in (0, 90)");
  const double th = s.theta_deg * std::numbers::pi / 180.0;
  const double mu = std::tan(th);
  if (!(mu > rh.mu_c))
    bad(scene, "theta_deg", s.theta_deg,
        "tan(theta) = " + num(mu) + " <= mu_c = " + num(rh.mu_c) + ": no steady flow (the layer does not move)");
  if (rh.form == laws::RheologyForm::jop && !(mu < rh.mu_2))
    bad(scene, "theta_deg", s.theta_deg,
        "tan(theta) = " + num(mu) + " >= mu_2 = " + num(rh.mu_2) + ": no steady dense flow (the flow accelerates)");
  const double I = rh.I_of_mu(mu);
  const double phi = rh.phi(I);
  if (!(phi > 0.0)) bad(scene, "theta_deg", s.theta_deg, "phi(I(tan theta)) = " + num(phi) + " <= 0");
  const double gx = s.g * std::sin(th), gz = -s.g * std::cos(th);
  const std::vector<double> zh = half_grid(0.0, s.h, cells);
  Mechanics m;
  m.resize(zh.size());
  // u(z) = ∫₀ᶻ I √(ρφ g cosθ (h−z')/ρ)/d dz' = (2/3)(I/d)√(φ g cosθ)[h^{3/2} − (h−z)^{3/2}].
  const double k = I / g.d * std::sqrt(phi * s.g * std::cos(th));
  for (std::size_t i = 0; i < zh.size(); ++i) {
    const double depth = s.h - zh[i];
    m.z[i] = zh[i];
    m.P[i] = -g.rho * phi * gz * depth;
    m.tau[i] = g.rho * phi * gx * depth;
    m.phi[i] = phi;
    m.gammadot[i] = I * std::sqrt(m.P[i] / g.rho) / g.d;
    m.dPdz[i] = g.rho * phi * gz;
    m.dtaudz[i] = -g.rho * phi * gx;
    m.u[i] = 2.0 / 3.0 * k * (std::pow(s.h, 1.5) - std::pow(depth, 1.5));
  }
  m.gz = gz;
  m.diagnostics = {{"I", I}, {"phi", phi}, {"surface_velocity", m.u.back()}};
  return m;
}

Mechanics mechanics(const VerticalChute& s, const Grain& g, const laws::Rheology& rh, int cells) {
  const std::string scene = "vertical_chute";
  check_grain(scene, g);
  check_positive(scene, "W", s.W);
  check_positive(scene, "P_wall", s.P_wall);
  check_finite(scene, "g", s.g);
  if (s.g == 0.0) bad(scene, "g", s.g, "must be non-zero (gravity drives the flow)");
  // In the plug I = 0 and φ = φ_c exactly, so |τ| = ρφ_c|g||z − W/2| there.
  const double half_plug = rh.mu_c * s.P_wall / (g.rho * rh.phi_c * std::abs(s.g));
  if (!(half_plug < 0.5 * s.W))
    bad(scene, "P_wall", s.P_wall,
        "no flow: |tau| at the walls, rho*phi_c*|g|*W/2 = " + num(g.rho * rh.phi_c * std::abs(s.g) * 0.5 * s.W) +
            " Pa, does not exceed mu_c*P_wall = " + num(rh.mu_c * s.P_wall) + " Pa");
  const Ode ode{rh, g, s.g, 0.0};
  const std::vector<double> zh = half_grid(0.0, s.W, cells);
  std::vector<Y> ys(zh.size());
  const int mid = cells;  // z = W/2 is the half-grid point k = N
  if (!integrate(ode, zh, mid, 2 * cells, {s.P_wall, 0.0, 0.0}, ys) ||
      !integrate(ode, zh, mid, 0, {s.P_wall, 0.0, 0.0}, ys))
    throw std::invalid_argument(scene + ": the stress state left the rheology's domain (P_wall = " +
                                num(s.P_wall) + " Pa, g = " + num(s.g) + " m/s^2, W = " + num(s.W) + " m)");
  Mechanics m = fill(ode, zh, ys, scene);
  const double u0 = m.u.front();
  for (double& u : m.u) u -= u0;  // no slip at z = 0 (and at z = W by symmetry)
  m.gz = 0.0;
  m.diagnostics = {{"plug_half_width", half_plug}, {"centre_velocity", m.u[mid]}};
  return m;
}

}  // namespace segflux::scenes::detail
