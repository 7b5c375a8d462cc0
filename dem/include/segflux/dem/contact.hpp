#pragma once
// Hooke contact with tangential history between two disks, as LIGGGHTS
// `model hooke tangential history` (Kloss et al. 2012) and the paper's fig. 1b
// (Guillard, Forterre & Pouliquen 2016, §2), with ABSOLUTE damping in kg/s — the
// default. Two options reproduce LAMMPS's `pair_style gran/hooke/history` instead
// (ContactParams::damping, ::coulomb; docs/dem.md "Contact law"):
//   damping = per_mass: the dashpots are m_eff γ' v with γ' in 1/s
//                       (gamma_n_per_mass, gamma_t_per_mass), m_eff of the pair;
//   coulomb = total:    the Coulomb cap bounds the whole tangential force
//                       (spring + dashpot), and the spring is rescaled with it.
//
// Geometry (2D, x–z plane, rotations ω about the out-of-plane axis e_y' with
// e_y' × e_x = e_z): n = (x_i − x_j)/|x_i − x_j| points from j to i,
// t = (−n_z, n_x), overlap δ = r_i + r_j − |x_i − x_j| > 0 in contact.
// Relative velocity of i's surface with respect to j's at the contact point:
//   v_n = (v_i − v_j)·n,   v_t = (v_i − v_j)·t − (r_i ω_i + r_j ω_j).
// Dashpot coefficients: g_n = γ_n, g_t = γ_t [kg/s] (absolute), or
// g_n = m_eff γ'_n, g_t = m_eff γ'_t (per_mass; m_eff = 1/(1/m_i + 1/m_j), a wall
// counted with the mass of its body: the plate's total mass for the top wall, ∞ for
// the fixed bottom wall, so m_eff is the grain's mass there).
// Forces on i (those on j are opposite):
//   F_n = k_n δ − g_n v_n                     (no tension clamp, as LIGGGHTS/LAMMPS)
//   s  ← s + v_t Δt                           (the tangential spring, one scalar in 2D:
//                                              the tangent line is one-dimensional, so
//                                              LIGGGHTS' rotation of the history into the
//                                              new tangent plane keeps s unchanged)
// coulomb = spring (LIGGGHTS):
//   F_t = −k_t s − g_t v_t                    if k_t |s| ≤ μ_g |F_n|
//   F_t = −μ_g |F_n| sign(s),  s = −F_t/k_t   otherwise (sliding: the spring is rescaled
//                                              to the Coulomb cap and, as in LIGGGHTS,
//                                              the dashpot does not act)
// coulomb = total (LAMMPS):
//   F* = −k_t s − g_t v_t;  F_t = F*          if |F*| ≤ μ_g |F_n|
//   F_t = F* μ_g|F_n|/|F*|, s such that −k_t s − g_t v_t = F_t   otherwise
//                                             (sliding: spring + dashpot = the cap; the
//                                              dashpot still acts, the spring takes the rest)
//   force on i = F_n n + F_t t;  torques: T_i = −r_i F_t, T_j = −r_j F_t.
// Binary collision of a linear spring–dashpot with dashpot coefficient g_n:
//   ω0² = k_n/m_eff, β = g_n/(2 m_eff ω0), t_c = π / (ω0 √(1 − β²)),
//   e = exp(−π β/√(1 − β²)),  m_eff = m_i m_j/(m_i + m_j).
// So β = γ_n/(2√(k_n m_eff)) falls with the mass for absolute damping, and
// β = γ'_n √(m_eff/k_n)/2 grows with it for per_mass damping: neither makes the
// restitution independent of the masses (that would take g_n ∝ √m_eff); what per_mass
// makes mass-independent is the decay rate of the oscillation, γ'_n/2 (e = exp(−γ'_n t_c/2)).
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace segflux::dem {

/// How the dashpots scale with the pair: absolute (γ in kg/s, LIGGGHTS as the paper
/// used it) or per unit effective mass (γ' in 1/s, LAMMPS gran/hooke/history).
enum class Damping { absolute, per_mass };
/// What the Coulomb cap μ_g|F_n| bounds: the tangential spring alone (LIGGGHTS; no
/// dashpot while sliding) or the total tangential force, spring + dashpot (LAMMPS).
enum class Coulomb { spring, total };

struct ContactParams {
  double kn = 8.1e5;     ///< normal stiffness [N/m] (per unit depth, paper fig. 1b)
  double kt = 8.6e5;     ///< tangential stiffness [N/m]
  double gamma_n = 12;   ///< normal damping [kg/s], absolute (not per unit mass)
  double gamma_t = 12;   ///< tangential damping [kg/s]
  double mu_g = 0.5;     ///< contact (Coulomb) friction
  Damping damping = Damping::absolute;
  Coulomb coulomb = Coulomb::spring;
  double gamma_n_per_mass = 0;  ///< normal damping [1/s] (damping = per_mass only)
  double gamma_t_per_mass = 0;  ///< tangential damping [1/s] (damping = per_mass only)
  /// The normal dashpot coefficient g_n [kg/s] of a pair of effective mass m_eff.
  double gn(double meff) const { return damping == Damping::per_mass ? gamma_n_per_mass * meff : gamma_n; }
  void validate() const {
    auto need = [](bool ok, const char* what, double v) {
      if (!ok) throw std::invalid_argument(std::string("contact.") + what + " = " + std::to_string(v) + ": invalid");
    };
    need(kn > 0 && std::isfinite(kn), "kn", kn);
    need(kt >= 0 && std::isfinite(kt), "kt", kt);
    need(gamma_n >= 0 && std::isfinite(gamma_n), "gamma_n", gamma_n);
    need(gamma_t >= 0 && std::isfinite(gamma_t), "gamma_t", gamma_t);
    need(mu_g >= 0 && std::isfinite(mu_g), "mu_g", mu_g);
    need(gamma_n_per_mass >= 0 && std::isfinite(gamma_n_per_mass), "gamma_n_per_mass", gamma_n_per_mass);
    need(gamma_t_per_mass >= 0 && std::isfinite(gamma_t_per_mass), "gamma_t_per_mass", gamma_t_per_mass);
  }
};

/// Binary collision time t_c of the normal spring–dashpot for effective mass
/// m_eff; throws if the contact is overdamped (β ≥ 1: no rebound, no t_c).
inline double collision_time(const ContactParams& p, double m_eff) {
  const double w0sq = p.kn / m_eff;
  const double g = p.gn(m_eff) / (2.0 * m_eff);
  const double arg = w0sq - g * g;
  if (!(arg > 0))
    throw std::invalid_argument("contact: overdamped normal contact (" +
                                (p.damping == Damping::per_mass
                                     ? "gamma_n_per_mass = " + std::to_string(p.gamma_n_per_mass) + " 1/s"
                                     : "gamma_n = " + std::to_string(p.gamma_n) + " kg/s") +
                                ", m_eff = " + std::to_string(m_eff) + " kg): no collision time");
  return std::numbers::pi / std::sqrt(arg);
}

/// Half period of the tangential (sticking) oscillation of a pair, the tangential
/// analogue of t_c. Derivation: the spring stretches at v_t = (v_i − v_j)·t −
/// (r_i ω_i + r_j ω_j); a force F_t on i (−F_t on j) along t, with the torques
/// T_i = −r_i F_t, T_j = −r_j F_t, changes it at
///   dv_t/dt = F_t/m_i + F_t/m_j + r_i² F_t/I_i + r_j² F_t/I_j,
/// and with the disks' inertia I = m r²/2 (so r²/I = 2/m)
///   dv_t/dt = 3 F_t (1/m_i + 1/m_j) = 3 F_t / m_eff.
/// With F_t = −k_t s (s' = v_t): s'' = −(3 k_t/m_eff) s, i.e. ω_t² = 3 k_t/m_eff and
///   t_t = π √(m_eff / (3 k_t)).
/// Undamped on purpose: the dashpot only lengthens the period, and the stability of
/// velocity Verlet (ω Δt < 2) is set by the stiffness. The time step is chosen from the
/// normal contact alone (Δt = dt_fraction t_c, dt_fraction ≤ 0.2); the experiment reader
/// refuses a k_t for which Δt > 0.2 t_t (for the defaults t_t ≈ 0.56 t_c). k_t = 0: +∞.
inline double tangential_time(const ContactParams& p, double m_eff) {
  if (!(p.kt > 0)) return std::numeric_limits<double>::infinity();
  return std::numbers::pi * std::sqrt(m_eff / (3.0 * p.kt));
}

/// Analytic restitution coefficient of the same collision.
inline double restitution(const ContactParams& p, double m_eff) {
  const double w0 = std::sqrt(p.kn / m_eff);
  const double beta = p.gn(m_eff) / (2.0 * m_eff * w0);
  return std::exp(-std::numbers::pi * beta / std::sqrt(1.0 - beta * beta));
}

struct ContactForce {
  double fn;  ///< normal force on i along n [N]
  double ft;  ///< tangential force on i along t [N]
  bool sliding = false;  ///< at the Coulomb cap (ft = ±μ_g|fn|, no damping term)
};

/// One evaluation of the contact law; updates the tangential spring s [m].
/// Pure function of local state plus the explicit per-contact store s; m_eff [kg] is
/// the pair's effective mass for the dashpots (read only with damping = per_mass).
inline ContactForce hooke_history(const ContactParams& p, double delta, double vn, double vt, double dt,
                                  double& s, double meff = 0) noexcept {
  ContactForce f;
  const bool per_mass = p.damping == Damping::per_mass;
  const double gn = per_mass ? p.gamma_n_per_mass * meff : p.gamma_n;
  const double gt = per_mass ? p.gamma_t_per_mass * meff : p.gamma_t;
  f.fn = p.kn * delta - gn * vn;
  s += vt * dt;
  const double spring = -p.kt * s;
  const double cap = p.mu_g * std::fabs(f.fn);
  if (p.coulomb == Coulomb::spring) {
    if (std::fabs(spring) > cap) {
      f.ft = std::copysign(cap, spring);
      f.sliding = true;
      s = p.kt > 0 ? -f.ft / p.kt : 0.0;
    } else {
      f.ft = spring - gt * vt;
    }
  } else {
    const double trial = spring - gt * vt;
    const double mag = std::fabs(trial);
    if (mag > cap) {
      f.ft = trial * (cap / mag);
      f.sliding = true;
      s = p.kt > 0 ? -(f.ft + gt * vt) / p.kt : 0.0;
    } else {
      f.ft = trial;
    }
  }
  return f;
}

}  // namespace segflux::dem
