#!/usr/bin/env python3
"""segflux's transient back ends against scipy's BDF on exactly the same problems.

    bench/solvers/scipy_bdf.py DIR

DIR is what `segflux bench solvers --cost -o DIR --export DIR/problems` wrote:
DIR/cost.csv (segflux's runs: error against the reference, in-solver wall time)
and DIR/problems/<scene>_<kind>_<N>.txt (t_end, faces, w, D, c0 and the reference
c(t_end): expm at rtol 1e-13). This script assembles A from faces, w, D with the
Scharfetter-Gummel weights of solvers/problem.hpp, runs
scipy.integrate.solve_ivp(method='BDF') with the sparse tridiagonal Jacobian A
at rtol 1e-4 ... 1e-10 (atol = 1e-3 rtol, as the segflux runs), times the
solve_ivp call alone, and measures its error (relative L1) against the same
reference. For every scipy run (error e, time T) and every segflux method, the
ratio is T / (time of the cheapest segflux run of that method with error <= e):
the speed-up at equal (or better) error. Writes DIR/scipy_bdf.csv and
DIR/scipy_ratio.txt.
"""
import csv
import math
import os
import sys
import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.integrate import solve_ivp

RTOLS = [1e-4, 1e-6, 1e-8, 1e-10]
MAX_WALL = 60.0  # s: skip tighter tolerances once one scipy run takes longer


def bernoulli(x):
    """B(x) = x/(e^x - 1), as solvers::bernoulli (series near 0)."""
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    small = np.abs(x) < 1e-3
    xs = x[small]
    out[small] = 1.0 - 0.5 * xs + xs * xs / 12.0 - xs**4 / 720.0
    xl = x[~small]
    out[~small] = xl / np.expm1(xl)
    return out


def sg_weights(w, D, dz):
    """a, b of J = a c_l - b c_r (solvers::sg_weights)."""
    a = np.zeros_like(w)
    b = np.zeros_like(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        pe = np.where(D > 0, w * dz / np.where(D > 0, D, 1.0), np.sign(w) * np.inf)
    pe = np.where((D == 0) & (w == 0), 0.0, pe)
    low = (D > 0) & (np.abs(pe) < 1.0)
    k = np.where(low, D / dz, 0.0)
    a[low] = (k * bernoulli(-pe))[low]
    b[low] = (k * bernoulli(pe))[low]
    hi = ~low & (w != 0)
    ape = np.abs(pe[hi])
    up = np.abs(w[hi]) / (-np.expm1(-ape))
    down = np.where(np.isinf(ape), 0.0, up * np.exp(-np.where(np.isinf(ape), 0.0, ape)))
    a[hi] = np.where(w[hi] > 0, up, down)
    b[hi] = np.where(w[hi] > 0, down, up)
    return a, b


def operator(faces, w, D):
    h = np.diff(faces)
    dz = 0.5 * (h[:-1] + h[1:])
    a, b = sg_weights(w, D, dz)
    n = len(h)
    di = np.zeros(n)
    di[:-1] -= a / h[:-1]
    di[1:] -= b / h[1:]
    up = b / h[:-1]  # (f, f+1)
    lo = a / h[1:]   # (f+1, f)
    return sp.diags([lo, di, up], [-1, 0, 1], format="csc"), h


def read_problem(path):
    d = {}
    with open(path) as f:
        for line in f:
            k, *v = line.split()
            d[k] = np.array([float(x) for x in v])
    return d


def rel_l1(h, c, ref):
    return float(np.sum(np.abs(c - ref) * h) / np.sum(np.abs(ref) * h))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: scipy_bdf.py DIR (written by segflux bench solvers --cost -o DIR --export DIR/problems)")
    out = sys.argv[1]
    seg = {}
    with open(os.path.join(out, "cost.csv")) as f:
        for r in csv.DictReader(f):
            if r["status"] == "ok":
                seg.setdefault((r["scene"], r["kind"], int(r["N"])), []).append(
                    (r["method"], float(r["rtol"]), float(r["error"]), float(r["wall_s"])))
    rows = []
    pdir = os.path.join(out, "problems")
    for name in sorted(os.listdir(pdir)):
        scene_kind, n = name[:-4].rsplit("_", 1)
        scene, kind = scene_kind.rsplit("_", 1)
        d = read_problem(os.path.join(pdir, name))
        A, h = operator(d["faces"], d["w"], d["D"])
        t_end = float(d["t_end"][0])
        for rtol in RTOLS:
            fun = lambda t, y: A @ y
            t0 = time.perf_counter()
            sol = solve_ivp(fun, (0.0, t_end), d["c0"], method="BDF", jac=A, rtol=rtol, atol=1e-3 * rtol)
            wall = time.perf_counter() - t0
            if not sol.success:
                print(f"{name} rtol {rtol:g}: scipy failed: {sol.message}")
                continue
            err = rel_l1(h, sol.y[:, -1], d["reference"])
            rows.append(dict(scene=scene, kind=kind, N=int(n), rtol=rtol, error=err, wall_s=wall,
                             steps=int(sol.t.size - 1), nfev=sol.nfev, nlu=sol.nlu))
            print(f"{name} rtol {rtol:g}: error {err:.2e}, {wall * 1e3:.2f} ms, {sol.t.size - 1} steps", flush=True)
            if wall > MAX_WALL:
                break
    with open(os.path.join(out, "scipy_bdf.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        wr.writeheader()
        wr.writerows(rows)
    methods = ["expm", "cvode", "cvode-band", "implicit"]
    lines = [f"scipy {scipy.__version__} solve_ivp BDF (sparse tridiagonal Jacobian) against segflux, same problems, "
             "same reference (expm at rtol 1e-13).",
             "ratio = scipy wall time / wall time of the cheapest segflux run of the method with error <= scipy's "
             "error ('-': no run of the method was that accurate)",
             f"  {'scene':<12} {'kind':<5} {'N':>5}  {'rtol':>6}  {'scipy err':>9}  {'scipy ms':>9}  " +
             "  ".join(f"{m:>10}" for m in methods)]
    for r in rows:
        cells = []
        for m in methods:
            cand = [s for s in seg.get((r["scene"], r["kind"], r["N"]), []) if s[0] == m and s[2] <= r["error"]]
            cells.append(f"{r['wall_s'] / min(c[3] for c in cand):10.1f}" if cand else f"{'-':>10}")
        lines.append(f"  {r['scene']:<12} {r['kind']:<5} {r['N']:>5}  {r['rtol']:6.0e}  {r['error']:9.2e}  "
                     f"{1e3 * r['wall_s']:9.2f}  " + "  ".join(cells))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out, "scipy_ratio.txt"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
