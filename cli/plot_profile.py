#!/usr/bin/python3
"""Draw a `segflux predict` profile: plot_profile.py PROFILE.h5 OUT.png [TITLE]

Reads the datasets written by cli/predict.cpp (z, c_steady, c_transient if any,
c_initial, P, tau, mu, w, D) and draws three panels against z: the
concentration of large grains (log scale: the steady profile often spans many
decades), the stresses P and |tau|, and the segregation velocity w with the
diffusivity D. Run by `segflux predict --plot` with /usr/bin/python3 (Debian
python3-matplotlib, python3-h5py). The output format is PNG whatever the file
name (segflux writes to a temporary name and renames it when all is done).
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) not in (3, 4):
        sys.stderr.write(__doc__)
        return 2
    src, out = argv[1], argv[2]
    title = argv[3] if len(argv) == 4 else src
    with h5py.File(src, "r") as f:
        z = f["z"][()]
        c_steady = f["c_steady"][()]
        c_init = f["c_initial"][()]
        c_tr = f["c_transient"][()] if "c_transient" in f else None
        P, tau, w, D = f["P"][()], f["tau"][()], f["w"][()], f["D"][()]
        provisional = bool(f.attrs.get("provisional", True))
        t_end = f.attrs.get("scene.solve.t_end", None)

    zmm = z * 1e3
    fig, ax = plt.subplots(1, 3, figsize=(12, 4.5), sharey=True)
    tiny = 1e-300  # log axes: an emptied cell (c = 0) is drawn at the floor
    ax[0].semilogx([max(v, tiny) for v in c_steady], zmm, "k-", label="steady")
    ax[0].semilogx([max(v, tiny) for v in c_init], zmm, "k:", label="initial")
    if c_tr is not None:
        lab = "transient" + (f", t = {float(t_end):g} s" if t_end is not None else "")
        ax[0].semilogx([max(v, tiny) for v in c_tr], zmm, "C1-", label=lab)
    positive = [v for v in c_steady if v > 0]
    if positive:
        ax[0].set_xlim(max(min(positive), max(positive) * 1e-12), max(positive) * 3)
    ax[0].set_xlabel("c (relative concentration of large grains)")
    ax[0].set_ylabel("z [mm]")
    ax[0].legend(loc="best", fontsize=8)

    ax[1].plot(P, zmm, "C0-", label="P")
    ax[1].plot(abs(tau), zmm, "C3-", label="|tau|")
    ax[1].set_xlabel("stress [Pa]")
    ax[1].legend(loc="best", fontsize=8)

    ax[2].plot(w * 1e3, zmm, "C2-", label="w [mm/s]")
    ax[2].axvline(0.0, color="0.7", lw=0.8)
    ax[2].set_xlabel("segregation velocity w [mm/s]")
    axD = ax[2].twiny()
    axD.plot(D * 1e6, zmm, "C4--", label="D [mm^2/s]")
    axD.set_xlabel("diffusivity D [mm^2/s] (dashed)")

    fig.suptitle(title + ("  [provisional laws]" if provisional else ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, format="png", dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
