#!/usr/bin/python3
"""GFP 2016 fig. 5: measured F_seg against eq. (3.3) with the fitted F and G
(LAWS.additivity.csv), inclined gravity coloured by θ, vertical (×) and
horizontal (+) runs as in the paper. Usage: fig5.py LAWS.h5 [-o fig5.png]"""
from figlib import additivity, args, finite, plt, save

a = args("fig5", "additivity of the two terms")
rows = [r for r in additivity(a.laws) if finite(r["F_seg"], r["F_seg_th"])]
fig, ax = plt.subplots(figsize=(6.5, 5.5))
lo, hi = 0.0, 0.0
for kind, mk in (("vertical", "x"), ("horizontal", "+")):
    sel = [r for r in rows if r["kind"] == kind]
    if sel:
        ax.plot([r["F_seg_th"] for r in sel], [r["F_seg"] for r in sel], mk, color="k", label=f"{kind} g")
inc = [r for r in rows if r["kind"] == "inclined"]
if inc:
    ax.errorbar([r["F_seg_th"] for r in inc], [r["F_seg"] for r in inc], xerr=[r["F_seg_th_err"] for r in inc],
                yerr=[r["F_seg_err"] for r in inc], fmt="none", ecolor="gray", zorder=1)
    sc = ax.scatter([r["F_seg_th"] for r in inc], [r["F_seg"] for r in inc], c=[r["theta_deg"] for r in inc],
                    cmap="plasma", vmin=0, vmax=90, zorder=3,
                    marker="o", label="inclined g")
    fig.colorbar(sc, ax=ax, label="θ from −z [deg]")
for r in rows:
    lo, hi = min(lo, r["F_seg"], r["F_seg_th"]), max(hi, r["F_seg"], r["F_seg_th"])
pad = 0.05 * (hi - lo if hi > lo else 1)
ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=0.8, label="$F_{seg} = F^{th}_{seg}$")
ax.set(xlabel="$F^{th}_{seg}$ from eq. (3.3) [N]", ylabel="measured $F_{seg}$ [N]",
       title=f"additivity ({len(inc)} inclined runs)")
ax.legend(fontsize=8)
save(fig, a.output)
