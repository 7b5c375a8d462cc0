#!/usr/bin/env bash
# Soak test of resumability (issue 15; not in CI — minutes to hours). Kills `segflux dem`
# and `segflux calibrate` with SIGKILL at random moments, resumes them until they
# finish, and checks every result bit for bit against an uninterrupted run:
#   dem:       summary.toml (all but the lines that hold wall time, throughput, date,
#              run id) and every dataset and attribute of run.h5 (h5py; same exclusions);
#   calibrate: the law file's tables (check_calibrated_laws --same-as), runs.csv (all
#              but wall_s and dir) and no `segflux dem` left running.
# Usage: tests/soak/soak.sh BUILD_DIR [N_DEM=20] [N_CALIBRATE=5] [WORK=/tmp/segflux-soak]
# Prints one line per trial and a final "soak: N passed, M failed"; exits 1 on any failure.
set -uo pipefail
build=$(cd "$1" && pwd); n_dem=${2:-20}; n_cal=${3:-5}; work=${4:-/tmp/segflux-soak}
src=$(cd "$(dirname "$0")/../.." && pwd)
exe=$build/segflux
rm -rf "$work"; mkdir -p "$work"
pass=0; fail=0

# runs.csv without the columns that differ between two honest runs (wall_s, dir)
runs_table() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "wall_s" || $i == "dir") skip[i] = 1 }
           { line = ""; for (i = 1; i <= NF; ++i) if (!(i in skip)) line = line $i ","; print line }' "$1"
}
strip_summary() { grep -vE '^(# segflux|wall_s|particle_steps_per_s|run_id|created)' "$1"; }
same_h5() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import sys, h5py, numpy as np
skip = {"wall_s", "particle_steps_per_s", "created", "run_id"}
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
bad = []
def attrs(x, y, where):
    for k in set(x.attrs) | set(y.attrs):
        if k in skip: continue
        if k not in x.attrs or k not in y.attrs or not np.array_equal(np.asarray(x.attrs[k]), np.asarray(y.attrs[k])):
            bad.append(where + "@" + k)
def walk(x, y, where):
    attrs(x, y, where)
    for k in set(x) | set(y):
        if k not in x or k not in y: bad.append(where + "/" + k); continue
        if isinstance(x[k], h5py.Group): walk(x[k], y[k], where + "/" + k)
        else:
            attrs(x[k], y[k], where + "/" + k)
            if not np.array_equal(x[k][()], y[k][()], equal_nan=True): bad.append(where + "/" + k)
walk(a, b, "")
print("\n".join(bad)); sys.exit(1 if bad else 0)
PY
}
verdict() {  # name ok? detail
  if [ "$2" = 0 ]; then pass=$((pass + 1)); echo "ok    $1"; else fail=$((fail + 1)); echo "FAIL  $1: $3"; fi
}

# --- segflux dem: a small segregation run with a trap (every phase, every series) ---
exp=$work/exp.toml
cat > "$exp" <<'TOML'
experiment = "segregation"
seed = 3
[cell]
width_d = 12
particles = 200
P0 = 1600
V = 2.0
gravity = [0.0, -7.5]
[intruder]
diameter_d = 2.0
k = 800.0
[run]
steady_min = 0.5
steady_window = 0.25
steady_max = 3.0
measure_strain = 2.0
sample_strain = 0.02
TOML
t0=$(date +%s.%N)
"$exe" dem "$exp" -o "$work/dem_ref" -q >/dev/null || { echo "soak: the reference dem run failed"; exit 1; }
t_ref=$(echo "$(date +%s.%N) - $t0" | bc)
echo "dem reference: ${t_ref} s"
for k in $(seq 1 "$n_dem"); do
  out=$work/dem_$k; kills=0
  "$exe" dem "$exp" -o "$out" -q --checkpoint-every 0.2 >/dev/null 2>&1 &
  pid=$!
  while :; do
    sleep "$(awk -v m="$t_ref" -v s=$RANDOM 'BEGIN { srand(s); printf "%.3f", rand() * m * 0.6 }')"
    kill -9 "$pid" 2>/dev/null && kills=$((kills + 1))
    wait "$pid" 2>/dev/null
    [ -f "$out/summary.toml" ] && break
    if [ -f "$out/checkpoint.bin" ]; then args=(--resume); else args=(); fi
    "$exe" dem "$exp" -o "$out" -q --checkpoint-every 0.2 "${args[@]}" >/dev/null 2>&1 &
    pid=$!
    [ "$kills" -ge 6 ] && { wait "$pid"; break; }
  done
  d1=$(diff <(strip_summary "$work/dem_ref/summary.toml") <(strip_summary "$out/summary.toml") 2>&1)
  d2=$(same_h5 "$work/dem_ref/run.h5" "$out/run.h5" 2>&1)
  r=0; [ -n "$d1" ] || [ -n "$d2" ] && r=1
  verdict "dem trial $k ($kills kills)" "$r" "summary: ${d1:0:300} run.h5: ${d2:0:300}"
done

# --- segflux calibrate: the smoke campaign killed and rerun ---
if [ "$n_cal" -gt 0 ]; then
  t0=$(date +%s.%N)
  "$exe" calibrate "$src/examples/calibrate/smoke.toml" -o "$work/cal_ref/laws.h5" >/dev/null 2>&1 \
    || { echo "soak: the reference calibrate run failed"; exit 1; }
  t_cal=$(echo "$(date +%s.%N) - $t0" | bc)
  echo "calibrate reference: ${t_cal} s"
  for k in $(seq 1 "$n_cal"); do
    out=$work/cal_$k; kills=0
    while :; do
      "$exe" calibrate "$src/examples/calibrate/smoke.toml" -o "$out/laws.h5" >/dev/null 2>&1 &
      pid=$!
      [ "$kills" -ge 4 ] && { wait "$pid"; break; }
      sleep "$(awk -v m="$t_cal" -v s=$RANDOM 'BEGIN { srand(s); printf "%.3f", rand() * m * 0.5 }')"
      kill -9 "$pid" 2>/dev/null && kills=$((kills + 1))
      wait "$pid" 2>/dev/null
      [ -f "$out/laws.h5" ] && break
    done
    sleep 1
    orphans=$(pgrep -f "segflux dem .*$out" | wc -l)
    d1=$("$build/tests/calibrate/check_calibrated_laws" "$out/laws.h5" --same-as "$work/cal_ref/laws.h5" F G drag diffusivity 2>&1)
    r1=$?
    d2=$(diff <(runs_table "$work/cal_ref/laws.runs.csv") <(runs_table "$out/laws.runs.csv") 2>&1)
    r=0; [ "$r1" != 0 ] || [ -n "$d2" ] || [ "$orphans" != 0 ] && r=1
    verdict "calibrate trial $k ($kills kills)" "$r" "laws: ${d1:0:300} runs.csv: ${d2:0:300} orphans: $orphans"
  done
fi
echo "soak: $pass passed, $fail failed"
[ "$fail" = 0 ]
