#!/usr/bin/python3
"""GFP 2016 fig. 6: F and G against the size ratio d_c/d: the points of every ratio
(errors × the seed-ensemble factor, coloured by μ), at R = 4 the chosen smooth fit ±1σ
at μ = 0.41 (when measured there), the binned nodes of the other ratios, and the exact
constraints F(μ, 1) = 1/φ(μ) (at the R = 1 points' μ) and G(μ, 1) = 0.
Usage: fig6.py LAWS.h5 [-o fig6.png]"""
import numpy as np

from figlib import args, finite, nodes, phi_of_mu, plt, rheology, runs, save, smooth_eval, smooth_fits

MU = 0.41
a = args("fig6", "F and G against the size ratio")
rs = runs(a.laws)
rh = rheology(a.laws)
nd = nodes(a.laws)
fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
for k, role in enumerate(("F", "G")):
    pts = [r for r in rs if r["role"] == role and finite(r["scaled"], r["ratio"], r["scaled_err"])
           and (r["status"] == "used" or r["status"].startswith("R = 1"))]
    if pts:
        ax[k].errorbar([r["ratio"] for r in pts], [r["scaled"] for r in pts], yerr=[r["scaled_err"] for r in pts],
                       fmt="none", ecolor="gray", capsize=2)
        sc = ax[k].scatter([r["ratio"] for r in pts], [r["scaled"] for r in pts], c=[r["mu"] for r in pts],
                           cmap="viridis", zorder=3, label="points")
        fig.colorbar(sc, ax=ax[k], label="$\\mu$")
    for f in smooth_fits(a.laws, role):
        if f["chosen"] and f["mu_min"] <= MU <= f["mu_max"]:
            y, s = smooth_eval(f, MU)
            ax[k].errorbar([f["ratio"]], [y], yerr=[s], fmt="D", color="tab:red", capsize=4, zorder=4,
                           label=f"{f['form']} fit at $\\mu$ = {MU} ($\\pm 1\\sigma$)")
    other = [n for n in nd if n["table"] == role and not n["fitted"]]
    if other:
        ax[k].errorbar([n["ratio"] for n in other], [n["value"] for n in other], yerr=[n["stderr"] for n in other],
                       fmt="s", mfc="none", mec="k", ecolor="k", capsize=3, label="binned nodes (no fit)")
    unit = [r for r in pts if abs(r["ratio"] - 1) < 1e-6]
    mus = [r["mu"] for r in unit] or [MU]
    ax[k].plot([1] * len(mus), [1 / phi_of_mu(rh, m) if role == "F" else 0.0 for m in mus], "r*", ms=12, zorder=5,
               label="$\\mathcal{F}(\\mu,1) = 1/\\phi(\\mu)$" if role == "F" else "$\\mathcal{G}(\\mu,1) = 0$")
    ax[k].axhline(0, color="k", lw=0.5)
    ax[k].set_xscale("log")
    ax[k].set(xlabel="$d_c/d$", ylabel=f"$\\mathcal{{{role}}}$", title=f"({'ab'[k]}) {role}")
    ax[k].legend(fontsize=7)
save(fig, a.output)
