#pragma once
// The geometry of a pair of disks in the cell periodic in x, written once for the
// neighbour build, the force loop, the contact records and the profiles'
// exclusion disk (conventions of contact.hpp: n points from j to i, t = (−n_z, n_x)).
#include <cmath>

namespace segflux::dem {

/// The shift s ∈ {−L, 0, L} that brings a separation dx along x (|dx| < 1.5 L) to its
/// nearest periodic image dx + s. Comparisons, not round(): the neighbour build calls it
/// for every candidate pair.
inline double nearest_image_shift(double dx, double L) {
  if (dx > 0.5 * L) return -L;
  if (dx < -0.5 * L) return L;
  return 0.0;
}

/// The nearest periodic image of any separation dx along x (the profiles' exclusion
/// disk may be given unwrapped, several periods away).
inline double minimum_image(double dx, double L) { return dx - L * std::round(dx / L); }

/// r_i − r_j, with j at its periodic image x_j + shift, and its squared length.
struct Separation {
  double dx, dz, rsq;
};
inline Separation separation(double xi, double zi, double xj_image, double zj) {
  const double dx = xi - xj_image, dz = zi - zj;
  return {dx, dz, dx * dx + dz * dz};
}

/// The velocity of i's surface relative to j's at the contact, along n and t, from
/// dv = v_i − v_j and spin = r_i ω_i + r_j ω_j.
struct SurfaceVelocity {
  double vn, vt;
};
inline SurfaceVelocity surface_velocity(double dvx, double dvz, double nx, double nz, double spin) {
  return {dvx * nx + dvz * nz, -dvx * nz + dvz * nx - spin};
}

/// The force on i in x–z from its normal and tangential parts: F_n n + F_t t.
struct ForceXZ {
  double fx, fz;
};
inline ForceXZ force_xz(double fn, double ft, double nx, double nz) { return {fn * nx - ft * nz, fn * nz + ft * nx}; }

}  // namespace segflux::dem
