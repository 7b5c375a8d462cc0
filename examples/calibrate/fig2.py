#!/usr/bin/python3
"""GFP 2016 fig. 2: μ(I) and φ(I) at g = 0 with the fitted rheology, and the
velocity and stress profiles for g = 0, vertical and horizontal gravity.
Usage: fig2.py LAWS.h5 [-o fig2.png]"""
import numpy as np

from figlib import args, finite, fit_report, mu_of_I, plt, profiles, rheology, runs, save

a = args("fig2", "rheology and profiles")
rs = runs(a.laws)
rh = rheology(a.laws)
mu_col = fit_report(a.laws).get("rheology", {}).get("mu_column", "mu")  # what the μ(I) fit used
fig, ax = plt.subplots(2, 4, figsize=(15, 7))
pts = [r for r in rs if r["experiment"] == "rheology" and r["gravity"] == "none" and finite(r["I"], r["mu"])]
used = [r for r in pts if r["status"] == "used"]
other = [r for r in pts if r["status"] != "used"]
for sel, mk, lab in ((used, "o", "fitted"), (other, "x", "not fitted")):
    if sel:
        I = [r["I"] for r in sel]
        ax[0, 0].errorbar(I, [r[mu_col] for r in sel], xerr=[r["I_err"] for r in sel],
                          yerr=[r[mu_col + "_err"] for r in sel], fmt=mk, label=f"{lab} ({mu_col})")
        ax[1, 0].errorbar(I, [r["phi"] for r in sel], xerr=[r["I_err"] for r in sel],
                          yerr=[r["phi_err"] for r in sel], fmt=mk, label=lab)
Imax = max([r["I"] for r in pts] + [0.25])
Ig = np.linspace(1e-4, Imax, 200)
ax[0, 0].plot(Ig, [mu_of_I(rh, I) for I in Ig], "k-",
              label=f"{rh['form']}: $\\mu_c$ = {rh['mu_c']:.3f} ± {rh['mu_c_err']:.3f}")
ax[1, 0].plot(Ig, rh["phi_c"] - rh["a_phi"] * Ig, "k-",
              label=f"$\\phi_c$ = {rh['phi_c']:.3f} ± {rh['phi_c_err']:.3f}")
ax[0, 0].axhline(0.28, color="gray", ls=":", label="paper $\\mu_c$ = 0.28")
ax[1, 0].axhline(0.82, color="gray", ls=":", label="paper $\\phi_c$ = 0.82")
ax[0, 0].set(xlabel="I", ylabel="$\\mu = |\\tau|/P$", title="(a) g = 0")
ax[1, 0].set(xlabel="I", ylabel="$\\phi$", title="(b) g = 0")
ax[0, 0].legend(fontsize=7)
ax[1, 0].legend(fontsize=7)


def pick(gravity):
    """A run with this gravity and profiles, preferring rheology runs at V = 2.5."""
    cand = [r for r in rs if r["gravity"] == gravity]
    cand.sort(key=lambda r: (r["experiment"] != "rheology", abs(r["V"] - 2.5) if finite(r["V"]) else 9))
    for r in cand:
        p = profiles(r["dir"])
        if p is not None:
            return r, p
    return None, None


for col, (grav, title) in enumerate((("none", "g = 0"), ("vertical", "vertical g"), ("horizontal", "horizontal g")),
                                    start=1):
    r, p = pick(grav)
    if r is None:
        ax[0, col].set_title(f"{title}: no run with profiles")
        ax[1, col].set_title(f"{title}: no run with profiles")
        continue
    z = p["z"] - p["z"].min()
    h = z.max() if z.max() > 0 else 1.0
    ax[0, col].errorbar(p["vx"] / r["V"], z / h, xerr=p["vx_err"] / r["V"], fmt=".-")
    ax[0, col].set(xlabel="$v_x/V$", ylabel="z/h", title=f"({'ceg'[col - 1]}) {title}")
    ax[0, col].text(0.02, 0.98, r["run"], transform=ax[0, col].transAxes, fontsize=6, va="top")
    ax[1, col].errorbar(p["P"], z / h, xerr=p["P_err"], fmt=".-", label="P")
    ax[1, col].errorbar(np.abs(p["tau"]), z / h, xerr=p["tau_err"], fmt=".-", label="|τ|")
    ax[1, col].set(xlabel="stress [Pa]", ylabel="z/h", title=f"({'dfh'[col - 1]}) {title}")
    ax[1, col].legend(fontsize=7)
save(fig, a.output)
