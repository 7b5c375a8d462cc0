#!/usr/bin/python3
"""Draw a `segflux predict` profile: plot_profile.py PROFILE.h5 OUT.png [TITLE] [--report FILE]

Reads the datasets written by cli/predict.cpp and draws four panels against z:
  c      the concentration of large grains on a log axis spanning every positive
         value drawn (a steady profile often spans tens of decades): the steady
         profile, the transient one at t_end when there is one, the initial one,
         and, when profile.h5 has c_p05, c_p16, c_p50, c_p84, c_p95 (`--uncertainty`),
         the 5-95 % and 16-84 % bands of the law's uncertainty with their median.
         A cell with c = 0 has no place on a log axis: it is marked at the left
         edge and counted in the legend;
  stress P and the signed shear stress tau (and |tau| where tau changes sign);
  w, D   the segregation velocity and (dashed, top axis) the diffusivity;
  F      the segregation force F_seg and its pressure and shear parts, in the
         unit profile.h5 gives (per metre of depth of a 2D disk).
Cells whose centre is in a plug (gammadot = 0) are shaded across every panel,
behind the lines. Run by `segflux predict --plot` with /usr/bin/python3 (Debian
python3-matplotlib, python3-h5py). The output format is PNG whatever the file
name (segflux writes to a temporary name and renames it when all is done).

--report FILE writes, as JSON, what was drawn, read back from the figure (axis
ranges and scales, legend texts, the z extent of each plug band, the range of
each line, cells marked c = 0): what tests/cli/test_plot_profile.py checks.
"""
import json
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BANDS = ("c_p05", "c_p16", "c_p50", "c_p84", "c_p95")
PLUG_COLOUR = "0.88"


def attr_text(f, name, default=None):
    v = f.attrs.get(name, default)
    return v.decode() if isinstance(v, bytes) else v


def plug_spans(gammadot, faces):
    """[z_lo, z_hi] of each run of consecutive cells whose centre has gammadot = 0."""
    spans, start = [], None
    for i, g in enumerate(gammadot):
        if g == 0.0 and start is None:
            start = i
        if g != 0.0 and start is not None:
            spans.append((faces[start], faces[i]))
            start = None
    if start is not None:
        spans.append((faces[start], faces[len(gammadot)]))
    return spans


def shade_plugs(ax, spans_mm, label=None):
    for k, (a, b) in enumerate(spans_mm):
        ax.axhspan(a, b, color=PLUG_COLOUR, lw=0, zorder=0, label=label if k == 0 else None)


