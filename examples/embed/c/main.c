/* Plane-shear layer with vertical gravity, evaluated through the segflux C ABI.
 *
 * Layer 0 <= z <= h = 0.06 m (40 grains of d = 1.5 mm), top plate at pressure
 * P_h = 2000 Pa, gravity g_z = -9.81 m/s^2, no horizontal gravity so the shear
 * stress tau = mu_h P_h (mu_h = 0.5) is uniform and the G table is not needed.
 * The momentum balance is taken with a constant solid fraction phi = 0.8
 * (a simplification for the example): P(z) = P_h + rho phi |g| (h - z),
 * dP/dz = rho phi g_z; mu(z) = tau/P(z); gammadot from the law's rheology,
 * gammadot = I(mu) sqrt(P/rho)/d. Intruders of d_c = 6 mm (R = 4).
 * Prints the profile (z, mu, I, F_seg, w, D), then checks:
 *   1. F_seg and w against eq. (3.3) with the paper's F(mu) at R = 4 and the
 *      provisional C_d = 3 pi, to 1e-6 relative;
 *   2. the batch call and one-point calls agree exactly;
 *   3. w > 0 everywhere: large grains rise (GFP 2016, vertical gravity);
 *   4. R = 2 is refused with SEGFLUX_ERR_OUT_OF_RANGE and a message listing 1, 4. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <segflux.h>

#define N 21

int main(void) {
  const double pi = 3.14159265358979323846;
  const double d = 1.5e-3, dc = 6e-3, rho = 2500.0, h = 0.06, P_h = 2000.0, mu_h = 0.5, gz = -9.81, phi = 0.8;
  const double tau = mu_h * P_h;
  double z[N], mu[N], P[N], dPdz[N], gd[N], gzs[N], I[N], F_seg[N], w[N], D[N], scratch[3][N];
  segflux_laws* laws = NULL;
  const segflux_grain grain = {d, dc, rho};
  int passed = 0, ok;
  size_t bad = 0;

  /* The paper's law, so that the checks below can use its published formulas;
   * segflux_laws_load_default() gives the DEM-calibrated default instead. */
  if (segflux_laws_load_file("builtin:paper", &laws) != SEGFLUX_OK) {
    printf("FAILED to load the paper's law: %s\n", segflux_last_error());
    return 1;
  }
  for (int i = 0; i < N; ++i) {
    double Ii;
    z[i] = h * i / (N - 1);
    P[i] = P_h + rho * phi * fabs(gz) * (h - z[i]);
    dPdz[i] = rho * phi * gz;
    mu[i] = tau / P[i];
    if (segflux_rheology(laws, mu[i], &Ii, NULL) != SEGFLUX_OK) {
      printf("FAILED rheology: %s\n", segflux_last_error());
      return 1;
    }
    gd[i] = Ii * sqrt(P[i] / rho) / d;
    gzs[i] = gz;
  }
  if (segflux_evaluate_batch(laws, &grain, N, mu, P, dPdz, NULL, gd, gzs, SEGFLUX_POLICY_ERROR, F_seg, w, D, I,
                             NULL, &bad) != SEGFLUX_OK) {
    printf("FAILED batch at point %zu: %s\n", bad, segflux_last_error());
    return 1;
  }
  printf("%10s %8s %10s %13s %13s %13s\n", "z [m]", "mu", "I", "F_seg [N]", "w [m/s]", "D [m2/s]");
  for (int i = 0; i < N; ++i)
    printf("%10.4f %8.4f %10.4e %13.6e %13.6e %13.6e\n", z[i], mu[i], I[i], F_seg[i], w[i], D[i]);

  /* 1. formulas */
  ok = 1;
  for (int i = 0; i < N; ++i) {
    const double F = 2.4 + 0.73 * exp(-(mu[i] - 0.28) / 0.051);
    const double area = pi * dc * dc / 4.0;
    const double fseg = -area * F * dPdz[i];
    const double wr = (fseg + rho * area * gz) * gd[i] / (3.0 * pi * mu[i] * P[i]);
    if (fabs(F_seg[i] - fseg) > 1e-6 * fabs(fseg) || fabs(w[i] - wr) > 1e-6 * fabs(wr)) ok = 0;
  }
  printf("check 1 (eq. 3.3 and w against the formulas): %s\n", ok ? "ok" : "FAILED");
  passed += ok;
  /* 2. batch == one point */
  ok = 1;
  for (int i = 0; i < N; ++i) {
    const segflux_state s = {mu[i], P[i], dPdz[i], 0.0, gd[i], gz};
    segflux_result r;
    if (segflux_evaluate(laws, &grain, &s, SEGFLUX_POLICY_ERROR, &r) != SEGFLUX_OK || r.F_seg != F_seg[i] ||
        r.w != w[i] || r.D != D[i])
      ok = 0;
  }
  printf("check 2 (batch equals one-point calls): %s\n", ok ? "ok" : "FAILED");
  passed += ok;
  /* 3. large grains rise */
  ok = 1;
  for (int i = 0; i < N; ++i) ok &= w[i] > 0.0;
  printf("check 3 (w > 0: large grains rise): %s\n", ok ? "ok" : "FAILED");
  passed += ok;
  /* 4. R = 2 refused */
  {
    const segflux_grain r2 = {d, 2.0 * d, rho};
    const segflux_status st = segflux_evaluate_batch(laws, &r2, N, mu, P, dPdz, NULL, gd, gzs, SEGFLUX_POLICY_ERROR,
                                                     scratch[0], scratch[1], scratch[2], NULL, NULL, &bad);
    ok = st == SEGFLUX_ERR_OUT_OF_RANGE && strstr(segflux_last_error(), "1, 4") != NULL;
    printf("check 4 (R = 2 refused): %s (\"%s\")\n", ok ? "ok" : "FAILED", segflux_last_error());
    passed += ok;
  }

  segflux_laws_free(laws);
  printf("segflux-embed-c: %d of 4 checks passed\n", passed);
  return passed == 4 ? 0 : 1;
}
