#!/usr/bin/python3
"""What cli/plot_profile.py draws, checked against profile.h5 (ctest plot.*, label regression).

  test_plot_profile.py --segflux BIN --script plot_profile.py --work DIR --scene SCENE.toml|default
  test_plot_profile.py --segflux BIN --script plot_profile.py --work DIR --synthetic bands|zeros

--scene runs `segflux predict SCENE -o DIR/out --plot` (the built-in default scene
for `default`), checks that profile.png is a PNG, then draws profile.h5 again with
--report and checks the report (what the figure holds, read back from its artists)
against the data:
  - the c panel is logarithmic and its x-range holds every positive c of every curve
    drawn (steady, transient, initial, bands): no cell is off the panel;
  - a cell with c = 0 is counted and named in the legend (it has no place on a log axis);
  - steady and initial are drawn, and the transient exactly when profile.h5 has one;
  - the plug bands of every panel cover exactly the cells whose centre has
    gammadot = 0, lie inside the axis range and behind every line (lower zorder);
  - tau is drawn signed (its line spans min(tau)..max(tau), negative where tau is);
  - the force axis names the unit of profile.h5's F_seg, per metre of depth.
--synthetic bands adds c_p05 .. c_p95 and uncertainty.samples to a predicted
profile.h5 (as `predict --uncertainty` writes them) and checks the two bands and the
median; --synthetic zeros empties cells of c_steady and checks they are reported.
Exit status 0 when every check holds; each failure is printed.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FORCE_UNIT = "N/m (per metre of depth, 2D)"
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAILED:", what)


def check_png(path):
    check(os.path.exists(path), f"{path} exists")
    if not os.path.exists(path):
        return
    with open(path, "rb") as f:
        check(f.read(8) == PNG_MAGIC, f"{path} is a PNG")
    img = matplotlib.image.imread(path)
    check(img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 800, f"{path} has a figure's size: {img.shape}")


def draw(script, h5, png, title="test"):
    rep = png + ".json"
    subprocess.run(["/usr/bin/python3", script, h5, png, title, "--report", rep], check=True)
    check_png(png)
    with open(rep) as f:
        return json.load(f)


def plug_union(gammadot, faces_mm):
    """Merged [lo, hi] intervals of the cells with gammadot = 0."""
    out = []
    for i, g in enumerate(gammadot):
        if g != 0.0:
            continue
        lo, hi = faces_mm[i], faces_mm[i + 1]
        if out and abs(out[-1][1] - lo) <= 1e-9 * max(1.0, abs(lo)):
            out[-1][1] = hi
        else:
            out.append([lo, hi])
    return out


def check_report(rep, h5, bands=False):
    with h5py.File(h5, "r") as f:
        d = {k: f[k][()] for k in f.keys()}
        unit = f["F_seg"].attrs["units"]
        unit = unit.decode() if isinstance(unit, bytes) else unit
    faces_mm = d["faces"] * 1e3
    P = rep["panels"]
    c = P["c"]
    check(c["xscale"] == "log", "the c axis is logarithmic")
    curves = [d["c_steady"], d["c_initial"]] + ([d["c_transient"]] if "c_transient" in d else [])
    if bands:
        curves += [d[k] for k in ("c_p05", "c_p16", "c_p50", "c_p84", "c_p95")]
    pos = np.concatenate([v[v > 0] for v in curves])
    lo, hi = c["xlim"]
    check(lo <= pos.min() and hi >= pos.max(),
          f"the c axis [{lo:g}, {hi:g}] holds every positive c drawn [{pos.min():g}, {pos.max():g}]")
    for ln in c["lines"]:
        if ln["x_min"] is not None:
            check(lo <= ln["x_min"] and ln["x_max"] <= hi, f"line '{ln['label']}' stays inside the c axis")
    legend = c["legend"]
    check("steady" in legend, "the steady profile is drawn")
    check("initial" in legend, "the initial profile is drawn")
    has_tr = any(t.startswith("transient") for t in legend)
    check(has_tr == ("c_transient" in d), "the transient is drawn exactly when there is one")
    steady_line = [ln for ln in c["lines"] if ln["label"] == "steady"]
    check(len(steady_line) == 1 and steady_line[0]["points"] == int(np.count_nonzero(d["c_steady"] > 0)),
          "the steady line has a point at every cell with c > 0")
    # cells with c = 0
    names = {"steady": d["c_steady"], "initial": d["c_initial"]}
    for lab, v in names.items():
        nz = int(np.count_nonzero(v == 0))
        check(rep["zero_cells"].get(lab, 0) == nz, f"{lab}: {nz} cell(s) with c = 0 reported")
        if nz:
            check(any(t.startswith(f"{lab}: {nz} cell(s) with c = 0") for t in legend),
                  f"the legend says {nz} {lab} cell(s) with c = 0 are off the log axis")
    # plug bands, every panel
    want = plug_union(d["gammadot"], faces_mm)
    for name in ("c", "stress", "w", "force"):
        p = P[name]
        got = sorted([b["z_lo"], b["z_hi"]] for b in p["plug_bands"])
        ok = len(got) == len(want) and all(
            abs(a[0] - b[0]) <= 1e-9 and abs(a[1] - b[1]) <= 1e-9 for a, b in zip(got, want))
        check(ok, f"{name}: plug bands {got} are the cells with gammadot = 0 {want}")
        ylo, yhi = p["ylim"]
        check(all(ylo - 1e-12 <= b["z_lo"] and b["z_hi"] <= yhi + 1e-12 for b in p["plug_bands"]),
              f"{name}: plug bands inside the axis range")
        zl = [ln["zorder"] for ln in p["lines"]] + [f_["zorder"] for f_ in p["fills"]]
        check(all(b["zorder"] < min(zl) for b in p["plug_bands"]) if zl else True,
              f"{name}: plug bands behind every line")
    check(abs(P["c"]["ylim"][0] - faces_mm[0]) < 1e-12 and abs(P["c"]["ylim"][1] - faces_mm[-1]) < 1e-12,
          "z axis from wall to wall")
    # signed tau
    tau = [ln for ln in P["stress"]["lines"] if ln["label"] == "tau (signed)"]
    check(len(tau) == 1 and tau[0]["x_min"] == float(d["tau"].min()) and tau[0]["x_max"] == float(d["tau"].max()),
          "tau is drawn signed, over its whole range")
    check(unit == FORCE_UNIT, f"profile.h5 F_seg units '{unit}'")
    check(unit in P["force"]["xlabel"], f"the force axis says its unit: '{P['force']['xlabel']}'")


def run_scene(a):
    out = os.path.join(a.work, "out")
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    cmd = [a.segflux, "predict"] + ([] if a.scene == "default" else [a.scene]) + ["-o", out, "--plot"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    check_png(os.path.join(out, "profile.png"))
    h5 = os.path.join(out, "profile.h5")
    check_report(draw(a.script, h5, os.path.join(a.work, "report.png")), h5)


def run_synthetic(a):
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    out = os.path.join(a.work, "out")
    scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "scenes",
                         "plane_shear_horizontal.toml")  # a plug at the top, c spanning 20 decades
    subprocess.run([a.segflux, "predict", scene, "-o", out], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    h5 = os.path.join(a.work, "synthetic.h5")
    shutil.copy(os.path.join(out, "profile.h5"), h5)
    if a.synthetic == "bands":
        samples = 200
        with h5py.File(h5, "a") as f:
            c = f["c_steady"][()]
            spread = np.exp(np.linspace(0.2, 3.0, c.size))  # a law error growing along z
            for k, q in (("c_p05", -1.645), ("c_p16", -1.0), ("c_p50", 0.1), ("c_p84", 1.0), ("c_p95", 1.645)):
                f.create_dataset(k, data=c * spread ** q).attrs["units"] = "1 (relative)"
            f.attrs["uncertainty.samples"] = samples
        rep = draw(a.script, h5, os.path.join(a.work, "bands.png"))
        check_report(rep, h5, bands=True)
        c = rep["panels"]["c"]
        who = f"law uncertainty ({samples} samples)"
        fills = {x["label"]: x for x in c["fills"]}
        check(f"{who}: 5-95 %" in fills and f"{who}: 16-84 %" in fills, f"both bands drawn, named '{who}'")
        check(f"{who}: 5-95 %" in c["legend"] and f"{who}: 16-84 %" in c["legend"], "the legend names both bands")
        med = [ln for ln in c["lines"] if ln["label"] == "median"]
        with h5py.File(h5, "r") as f:
            p50 = f["c_p50"][()]
        check(len(med) == 1 and med[0]["points"] == int(np.count_nonzero(p50 > 0)), "the median line is drawn")
        lines = [ln["zorder"] for ln in c["lines"] if ln["label"] in ("steady", "initial")]
        check(all(x["zorder"] < min(lines) for x in fills.values()), "the bands lie behind the profiles")
    else:  # zeros: emptied cells (a drained segment) have c = 0 exactly
        with h5py.File(h5, "a") as f:
            c = f["c_steady"][()]
            c[5:9] = 0.0
            f["c_steady"][...] = c
        rep = draw(a.script, h5, os.path.join(a.work, "zeros.png"))
        check_report(rep, h5)
        check(rep["zero_cells"].get("steady") == 4, "4 steady cells with c = 0 reported")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--segflux", required=True)
    p.add_argument("--script", required=True)
    p.add_argument("--work", required=True)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--scene")
    g.add_argument("--synthetic", choices=("bands", "zeros"))
    a = p.parse_args()
    run_scene(a) if a.scene else run_synthetic(a)
    print("test_plot_profile: " + ("OK" if not failures else f"{len(failures)} check(s) FAILED"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