def main(argv):
    args = list(argv[1:])
    report_path = None
    if "--report" in args:
        k = args.index("--report")
        if k + 1 >= len(args):
            sys.stderr.write(__doc__)
            return 2
        report_path = args[k + 1]
        del args[k:k + 2]
    if len(args) not in (2, 3):
        sys.stderr.write(__doc__)
        return 2
    src, out = args[0], args[1]
    title = args[2] if len(args) == 3 else src
    with h5py.File(src, "r") as f:
        d = {k: f[k][()] for k in f.keys()}
        provisional = bool(f.attrs.get("provisional", True))
        t_end = f.attrs.get("scene.solve.t_end", None)
        method = attr_text(f, "scene.solve.method", None)
        force_unit = attr_text(f["F_seg"], "units", "N/m") if "F_seg" in f else "N/m"
        samples = f.attrs.get("uncertainty.samples", None)

    z, faces = d["z"] * 1e3, d["faces"] * 1e3  # mm
    spans_mm = plug_spans(d["gammadot"], faces)
    fig, ax = plt.subplots(1, 4, figsize=(16, 5), sharey=True)
    for a in ax:
        a.set_ylim(faces[0], faces[-1])
    ax[0].set_ylabel("z [mm]")

    # --- c, log axis over every positive value drawn -------------------------
    curves = [("steady", d["c_steady"], dict(color="k", ls="-", lw=1.6, zorder=4))]
    if "c_transient" in d:
        lab = "transient"
        if t_end is not None:
            lab += f", t = {float(t_end):g} s" + (f" ({method})" if method else "")
        curves.append((lab, d["c_transient"], dict(color="C1", ls="-", lw=1.6, zorder=5)))
    curves.append(("initial", d["c_initial"], dict(color="0.35", ls=":", lw=1.6, zorder=6)))
    has_bands = all(b in d for b in BANDS)
    drawn = [v for _, v, _ in curves] + ([d[b] for b in BANDS] if has_bands else [])
    positive = np.concatenate([v[v > 0] for v in drawn])
    lo, hi = (positive.min() / 3, positive.max() * 3) if positive.size else (1e-3, 10.0)
    if hi / lo < 100:  # a near-uniform profile: at least two decades around it
        mid = np.sqrt(lo * hi)
        lo, hi = mid / 10, mid * 10
    ax[0].set_xscale("log")
    ax[0].set_xlim(lo, hi)
    if has_bands:
        n = int(samples) if samples is not None else None
        who = f"law uncertainty ({n} samples)" if n is not None else "law uncertainty"
        floor = lambda v: np.maximum(v, lo)  # noqa: E731 (0 has no place on a log axis)
        ax[0].fill_betweenx(z, floor(d["c_p05"]), floor(d["c_p95"]), color="C0", alpha=0.18, lw=0,
                            zorder=1, label=who + ": 5-95 %")
        ax[0].fill_betweenx(z, floor(d["c_p16"]), floor(d["c_p84"]), color="C0", alpha=0.35, lw=0,
                            zorder=2, label=who + ": 16-84 %")
        p50 = d["c_p50"]
        ax[0].plot(np.where(p50 > 0, p50, np.nan), z, color="C0", ls="--", lw=1.2, zorder=3, label="median")
    zeros = {}
    for lab, v, style in curves:
        ax[0].plot(np.where(v > 0, v, np.nan), z, label=lab, **style)
        nz = int(np.count_nonzero(v == 0))
        if nz:
            zeros[lab] = nz
            ax[0].plot(np.full(nz, lo), z[v == 0], ls="none", marker="<", ms=4, color=style["color"],
                       clip_on=False, zorder=7, label=f"{lab}: {nz} cell(s) with c = 0 (off the log axis)")
    shade_plugs(ax[0], spans_mm, "plug (cell centre with gammadot = 0)")
    ax[0].set_xlabel("c (relative concentration of large grains, log)")
    ax[0].legend(loc="best", fontsize=7)

    # --- stresses: P and the signed tau ---------------------------------------
    ax[1].plot(d["P"], z, "C0-", label="P", zorder=3)
    ax[1].plot(d["tau"], z, "C3-", label="tau (signed)", zorder=3)
    if d["tau"].min() < 0 < d["tau"].max():
        ax[1].plot(np.abs(d["tau"]), z, "C3--", lw=0.9, label="|tau|", zorder=3)
    ax[1].axvline(0.0, color="0.6", lw=0.8, zorder=1)
    shade_plugs(ax[1], spans_mm)
    ax[1].set_xlabel("stress [Pa]")
    ax[1].legend(loc="best", fontsize=7)

    # --- w and D ---------------------------------------------------------------
    ax[2].plot(d["w"] * 1e3, z, "C2-", label="w [mm/s]", zorder=3)
    ax[2].axvline(0.0, color="0.6", lw=0.8, zorder=1)
    shade_plugs(ax[2], spans_mm)
    ax[2].set_xlabel("segregation velocity w [mm/s]")
    axD = ax[2].twiny()
    axD.plot(d["D"] * 1e6, z, "C4--", label="D [mm^2/s]", zorder=3)
    axD.set_xlabel("diffusivity D [mm^2/s] (dashed)")

    # --- forces (NaN in a plug: no law there) --------------------------------
    # the total wide and pale, its parts on top of it: a part equal to the total stays visible
    ax[3].plot(d["F_seg"], z, "-", color="0.55", lw=3.0, label="F_seg (total)", zorder=3)
    if "F_pressure" in d:
        ax[3].plot(d["F_pressure"], z, "C0--", lw=1.2, label="pressure part", zorder=4)
    if "F_shear" in d:
        ax[3].plot(d["F_shear"], z, "C3:", lw=1.5, label="shear part", zorder=4)
    ax[3].axvline(0.0, color="0.6", lw=0.8, zorder=1)
    shade_plugs(ax[3], spans_mm)
    ax[3].set_xlabel(f"segregation force [{force_unit}]")
    ax[3].legend(loc="best", fontsize=7)

    fig.suptitle(title + ("  [provisional laws]" if provisional else ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, format="png", dpi=110)
    if report_path:
        with open(report_path, "w") as r:
            json.dump(report(fig, list(ax) + [axD], zeros), r, indent=1)
    return 0


def report(fig, axes, zeros):
    """What the figure holds, read back from its artists."""
    names = ["c", "stress", "w", "force", "D"]
    rep = {"panels": {}, "zero_cells": zeros}
    for name, a in zip(names, axes):
        lines = []
        for ln in a.get_lines():
            x = np.asarray(ln.get_xdata(), dtype=float)
            y = np.asarray(ln.get_ydata(), dtype=float)
            ok = np.isfinite(x)
            if x.size == 2 and x[0] == x[1] and list(y) == [0, 1]:  # an axvline (reference)
                continue
            lines.append({"label": ln.get_label(), "zorder": ln.get_zorder(),
                          "x_min": float(x[ok].min()) if ok.any() else None,
                          "x_max": float(x[ok].max()) if ok.any() else None,
                          "points": int(ok.sum())})
        spans = []
        fills = []
        for p in a.patches + a.collections:
            if isinstance(p, matplotlib.patches.Polygon) and p.get_zorder() == 0:
                ys = p.get_xy()[:, 1]
                spans.append({"z_lo": float(ys.min()), "z_hi": float(ys.max()), "zorder": p.get_zorder()})
            elif isinstance(p, matplotlib.collections.PolyCollection):
                fills.append({"label": p.get_label(), "zorder": p.get_zorder()})
        leg = a.get_legend()
        rep["panels"][name] = {
            "xscale": a.get_xscale(), "xlim": [float(v) for v in a.get_xlim()],
            "ylim": [float(v) for v in a.get_ylim()], "xlabel": a.get_xlabel(),
            "legend": [t.get_text() for t in leg.get_texts()] if leg else [],
            "lines": lines, "plug_bands": spans, "fills": fills}
    return rep


if __name__ == "__main__":
    sys.exit(main(sys.argv))
