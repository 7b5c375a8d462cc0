#!/bin/sh
# The calibration chain end to end on the smoke campaign (ctest, label
# validation): a fresh campaign run → law file → segflux predict --laws on a
# scene → a second calibrate that must find every run done. Checks the chain,
# not physics (see smoke.toml). Usage: run_smoke.sh SEGFLUX SOURCE_DIR OUT_DIR
set -eu
exe=$1 src=$2 out=$3
rm -rf "$out"
mkdir -p "$out"
"$exe" calibrate "$src/smoke.toml" -o "$out/laws.h5"
"$exe" predict "$src/smoke_scene.toml" --laws "$out/laws.h5" -o "$out/predict"
test -s "$out/predict/summary.toml" || test -n "$(ls "$out/predict")"
# resumable: nothing is run again
"$exe" calibrate "$src/smoke.toml" -o "$out/laws.h5" 2>"$out/second.err"
grep -q "17 runs: 17 already done, 0 to run" "$out/second.err"
echo "smoke chain OK"
