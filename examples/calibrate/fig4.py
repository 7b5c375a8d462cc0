#!/usr/bin/python3
"""GFP 2016 fig. 4: F = −F_seg/((π d_c²/4) ∂P/∂z) and G = −F_seg/((π d_c²/4) ∂|τ|/∂z)
against μ at d_c = 4d: the runs, the law-file nodes (± stderr) and the paper's fits
F = 2.4 + 0.73 exp(−(μ−μ_c)/0.051), G = −(2 + 5.5 exp(−(μ−μ_c)/0.076)).
Usage: fig4.py LAWS.h5 [-o fig4.png]"""
import numpy as np

from figlib import args, finite, paper_F, paper_G, plt, runs, save, table

a = args("fig4", "F and G against mu")
rs = runs(a.laws)
fig, ax = plt.subplots(figsize=(7, 5))
for role, col, fit in (("F", "tab:red", paper_F), ("G", "tab:gray", paper_G)):
    pts = [r for r in rs if r["role"] == role and abs(r["ratio"] - 4) < 1e-6 and finite(r["scaled"])]
    used = [r for r in pts if r["status"] == "used"]
    if used:
        ax.errorbar([r["mu"] for r in used], [r["scaled"] for r in used], xerr=[r["mu_err"] for r in used],
                    yerr=[r["scaled_err"] for r in used], fmt="o", color=col, alpha=0.5, ms=4,
                    label=f"{role}: runs ({len(used)})")
    t = table(a.laws, role)
    if t is not None:
        x, ratios, v, e, c = t
        k = np.argmin(np.abs(ratios - 4))
        if abs(ratios[k] - 4) < 1e-6:
            m = c[k] > 0
            ax.errorbar(x[m], v[k][m], yerr=e[k][m], fmt="s", color=col, mec="k", ms=7, capsize=3,
                        label=f"{role}: law-file nodes")
    mu = np.linspace(0.28, 0.55, 200)
    ax.plot(mu, [fit(m) for m in mu], "-", color=col, lw=1.5, label=f"{role}: GFP 2016 fit")
ax.axhline(0, color="k", lw=0.5)
ax.set(xlabel="$\\mu = |\\tau|/P$", ylabel="$\\mathcal{F}$, $\\mathcal{G}$", title="$d_c = 4d$")
ax.legend(fontsize=8)
save(fig, a.output)
