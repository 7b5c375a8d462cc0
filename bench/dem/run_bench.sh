#!/bin/sh
# DEM throughput: segflux (1 and 2 threads) against Debian's LAMMPS (lmp, one
# core, pair_style gran/hooke/history) on the same dense reference cell, in the
# same run. Usage: [REPEATS=3] [OMP_WAIT_POLICY=...] bench/dem/run_bench.sh BUILD_DIR [steps]  (default 20000)
set -eu
build=${1:?usage: run_bench.sh BUILD_DIR [steps]}
steps=${2:-20000}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
repeats=${REPEATS:-3}
# the machine may be shared: every timing is the best of $repeats runs
"$build/bench/dem/dem_bench" "$work" "$steps" "$repeats" | tee "$work/segflux.txt"
cp "$here/bench.lmp" "$work/"
best=""
for r in $(seq "$repeats"); do
  (cd "$work" && OMP_NUM_THREADS=1 lmp -in bench.lmp -log lammps.log -screen none)
  # "Loop time of T on 1 procs for N steps with A atoms" (the second run is the timed one)
  line=$(grep "^Loop time" "$work/lammps.log" | tail -1)
  t=$(echo "$line" | awk '{print $4}')
  if [ -z "$best" ] || awk -v a="$t" -v b="$best" 'BEGIN{exit !(a<b)}'; then best=$t; lmp_line=$line; fi
done
echo "lammps: $lmp_line"
awk -v l="$lmp_line" 'BEGIN{ split(l, a, " "); t=a[4]; n=a[9]; at=a[12]; printf "lammps threads=1 particle_steps_per_s=%.4g\n", n*at/t }' | tee -a "$work/segflux.txt"
s1=$(sed -n 's/^segflux threads=1 .*particle_steps_per_s=\([^ ]*\)/\1/p' "$work/segflux.txt")
s2=$(sed -n 's/^segflux threads=2 .*particle_steps_per_s=\([^ ]*\)/\1/p' "$work/segflux.txt")
l1=$(sed -n 's/^lammps threads=1 particle_steps_per_s=\([^ ]*\)/\1/p' "$work/segflux.txt")
awk -v s1="$s1" -v s2="$s2" -v l1="$l1" 'BEGIN{
  printf "ratio segflux(1 thread)/lammps(1 core) = %.2f   (target >= 2)\n", s1/l1;
  printf "ratio segflux(2 threads)/segflux(1 thread) = %.2f   (target >= 1.7)\n", s2/s1 }'
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), load: $(cut -d' ' -f1-3 /proc/loadavg)"
