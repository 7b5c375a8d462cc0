#!/bin/sh
# DEM throughput: segflux (1 and 2 threads) against Debian's LAMMPS (lmp, one
# core, pair_style gran/hooke/history) on the same dense reference cell, in the
# same run. Usage: [REPEATS=3] [OMP_WAIT_POLICY=...] bench/dem/run_bench.sh BUILD_DIR [steps]  (default 20000)
#
# Besides the unpinned runs it times one thread pinned to each core (taskset), for
# segflux and LAMMPS alike: the cores of a virtual machine need not be equally fast
# (on the 2-core VM of this project one runs this code 1.35x faster than the other),
# and then "2 threads / 1 thread" depends on which core the single thread got. The
# pinned runs give the ratio against each core and the parallel efficiency
# 2 threads / (sum of the single cores), which is 1 for perfect scaling on any mix.
set -eu
build=${1:?usage: run_bench.sh BUILD_DIR [steps]}
steps=${2:-20000}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
repeats=${REPEATS:-3}
export DEM_BENCH_STATE="$work/state.bin"  # prepared once, reused by every run below
bench="$build/bench/dem/dem_bench"
# the machine may be shared: every timing is the best of $repeats runs
"$bench" "$work" "$steps" "$repeats" | tee "$work/segflux.txt"
cp "$here/bench.lmp" "$work/"
# best LAMMPS "Loop time" of $repeats runs, under the command prefix "$@" (e.g. taskset -c 0)
lammps_best() {
  best=""
  for r in $(seq "$repeats"); do
    (cd "$work" && OMP_NUM_THREADS=1 "$@" lmp -in bench.lmp -log lammps.log -screen none)
    # "Loop time of T on 1 procs for N steps with A atoms" (the second run is the timed one)
    line=$(grep "^Loop time" "$work/lammps.log" | tail -1)
    t=$(echo "$line" | awk '{print $4}')
    if [ -z "$best" ] || awk -v a="$t" -v b="$best" 'BEGIN{exit !(a<b)}'; then best=$t; lmp_line=$line; fi
  done
  echo "$lmp_line" | awk '{ printf "%.4g", $9 * $12 / $4 }'
}
l1=$(lammps_best env)
echo "lammps threads=1 particle_steps_per_s=$l1" | tee -a "$work/segflux.txt"
s1=$(sed -n 's/^segflux threads=1 .*particle_steps_per_s=\([^ ]*\)/\1/p' "$work/segflux.txt")
s2=$(sed -n 's/^segflux threads=2 .*particle_steps_per_s=\([^ ]*\)/\1/p' "$work/segflux.txt")
awk -v s1="$s1" -v s2="$s2" -v l1="$l1" 'BEGIN{
  printf "ratio segflux(1 thread)/lammps(1 core) = %.2f   (target >= 2)\n", s1/l1;
  printf "ratio segflux(2 threads)/segflux(1 thread) = %.2f   (target >= 1.7)\n", s2/s1 }'
if command -v taskset >/dev/null 2>&1 && [ "$(nproc)" -ge 2 ]; then
  sum=0
  for c in 0 1; do
    sc=$(DEM_BENCH_ONLY=1 taskset -c "$c" "$bench" "$work" "$steps" "$repeats" |
         sed -n 's/^segflux threads=1 .*particle_steps_per_s=\([^ ]*\)/\1/p')
    lc=$(lammps_best taskset -c "$c")
    sum=$(awk -v a="$sum" -v b="$sc" 'BEGIN{print a + b}')
    awk -v c="$c" -v s="$sc" -v l="$lc" -v s2="$s2" 'BEGIN{
      printf "core %d alone: segflux 1 thread %.4g, lammps %.4g particle_steps_per_s: segflux/lammps = %.2f, segflux(2 threads)/this core = %.2f\n",
             c, s, l, s/l, s2/s }'
  done
  awk -v s2="$s2" -v sum="$sum" 'BEGIN{
    printf "parallel efficiency = segflux(2 threads)/(sum of the 2 single cores) = %.2f\n", s2/sum }'
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), load: $(cut -d' ' -f1-3 /proc/loadavg)"
