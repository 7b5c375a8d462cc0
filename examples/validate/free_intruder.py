#!/usr/bin/python3
"""A free intruder in the DEM against `segflux predict` (issue 16, end to end).

The DEM runs (experiment = "free_intruder", examples/validate/runs/seedN/: the
experiment file, summary.toml and trajectory.h5 — run.h5 reduced to its root and
/summary attributes and the /series the script reads, same layout) release an
R = 4 intruder at mid-gap after the spin-up in the paper's campaign cell (40 d, 1700
grains, P0 = 1600 Pa, V = 2.5 m/s, g = 7.5 m/s² down). The prediction integrates
dz/dt = w(z) from the release height, w(z) and D(z) from `segflux predict` on the
matching plane-shear scene (examples/validate/paper_cell.toml: h = the runs' mean gap),
with the diffusive spread ±√(2 ∫D dt).

Usage (from the repository root, after a build):
    build/segflux predict examples/validate/paper_cell.toml -o /tmp/paper_cell
    /usr/bin/python3 examples/validate/free_intruder.py /tmp/paper_cell/profile.h5 \
        examples/validate/runs/seed*/trajectory.h5 -o examples/validate/free_intruder.png
(a run's own DIR/run.h5 works the same). A run: segflux dem examples/validate/runs/seedN/experiment.toml -o DIR

Prints each run's release height and mean rise velocity, the ensemble's mean rise
velocity (error: the seeds' standard error), the predicted one over the same heights,
their ratio, and the drag coefficients: the law's, C_d = F_net γ̇/(μ P w) from the
predicted profile, and the one the free intruder implies with the same F_net, γ̇, μ, P;
the seeds' spread against 2 ∫D dt; and the time over which the trapped intruder relaxes
from its compaction height to its trap during the spin-up (C_d μ P / k strains).
"""
import argparse
import math

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_run(path):
    with h5py.File(path, "r") as f:
        s = dict(f["summary"].attrs)
        ser = f["series"]
        t = ser["t"][:]
        z = ser["intruder_z"][:]
        wz = ser["steady_window_intruder_z"][:]
        wg = ser["steady_window_gap"][:]
        we = ser["steady_window_strain"][:]
        cfg = {k: f.attrs[k] for k in f.attrs if str(k).startswith("config.")}
    gap = float(s["gap"])
    bottom = float(s["z_release"]) - float(s["z_release_over_h"]) * gap
    t0 = t[-1] - float(s["measure_time"])
    return {
        "path": path,
        "seed": int(cfg.get("config.seed", -1)),
        "tau": np.concatenate([[0.0], t - t0]),  # time since the release [s]
        "zeta": np.concatenate([[float(s["z_release"])], z]) - bottom,  # height above the bottom surface [m]
        "gap": gap,
        "rise": float(s["rise_velocity"]),
        "rise_err": float(s["rise_velocity_err"]),
        "gamma_dot": float(s["gamma_dot"]),
        "mu_bulk": float(s["mu_bulk"]),
        "P_bulk": float(s["P_bulk"]),
        "m_c": float(s["m_c"]),
        "weight": float(s["weight"]),
        "k": float(cfg.get("config.intruder.k", 810.0)),
        "z0": float(s["z0"]) - bottom,  # the trap's centre at the release
        "window_zeta": wz - bottom,  # each 1-strain window's mean height
        "window_centre": float(cfg.get("config.intruder.z0", 0.5)) * wg,  # the trap's centre in it (a gap fraction)
        "window_time": np.cumsum(np.diff(np.concatenate([[0.0], we])) * wg / float(cfg.get("config.cell.V", 2.5))),
        "reached_top": bool(s["reached_top"]),
        "stop": float(s["stop"]),
    }


def integrate(zeta0, T, zp, wp, Dp, ztop, n=4000):
    """dζ/dt = w(ζ), d(σ²)/dt = 2 D(ζ) by RK4 on a uniform grid of n steps up to T; ζ stops at ztop."""
    w = lambda x: np.interp(x, zp, wp)  # noqa: E731
    D = lambda x: np.interp(x, zp, Dp)  # noqa: E731
    ts = np.linspace(0.0, T, n + 1)
    dt = ts[1] - ts[0]
    z = np.empty_like(ts)
    s2 = np.zeros_like(ts)
    z[0] = zeta0
    for i in range(n):
        k1 = w(z[i])
        k2 = w(z[i] + 0.5 * dt * k1)
        k3 = w(z[i] + 0.5 * dt * k2)
        k4 = w(z[i] + dt * k3)
        z[i + 1] = min(z[i] + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6, ztop)
        s2[i + 1] = s2[i] + dt * (D(z[i]) + 4 * D(0.5 * (z[i] + z[i + 1])) + D(z[i + 1])) / 3  # 2∫D dt, Simpson
    return ts, z, np.sqrt(s2)


