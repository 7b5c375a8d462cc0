#!/usr/bin/python3
"""GFP 2016 fig. 6: F and G against the size ratio d_c/d (runs of every ratio,
coloured by μ; the law-file nodes nearest μ = 0.41; the constraints F(μ, 1) =
1/φ and G(μ, 1) = 0). Usage: fig6.py LAWS.h5 [-o fig6.png]"""
import numpy as np

from figlib import args, finite, plt, rheology, runs, save, table

a = args("fig6", "F and G against the size ratio")
rs = runs(a.laws)
rh = rheology(a.laws)
fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
for k, role in enumerate(("F", "G")):
    pts = [r for r in rs if r["role"] == role and r["status"] == "used" and finite(r["scaled"], r["ratio"])]
    if pts:
        ax[k].errorbar([r["ratio"] for r in pts], [r["scaled"] for r in pts], yerr=[r["scaled_err"] for r in pts],
                       fmt="none", ecolor="gray")
        sc = ax[k].scatter([r["ratio"] for r in pts], [r["scaled"] for r in pts], c=[r["mu"] for r in pts],
                           cmap="viridis", zorder=3, label="runs")
        fig.colorbar(sc, ax=ax[k], label="$\\mu$")
    t = table(a.laws, role)
    if t is not None:
        x, ratios, v, e, c = t
        i = int(np.argmin(np.abs(x - 0.41)))
        m = c[:, i] > 0
        ax[k].errorbar(ratios[m], v[m, i], yerr=e[m, i], fmt="s", mfc="none", mec="k", ecolor="k", capsize=3,
                       label=f"law nodes, $\\mu$ = {x[i]:.3f}")
    phi = rh["phi_c"] - rh["a_phi"] * 0.05  # φ at a dense-flow I, for the R = 1 constraint
    ax[k].plot([1], [1 / phi if role == "F" else 0.0], "r*", ms=12,
               label="$\\mathcal{F}(\\mu,1) = 1/\\phi$" if role == "F" else "$\\mathcal{G}(\\mu,1) = 0$")
    ax[k].axhline(0, color="k", lw=0.5)
    ax[k].set_xscale("log")
    ax[k].set(xlabel="$d_c/d$", ylabel=f"$\\mathcal{{{role}}}$", title=f"({'ab'[k]}) {role}")
    ax[k].legend(fontsize=8)
save(fig, a.output)
