"""Shared loading for the calibration figure scripts (fig2.py ... fig6.py).

Reads what `segflux calibrate CAMPAIGN -o LAWS.h5` writes: LAWS.h5 (the law
file, laws/README.md), LAWS.runs.csv (one row per run), LAWS.additivity.csv and
each run's RUN_DIR/run.h5 (profiles). Run with Debian's /usr/bin/python3
(python3-h5py, python3-matplotlib).
"""
import argparse
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the scripts)
import h5py  # noqa: E402

MU_C_PAPER = 0.28


def paper_F(mu):
    """GFP 2016 eq. (3.1) fit at d_c = 4d."""
    return 2.4 + 0.73 * math.exp(-(mu - MU_C_PAPER) / 0.051)


def paper_G(mu):
    """GFP 2016 eq. (3.2) fit at d_c = 4d."""
    return -(2 + 5.5 * math.exp(-(mu - MU_C_PAPER) / 0.076))


def args(fig, what):
    p = argparse.ArgumentParser(description=f"Draw GFP 2016 {fig} ({what}) from a segflux calibrate output")
    p.add_argument("laws", help="law file written by segflux calibrate (LAWS.h5)")
    p.add_argument("-o", "--output", help=f"PNG to write (default: LAWS stem + .{fig}.png)")
    a = p.parse_args()
    if not a.output:
        a.output = sibling(a.laws, fig.replace(". ", "").replace(" ", "") + ".png")
    return a


def sibling(laws, suffix):
    root, _ = os.path.splitext(laws)
    return root + "." + suffix


def _num(v):
    try:
        return float(v)
    except ValueError:
        return v


def read_csv(path):
    if not os.path.exists(path):
        raise SystemExit(f"{path}: not found (written by segflux calibrate next to the law file)")
    with open(path, newline="") as f:
        return [{k: _num(v) for k, v in row.items()} for row in csv.DictReader(f)]


def runs(laws):
    return read_csv(sibling(laws, "runs.csv"))


def additivity(laws):
    return read_csv(sibling(laws, "additivity.csv"))


def finite(*xs):
    return all(isinstance(x, float) and math.isfinite(x) for x in xs)


def table(laws, name):
    """(x, ratios, value[nr][nx], stderr, count) or None when the law file has no such table."""
    with h5py.File(laws, "r") as f:
        if name not in f:
            return None
        g = f[name]
        return (g["x"][()], g["ratio"][()], g["value"][()], g["stderr"][()], g["count"][()])


def rheology(laws):
    with h5py.File(laws, "r") as f:
        g = f["rheology"]
        out = {k: g.attrs[k] for k in g.attrs}
        out["form"] = out["form"].decode() if isinstance(out["form"], bytes) else str(out["form"])
        return out


def mu_of_I(r, I):
    if r["form"] == "linear":
        return r["mu_c"] + r["b"] * I
    return r["mu_c"] + (r["mu_2"] - r["mu_c"]) / (1 + r["I_0"] / I)


def profiles(run_dir):
    """The slab profiles of one run (dict of arrays) or None when run.h5 is absent."""
    p = os.path.join(run_dir, "run.h5")
    if not os.path.exists(p):
        return None
    with h5py.File(p, "r") as f:
        if "profiles" not in f:
            return None
        return {k: f["profiles"][k][()] for k in f["profiles"]}


def fit_report(laws):
    """LAWS.fit.toml as a dict ({} when absent)."""
    import tomllib
    p = sibling(laws, "fit.toml")
    if not os.path.exists(p):
        return {}
    with open(p, "rb") as f:
        return tomllib.load(f)


def nodes(laws):
    """LAWS.nodes.csv: the binned F and G nodes (ensemble errors), [] when absent."""
    p = sibling(laws, "nodes.csv")
    return read_csv(p) if os.path.exists(p) else []


def smooth_fits(laws, table=None, ratio=None):
    """The smooth fits of LAWS.fit.toml ([[smooth_fits]]), optionally of one table and ratio."""
    out = fit_report(laws).get("smooth_fits", [])
    if table is not None:
        out = [f for f in out if f["table"] == table]
    if ratio is not None:
        out = [f for f in out if abs(f["ratio"] - ratio) < 1e-6 * ratio]
    return out


def smooth_eval(f, x):
    """(y, stderr) of a smooth fit at x, stderr by the delta method from its covariance."""
    p, u = f["params"], x - f["x_ref"]
    if f["form"] == "gfp_exp":
        e = math.exp(-u / p[2])
        y, g = p[0] + p[1] * e, [1.0, e, p[1] * e * u / p[2] ** 2]
    elif f["form"] == "linear":
        y, g = p[0] + p[1] * u, [1.0, u]
    else:
        y, g = p[0] + p[1] * u + p[2] * u * u, [1.0, u, u * u]
    n, C = len(g), f["covariance"]
    v = sum(g[i] * C[i * n + j] * g[j] for i in range(n) for j in range(n))
    return y, math.sqrt(max(v, 0.0))


def phi_of_mu(r, mu):
    """phi(I(mu)) of the law file's rheology (mu <= mu_c: phi_c)."""
    if mu <= r["mu_c"]:
        I = 0.0
    elif r["form"] == "linear":
        I = (mu - r["mu_c"]) / r["b"]
    else:
        I = r["I_0"] * (mu - r["mu_c"]) / (r["mu_2"] - mu)
    return r["phi_c"] - r["a_phi"] * I


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
