#!/usr/bin/python3
"""GFP 2016 fig. 3: F_seg against −(π d_c²/4) ∂P/∂z (vertical gravity) and
against −(π d_c²/4) ∂|τ|/∂z (horizontal gravity), coloured by μ, d_c = 4d.
Usage: fig3.py LAWS.h5 [-o fig3.png]"""
import math

from figlib import args, finite, plt, runs, save

a = args("fig3", "segregation force against the buoyancy-like forces")
rs = [r for r in runs(a.laws) if r["experiment"] == "segregation" and abs(r["ratio"] - 4) < 1e-6]
fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
for k, (grav, grad, lab) in enumerate((("vertical", "dPdz", "P"), ("horizontal", "dtaudz", "|\\tau|"))):
    sel = [r for r in rs if r["gravity"] == grav and finite(r["F_seg"], r[grad])]
    d = [1.5e-3 * 4] * len(sel)  # d_c = 4 d for the rows kept
    x = [-math.pi * dc * dc / 4 * r[grad] for dc, r in zip(d, sel)]
    if sel:
        ax[k].errorbar(x, [r["F_seg"] for r in sel], yerr=[r["F_seg_err"] for r in sel], fmt="none", ecolor="gray")
        sc = ax[k].scatter(x, [r["F_seg"] for r in sel], c=[r["mu"] for r in sel], cmap="viridis", zorder=3)
        fig.colorbar(sc, ax=ax[k], label="$\\mu$")
        w = [r["weight"] for r in sel if finite(r["weight"]) and r["weight"] > 0]
        for wi in sorted(set(round(v, 6) for v in w)):
            ax[k].axhline(wi if grav == "vertical" else -wi, color="k", ls=":", lw=0.8)
    ax[k].axhline(0, color="k", lw=0.5)
    ax[k].set(xlabel=f"$-(\\pi d_c^2/4)\\,\\partial {lab}/\\partial z$ [N]", ylabel="$F_{seg}$ [N]",
              title=f"({'ab'[k]}) {grav} gravity, $d_c = 4d$ ({len(sel)} runs)")
save(fig, a.output)
