#!/bin/sh
# segflux's transient back ends against scipy's BDF on the same problems, in one run:
#   bench/solvers/run_scipy_compare.sh [BUILD_DIR] [OUT_DIR]
# (defaults: build, bench/solvers/results/scipy). Needs python3-scipy for /usr/bin/python3.
set -e
build=${1:-build}
out=${2:-bench/solvers/results/scipy}
mkdir -p "$out/problems"
"$build/segflux" bench solvers --cost -o "$out" --export "$out/problems"
/usr/bin/python3 "$(dirname "$0")/scipy_bdf.py" "$out"
