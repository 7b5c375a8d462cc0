#!/usr/bin/python3
"""Work-precision diagram of `segflux bench solvers`.

usage: plot_work_precision.py work_precision.csv out.png [--n N]

One row of panels per scene; left: runs to t_long, error against the steady
state of the discretisation; right: runs to t_short, time-integration error
(against cvode at rtol 1e-11 on the same grid). Error against wall time,
log-log, one curve per method (points ordered by tolerance), grid size N.
"""
import argparse
import csv
import math
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # the CLI turns the exit status into an error message
    sys.stderr.write("plot_work_precision.py: matplotlib is missing (%s); "
                     "install python3-matplotlib and run with /usr/bin/python3\n" % e)
    sys.exit(2)

METHODS = ["implicit", "cvode", "arkode-imex", "dopri5", "rosenbrock4", "expm"]
MARKERS = dict(zip(METHODS, "osD^vP"))
COLORS = dict(zip(METHODS, ["C0", "C1", "C2", "C3", "C4", "C5"]))  # fixed, even when a method has no points


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--n", type=int, default=200)
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok" and int(r["N"]) == a.n]
    if not rows:
        sys.stderr.write("plot_work_precision.py: no successful runs with N = %d in %s\n" % (a.n, a.csv))
        sys.exit(1)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(len(scenes), 2, figsize=(11, 3.6 * len(scenes)), squeeze=False)
    for i, scene in enumerate(scenes):
        for j, (kind, col, title) in enumerate([
                ("long", "error", "t = t_long: error vs steady state"),
                ("short", "error_time", "t = t_short: time-integration error")]):
            ax = axes[i][j]
            for m in METHODS:
                pts = sorted(((float(r["tolerance"]), float(r["wall_s"]), float(r[col]))
                              for r in rows if r["scene"] == scene and r["kind"] == kind
                              and r["method"] == m), reverse=True)
                pts = [(t, w, max(e, 1e-17)) for t, w, e in pts if math.isfinite(e) and w > 0]
                if pts:
                    ax.loglog([p[1] for p in pts], [p[2] for p in pts], marker=MARKERS[m], color=COLORS[m], label=m)
            ax.set_title("%s, N = %d — %s" % (scene, a.n, title), fontsize=9)
            ax.set_xlabel("wall time [s]")
            ax.set_ylabel("relative L1 error")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)


if __name__ == "__main__":
    main()
