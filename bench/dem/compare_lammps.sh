#!/bin/sh
# The dense reference cell (40 d, 1700 grains, P0 = 1600 Pa, V = 2.5 m/s, g = 0) in
# Debian's LAMMPS (gran/hooke/history) and in segflux with each of the four contact-law
# variants (damping absolute | per_mass × Coulomb cap on the spring | on the total),
# from the same prepared state, for the same number of steps, measured the same way
# (bench/dem/lammps_compare.cpp: wall mu, phi of the middle half, core shear rate, the
# slip the core's line leaves at each wall). Not in CI: one thread each, one run at a
# time; ≈ 2.6e9 particle-steps per run with the defaults.
#
# usage: [SPIN=50] [MEASURE=100] [SEED=1] [VARIANTS="absolute:spring ..."]
#        [LAMMPS_WALLS="bench freeze"] bench/dem/compare_lammps.sh BUILD_DIR [WORKDIR]
# LAMMPS_WALLS: how LAMMPS's bottom wall enters m_eff (compare.lmp): "bench" as
# bench.lmp (the wall disk's own mass), "freeze" (fix freeze: the grain's mass).
# WORKDIR (default: a new temporary directory) keeps the runs; a run whose
# forces.txt is complete is not repeated.
set -eu
build=${1:?usage: compare_lammps.sh BUILD_DIR [WORKDIR]}
here=$(cd "$(dirname "$0")" && pwd)
work=${2:-$(mktemp -d)}
mkdir -p "$work"
tool="$build/bench/dem/lammps_compare"
spin=${SPIN:-50}
measure=${MEASURE:-100}
seed=${SEED:-1}
variants=${VARIANTS:-"absolute:spring absolute:total per_mass:spring per_mass:total"}
walls=${LAMMPS_WALLS:-"bench freeze"}
command -v lmp >/dev/null 2>&1 || { echo "compare_lammps.sh: no lmp (apt-get install -y lammps)" >&2; exit 1; }
cell="$work/cell"
mkdir -p "$cell"
[ -f "$cell/protocol.txt" ] || "$tool" prepare "$cell" "$seed" "$spin" "$measure" | tee "$cell/prepare.log"
expected=$(awk '/^measure/{m=$2} /^sample/{s=$2} END{print m/s}' "$cell/protocol.txt")
complete() { [ -f "$1/forces.txt" ] && [ "$(grep -vc '^#' "$1/forces.txt")" -ge "$expected" ]; }
timed() {  # name, command...: runs it, records its wall and CPU (user + sys) time
  name=$1; shift
  /usr/bin/time -f "%e %U %S" -o "$work/.time" "$@"
  awk -v n="$name" '{printf "%s: %.0f s wall, %.0f s CPU\n", n, $1, $2 + $3}' "$work/.time" | tee -a "$work/times.txt" >&2
}
for w in $walls; do
  out="$work/lammps_$w"
  mkdir -p "$out"
  if ! complete "$out"; then
    cp "$here/compare.lmp" "$cell/params.in" "$cell/cell.data" "$cell/masses.in" "$out/"
    (cd "$out" && timed "lammps ($w)" env OMP_NUM_THREADS=1 lmp -var wall "$w" -in compare.lmp -log lammps.log -screen none)
  fi
done
for v in $variants; do
  d=${v%%:*}; c=${v##*:}
  out="$work/segflux_${d}_${c}"
  mkdir -p "$out"
  complete "$out" || timed "segflux $d/$c" env OMP_NUM_THREADS=1 "$tool" run "$cell" "$d" "$c" "$out"
done
echo "cell: $(sed -n 's/^prepared: //p' "$cell/prepare.log" 2>/dev/null || true)"
printf "%-26s %s\n" "run" "results (errors: blocking/Sokal)"
for w in $walls; do
  printf "%-26s %s\n" "lammps (bottom: $w)" "$("$tool" analyse "$cell" "$work/lammps_$w")"
done
for v in $variants; do
  d=${v%%:*}; c=${v##*:}
  printf "%-26s %s\n" "segflux $d/$c" "$("$tool" analyse "$cell" "$work/segflux_${d}_${c}")"
done
echo "work directory: $work"