def predicted_mean_velocity(z_a, z_b, zp, wp):
    """The time-averaged velocity of a grain moving from z_a to z_b at w(z): (z_b − z_a)/∫dz/w."""
    if z_b == z_a:
        return float(np.interp(z_a, zp, wp))
    zz = np.linspace(min(z_a, z_b), max(z_a, z_b), 2001)
    return abs(z_b - z_a) / np.trapz(1.0 / np.interp(zz, zp, wp), zz)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("profile", help="profile.h5 of segflux predict on examples/validate/paper_cell.toml")
    ap.add_argument("runs", nargs="+", help="run.h5 (or trajectory.h5) of the free-intruder DEM runs")
    ap.add_argument("-o", "--output", default="free_intruder.png")
    a = ap.parse_args()

    with h5py.File(a.profile, "r") as f:
        zp, wp, Dp = f["z"][:], f["w"][:], f["D"][:]
        Fp, Pp, mup, gdp = f["F_seg"][:], f["P"][:], f["mu"][:], f["gammadot"][:]
    runs = [read_run(p) for p in a.runs]
    n = len(runs)
    if n < 2:
        raise SystemExit("free_intruder.py: need at least two runs for a seed-to-seed error")

    # the measured trajectories on a common time grid (the samples are 0.02 strain apart,
    # i.e. at slightly different times in gaps that differ by a few tenths of a d)
    T = min(r["tau"][-1] for r in runs)
    grid = np.linspace(0.0, T, 400)
    Z = np.array([np.interp(grid, r["tau"], r["zeta"]) for r in runs])
    zmean = Z.mean(axis=0)
    zse = Z.std(axis=0, ddof=1) / math.sqrt(n)

    h = float(np.mean([r["gap"] for r in runs]))
    print(f"{n} runs, mean gap h = {h * 1e3:.3f} mm (scene h = {zp[-1] + 0.5 * (zp[1] - zp[0]):.4g} m), "
          f"common measured time {T:.3f} s")
    for r in runs:
        print(f"  seed {r['seed']}: released at {r['zeta'][0] * 1e3:.2f} mm ({r['zeta'][0] / r['gap']:.3f} h), "
              f"last at {r['zeta'][-1] * 1e3:.2f} mm after {r['tau'][-1]:.3f} s: "
              f"rise velocity {r['rise'] * 1e3:.3f} ± {r['rise_err'] * 1e3:.2f} mm/s (own error)"
              f"{', reached the top' if r['reached_top'] else ''}")

    # measured mean rise velocity: each run's (z_last − z_release)/T, the seeds' mean and standard error
    v = np.array([r["rise"] for r in runs])
    v_mean, v_se = v.mean(), v.std(ddof=1) / math.sqrt(n)
    # predicted over the same heights (each run's range), then averaged the same way
    vp = np.array([predicted_mean_velocity(r["zeta"][0], r["zeta"][-1], zp, wp) for r in runs])
    vp_mean = vp.mean()
    ratio = v_mean / vp_mean
    print(f"measured mean rise velocity: {v_mean * 1e3:.3f} ± {v_se * 1e3:.3f} mm/s (seed-to-seed standard error, "
          f"n = {n})")
    print(f"predicted over the same heights: {vp_mean * 1e3:.3f} mm/s (w at the mean release height "
          f"{np.interp(zmean[0], zp, wp) * 1e3:.3f} mm/s)")
    print(f"ratio measured/predicted: {ratio:.3f} ± {v_se / vp_mean:.3f}")

    # the seeds' spread of the displacement at T against the predicted 2 ∫D dt (each seed's
    # own drift is not known: the spread about the mean drift, n − 1 degrees of freedom)
    disp = Z[:, -1] - Z[:, 0]
    D_meas = float(np.var(disp, ddof=1) / (2 * T))
    print(f"intruder diffusivity from the seeds' spread at T: D = {D_meas:.3g} m²/s (± {math.sqrt(2 / (n - 1)) * 100:.0f} %, "
          f"chi-square with {n - 1} dof); the law's D at the release height {np.interp(zmean[0], zp, Dp):.3g} m²/s")

    # the prediction from the mean release height, with its diffusive spread
    # (up to the stop height of the runs, as they stop there)
    ztop = float(np.mean([r["stop"] * r["gap"] for r in runs]))
    ts, zs, sig = integrate(zmean[0], T, zp, wp, Dp, ztop)

    # forces and drag at the release height (mid-gap)
    zr = float(zmean[0])
    m_c, W = runs[0]["m_c"], runs[0]["weight"]
    F_law = float(np.interp(zr, zp, Fp))
    P_l, mu_l, gd_l, w_l = (float(np.interp(zr, zp, q)) for q in (Pp, mup, gdp, wp))
    Cd_law = (F_law - W) * gd_l / (mu_l * P_l * w_l)
    # The trapped intruder during the spin-up relaxes from its compaction height to its
    # trap: overdamped, ξ ż = −k (z − z_eq), so z − z0 = a + b exp(−γ/τ) with τ = ξ γ̇/k
    # strains = C_d μ P/k. Fitted to the seeds' mean over the windows (1 strain each,
    # the first two, the ramp, skipped): τ on a grid, a and b by linear least squares.
    nw = min(len(r["window_zeta"]) for r in runs)
    ext = np.mean([r["window_zeta"][:nw] - r["window_centre"][:nw] for r in runs], axis=0)
    gam = np.arange(1, nw + 1, dtype=float)  # window ends, strain
    sel = gam > 2
    best = None
    for tau in np.linspace(0.3, 40, 800):
        A = np.vstack([np.ones(sel.sum()), np.exp(-gam[sel] / tau)]).T
        c, *_ = np.linalg.lstsq(A, ext[sel], rcond=None)
        rss = float(np.sum((ext[sel] - A @ c) ** 2))
        if best is None or rss < best[0]:
            best = (rss, tau, c)
    _, tau_r, (a_r, b_r) = best
    k_t = runs[0]["k"]
    P_pre, mu_pre, gd_pre, w_pre = (float(np.interp(zr, zp, q)) for q in (Pp, mup, gdp, wp))
    Cd_law_pre = (F_law - W) * gd_pre / (mu_pre * P_pre * w_pre)
    print(f"at the release height {zr * 1e3:.2f} mm: the law's F_seg = {F_law:.3f} N/m, weight m_c g = {W:.3f} N/m, "
          f"F_net = {F_law - W:.3f} N/m")
    print(f"  the trapped intruder's relaxation in the spin-up (seeds' mean, {nw} windows): z − z0 = "
          f"{a_r * 1e3:.2f} + {b_r * 1e3:.2f} exp(−γ/{tau_r:.2f}) mm; its end, k a + m_c g = {k_t * a_r + W:.3f} N/m "
          f"(the trap's F_seg if it had settled)")
    print(f"    (a single exponential fits the relaxation from the compaction height only roughly: its asymptote is "
          f"not a force measurement; τ says how slowly the trapped intruder moves, against "
          f"C_d μ P/k = {Cd_law_pre * mu_pre * P_pre / k_t:.2f} strains with the law's C_d)")
    print(f"  continuum there: P = {P_l:.0f} Pa, mu = {mu_l:.4f}, gamma_dot = {gd_l:.2f} 1/s, I = "
          f"{gd_l * 1.5e-3 / math.sqrt(P_l / 2500):.4f}, w = {w_l * 1e3:.2f} mm/s; the law's C_d = F_net γ̇/(μ P w) = "
          f"{Cd_law:.3f}")
    gd_b, mu_b, P_b = (float(np.mean([r[q] for r in runs])) for q in ("gamma_dot", "mu_bulk", "P_bulk"))
    for label, gd, mu, P in (("the continuum's γ̇, μ, P", gd_l, mu_l, P_l), ("the DEM's bulk γ̇, μ, P", gd_b, mu_b, P_b)):
        cd = (F_law - W) * gd / (mu * P * v_mean)
        print(f"  C_d implied by the free intruder (the law's F_net, {label}): {cd:.2f} ± {cd * v_se / v_mean:.2f} "
              f"(rise-velocity error only)")
    print(f"  C_d of the trapped relaxation, τ k/(μ P): {tau_r * k_t / (mu_l * P_l):.2f} (the continuum's μ, P), "
          f"{tau_r * k_t / (mu_b * P_b):.2f} (the DEM's bulk)")

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for r in runs:
        ax.plot(r["tau"], r["zeta"] * 1e3, color="0.75", lw=0.6)
    ax.fill_between(grid, (zmean - zse) * 1e3, (zmean + zse) * 1e3, color="C0", alpha=0.35,
                    label=f"DEM: mean of {n} seeds ± standard error")
    ax.plot(grid, zmean * 1e3, color="C0", lw=1.5)
    ax.plot(ts, zs * 1e3, color="C3", lw=1.5, label="segflux predict: dz/dt = w(z)")
    ax.fill_between(ts, (zs - sig) * 1e3, (zs + sig) * 1e3, color="C3", alpha=0.12,
                    label=r"prediction $\pm\sqrt{2\int D\,dt}$ (one grain)")
    ax.axhline(h * 1e3, color="k", lw=0.8)
    ax.axhline(ztop * 1e3, color="k", lw=0.5, ls=":")
    ax.set_xlabel("time since release t [s]")
    ax.set_ylabel("intruder height above the bottom wall z [mm]")
    ax.set_title(f"free R = 4 intruder, P0 = 1600 Pa, V = 2.5 m/s, g = 7.5 m/s²: "
                 f"measured/predicted = {ratio:.2f} ± {v_se / vp_mean:.2f}", fontsize=8)
    ax.set_ylim(0, h * 1e3 * 1.02)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(a.output, dpi=130)
    print(f"wrote {a.output}")


if __name__ == "__main__":
    main()
