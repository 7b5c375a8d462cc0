#!/bin/sh
# The runs behind dem/README.md "Against LAMMPS" (μ_c and the paper's 0.28): the
# shipped campaign's low-I rheology runs (15 strains measured, as there) with one thing
# changed each, and the reference cell's flow with the engine's own estimators.
# One thread each, one at a time (≈ 50–80 s of CPU each on the 2-core VM).
# usage: bench/dem/muc_study/run.sh BUILD_DIR [OUTDIR]    (prints one line per run)
set -eu
build=${1:?usage: run.sh BUILD_DIR [OUTDIR]}
here=$(cd "$(dirname "$0")" && pwd)
out=${2:-$(mktemp -d)}
for f in "$here"/*.toml; do
  name=$(basename "$f" .toml)
  [ -f "$out/$name/summary.toml" ] || "$build/segflux" dem "$f" -o "$out/$name" --threads 1 -q >/dev/null
  awk -v n="$name" '
    /^(I|I_err|mu_wall|mu_wall_err|mu_bulk|mu_bulk_err|phi|phi_err|gamma_dot|gamma_dot_global) = / { v[$1] = $3 }
    END { printf "%-24s I = %.4f ± %.4f  mu_wall = %.4f ± %.4f  mu_bulk = %.4f ± %.4f  phi = %.4f ± %.4f  gdot/(V/h) = %.3f\n",
          n, v["I"], v["I_err"], v["mu_wall"], v["mu_wall_err"], v["mu_bulk"], v["mu_bulk_err"], v["phi"], v["phi_err"],
          v["gamma_dot"] / v["gamma_dot_global"] }' "$out/$name/summary.toml"
done
echo "outputs: $out"
