#!/usr/bin/env bash
# The paper's comparison in one command: doors and parking x {uniform, camera sampler} x seeds,
# each scene with its own time budget. Writes into OUT: per scene an OMPL benchmark log
# (<scene>.log, for ompl_benchmark_statistics.py / Planner Arena), a CSV (<scene>.csv, one row
# per run), plots (bench_<scene>.svg/.png) and the console table (<scene>.txt).
#
#   bench/run_suite.sh [OUT] [DOORS_SECONDS] [PARKING_SECONDS] [SEEDS] [CAMERA_FRACTION]
#   defaults:          build/bench-out 10      10                10      0.5
#
# The paper ran 1000 s (doors) and 300 s (parking); pass those budgets to repeat it at its scale.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$here/build/bench-out}"
doors_time="${2:-10}"
parking_time="${3:-10}"
seeds="${4:-10}"
camera="${5:-0.5}"
bench="${PTO_BENCH:-$here/build/release/bench/pto-bench}"
[[ -x "$bench" ]] || {
  echo "no $bench: cmake --preset release -DPTO_BUILD_BENCH=ON &&" \
       "cmake --build build/release --target pto-bench -j2" >&2
  exit 1
}
mkdir -p "$out"
for pair in "doors:$doors_time" "parking:$parking_time"; do
  scene="${pair%%:*}"
  budget="${pair#*:}"
  "$bench" --seeds "$seeds" --time "$budget" --sampler-camera "0,$camera" \
    --csv "$out/$scene.csv" --ompl-log "$out/$scene.log" --plot "$out/bench" \
    "$here/scenes/$scene.json" | tee "$out/$scene.txt"
done
echo "written: $out/{doors,parking}.{log,csv,txt}, $out/bench_{doors,parking}.{svg,png}"
