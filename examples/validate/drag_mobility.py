#!/usr/bin/python3
"""The drag coefficient from an ensemble of pulled intruders, averaged in velocity.

usage: drag_mobility.py RUN_DIR/summary.toml ...

Each drag run gives v_rel = <v_z,intruder - v_z,bulk> +- v_rel_err under the pull F, and
C_d = F gammadot / (mu P v_rel). When v_rel_err is comparable to v_rel, C_d is far from
Gaussian and its error grows like C_d^2: an inverse-variance mean of the C_d values
favours the fastest runs (lowest C_d). The velocity is the quantity with a Gaussian error,
so the ensemble's estimate is C_d = F gammadot / (mu P <v_rel>), with the mean over the
seeds, its error from their scatter (and the mean of the in-run errors printed beside it,
to show whether they match). Prints both estimators.
"""
import math
import sys
import tomllib

runs = []
for path in sys.argv[1:]:
    with open(path, "rb") as f:
        s = tomllib.load(f)
    runs.append(s)
    print(f"{path}: v_rel = {1e3 * s['v_rel']:.2f} +- {1e3 * s['v_rel_err']:.2f} mm/s, "
          f"C_d = {s['C_d']:.3g} +- {s['C_d_err']:.2g}, I = {s['I']:.4f}")
n = len(runs)
if n < 2:
    sys.exit("drag_mobility.py: need at least two runs")
v = [s["v_rel"] for s in runs]
vm = sum(v) / n
sd = math.sqrt(sum((x - vm) ** 2 for x in v) / (n - 1))
se = sd / math.sqrt(n)
inrun = sum(s["v_rel_err"] for s in runs) / n
# C_d * v_rel is the same for every run up to the small run-to-run changes of gammadot, mu, P
k = sum(s["C_d"] * s["v_rel"] for s in runs) / n
w = [1 / s["C_d_err"] ** 2 for s in runs]
cd_ivw = sum(wi * s["C_d"] for wi, s in zip(w, runs)) / sum(w)
print(f"{n} runs: <v_rel> = {1e3 * vm:.2f} +- {1e3 * se:.2f} mm/s (seeds' standard error; "
      f"seed sd {1e3 * sd:.2f}, mean in-run error {1e3 * inrun:.2f} mm/s)")
print(f"C_d from the mean velocity: {k / vm:.2f} +- {k / vm * se / vm:.2f}")
print(f"C_d as an inverse-variance mean of the runs' C_d (biased low): {cd_ivw:.2f}")
