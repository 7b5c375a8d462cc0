#!/usr/bin/python3
"""GFP 2016 fig. 4: F = −F_seg/((π d_c²/4) ∂P/∂z) and G = −F_seg/((π d_c²/4) ∂|τ|/∂z)
against μ at d_c = 4d: the points (one per trapped intruder, errors × the seed-ensemble
factor r), the binned nodes (LAWS.nodes.csv), the chosen smooth fit with its 1σ band
(delta method on the covariance in LAWS.fit.toml) over the measured μ range, and the
paper's fits F = 2.4 + 0.73 exp(−(μ−μ_c)/0.051), G = −(2 + 5.5 exp(−(μ−μ_c)/0.076)).
Usage: fig4.py LAWS.h5 [-o fig4.png]"""
import numpy as np

from figlib import args, finite, nodes, paper_F, paper_G, plt, runs, save, smooth_eval, smooth_fits

a = args("fig4", "F and G against mu")
rs = runs(a.laws)
nd = nodes(a.laws)
fig, ax = plt.subplots(figsize=(7.5, 5.5))
for role, col, fit in (("F", "tab:red", paper_F), ("G", "tab:gray", paper_G)):
    used = [r for r in rs if r["role"] == role and abs(r["ratio"] - 4) < 1e-6 and r["status"] == "used"
            and finite(r["scaled"], r["scaled_err"])]
    if used:
        ax.errorbar([r["mu"] for r in used], [r["scaled"] for r in used],
                    xerr=[r["mu_err"] if finite(r["mu_err"]) else 0 for r in used],
                    yerr=[r["scaled_err"] for r in used], fmt="o", color=col, alpha=0.45, ms=4, capsize=2,
                    label=f"{role}: points ({len(used)})")
    bn = [n for n in nd if n["table"] == role and abs(n["ratio"] - 4) < 1e-6]
    if bn:
        ax.errorbar([n["mu"] for n in bn], [n["value"] for n in bn], yerr=[n["stderr"] for n in bn], fmt="s",
                    mfc="none", mec=col, ecolor=col, ms=8, capsize=3, label=f"{role}: binned nodes")
    for f in smooth_fits(a.laws, role, 4.0):
        mu = np.linspace(f["mu_min"], f["mu_max"], 200)
        ys = np.array([smooth_eval(f, m) for m in mu])
        if f["chosen"]:
            ax.plot(mu, ys[:, 0], "-", color=col, lw=2,
                    label=f"{role}: {f['form']} fit (chosen), $\\chi^2$/dof = {f['chi2']:.1f}/{f['dof']}")
            ax.fill_between(mu, ys[:, 0] - ys[:, 1], ys[:, 0] + ys[:, 1], color=col, alpha=0.2, lw=0)
        else:
            ax.plot(mu, ys[:, 0], ":", color=col, lw=1, label=f"{role}: {f['form']} (loo {f['loo']:.2f})")
    mu = np.linspace(0.28, 0.55, 200)
    ax.plot(mu, [fit(m) for m in mu], "--", color="k" if role == "F" else "tab:blue", lw=1.2,
            label=f"{role}: GFP 2016 fit")
ax.axhline(0, color="k", lw=0.5)
ax.set(xlabel="$\\mu = |\\tau|/P$", ylabel="$\\mathcal{F}$, $\\mathcal{G}$", title="$d_c = 4d$")
ax.legend(fontsize=7, ncol=2)
save(fig, a.output)
