#!/usr/bin/python3
"""Draw the DEM error-vs-cost figure of `segflux bench dem`.

Usage: plot_dem_cost.py dem_error_vs_cost.csv out.png

Reads the CSV (quantity, strain, cpu_s, mean, stderr, samples, blocks, reliable)
and plots, log-log, the relative standard error |stderr/mean| of each quantity
against the CPU seconds of its measurement prefix. Filled markers: the block
average had enough blocks (reliable = 1); open markers: too few blocks. Dashed:
the 1/sqrt(t) line through each curve's last reliable point (the rate of an
error of the mean of a stationary, correlated series).
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: plot_dem_cost.py dem_error_vs_cost.csv out.png")
    rows = {}
    with open(argv[1], newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["quantity"], []).append(r)
    if not rows:
        sys.exit(f"{argv[1]}: no rows")
    labels = {"F_seg_spring": "F_seg, spring k(z - z0) - m_c g_z",
              "F_seg_contact": "F_seg, mean contact force",
              "mu": "mu = <|tau|>/<P> (rheology point)"}
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for q, rs in rows.items():
        pts = [(float(r["cpu_s"]), abs(float(r["stderr"]) / float(r["mean"])), r["reliable"] == "1")
               for r in rs if float(r["cpu_s"]) > 0 and float(r["mean"]) != 0 and float(r["stderr"]) > 0]
        if not pts:
            continue
        x = [p[0] for p in pts]
        y = [p[1] for p in pts]
        line, = ax.plot(x, y, "-", label=labels.get(q, q))
        c = line.get_color()
        ax.plot([p[0] for p in pts if p[2]], [p[1] for p in pts if p[2]], "o", color=c)
        ax.plot([p[0] for p in pts if not p[2]], [p[1] for p in pts if not p[2]], "o", mfc="none", color=c)
        ref = [p for p in pts if p[2]] or pts
        x1, y1 = ref[-1][0], ref[-1][1]
        ax.plot([x[0], x[-1]], [y1 * (x1 / x[0]) ** 0.5, y1 * (x1 / x[-1]) ** 0.5], "--", color=c, lw=0.8)
    ax.plot([], [], "k--", lw=0.8, label="1/sqrt(t)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU seconds of the measurement (1 thread)")
    ax.set_ylabel("relative standard error (block averaging)")
    ax.set_title("segflux bench dem: statistical error against cost")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=120)


if __name__ == "__main__":
    main(sys.argv)
