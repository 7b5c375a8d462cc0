#!/usr/bin/env python3
"""mu_c from the shipped law's rheology runs, by every definition at hand.

usage: bench/dem/fit_muc.py [RUNS_DIR]   (default laws/data/default_laws.runs)

Reads RUNS_DIR/rheo*/summary.toml (mu_wall, mu_bulk with their errors, I,
gamma_dot: the core's fitted shear rate, gamma_dot_global = V/h, P_wall) and fits
mu = mu_c + b I by weighted least squares (errors scaled by sqrt(chi2/dof) when
that exceeds 1) for: the wall or the bulk friction; I from the local or the global
shear rate (I_global = I gamma_dot_global / gamma_dot); and four ranges of I.
Standard library only. dem/README.md "Against LAMMPS" quotes its output.
"""
import glob
import math
import os
import re
import sys

runs = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../../laws/data/default_laws.runs")
rows = []
for d in sorted(glob.glob(os.path.join(runs, "rheo*"))):
    t = {}
    with open(os.path.join(d, "summary.toml")) as f:
        for line in f:
            m = re.match(r"^(\w+) = ([-0-9.eE+]+)\s*$", line)
            if m:
                t[m.group(1)] = float(m.group(2))
    t["I_global"] = t["I"] * t["gamma_dot_global"] / t["gamma_dot"]
    t["name"] = os.path.basename(d)
    rows.append(t)
if not rows:
    sys.exit(f"fit_muc.py: no rheo*/summary.toml under {runs}")
rows.sort(key=lambda t: t["I"])
print("| run | I | I_global | gamma_dot / (V/h) | mu_wall | mu_bulk | P_wall (Pa) | phi |")
print("|---|---|---|---|---|---|---|---|")
for t in rows:
    print(f"| {t['name'].rsplit('_', 1)[0]} | {t['I']:.4f} | {t['I_global']:.4f} | "
          f"{t['gamma_dot'] / t['gamma_dot_global']:.3f} | {t['mu_wall']:.4f} ± {t['mu_wall_err']:.4f} | "
          f"{t['mu_bulk']:.4f} ± {t['mu_bulk_err']:.4f} | {t['P_wall']:.0f} | {t['phi']:.4f} |")


def fit(xs, ys, ss):
    w = [1 / s**2 for s in ss]
    S, Sx, Sy = sum(w), sum(a * b for a, b in zip(w, xs)), sum(a * b for a, b in zip(w, ys))
    Sxx = sum(a * b * b for a, b in zip(w, xs))
    Sxy = sum(a * b * c for a, b, c in zip(w, xs, ys))
    D = S * Sxx - Sx * Sx
    c, b = (Sxx * Sy - Sx * Sxy) / D, (S * Sxy - Sx * Sy) / D
    dof = len(xs) - 2
    chi = sum(wi * (y - c - b * x) ** 2 for wi, x, y in zip(w, xs, ys)) / dof
    scale = math.sqrt(max(1.0, chi))
    return c, math.sqrt(Sxx / D) * scale, b, math.sqrt(S / D) * scale, chi


print()
print("| I range | runs | mu | I from | mu_c | b | chi2/dof |")
print("|---|---|---|---|---|---|---|")
for label, cut in (("all", 1.0), ("I < 0.11", 0.11), ("I < 0.06", 0.06), ("I < 0.025", 0.025)):
    sel = [t for t in rows if t["I"] < cut]
    if len(sel) < 3:
        continue
    for mu in ("mu_wall", "mu_bulk"):
        for ik, name in (("I", "core gamma_dot"), ("I_global", "V/h")):
            c, ce, b, be, chi = fit([t[ik] for t in sel], [t[mu] for t in sel], [t[mu + "_err"] for t in sel])
            print(f"| {label} | {len(sel)} | {mu} | {name} | {c:.4f} ± {ce:.4f} | {b:.2f} ± {be:.2f} | {chi:.2f} |")
