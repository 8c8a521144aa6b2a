#!/usr/bin/env bash
# Scaling study: door chains with 3, 6 and 10 doors (8, 64, 1024 hypotheses; generated with
# scenes/make_door_chain.py into a temporary folder) and the corridor, each run stopping at its
# first complete tree. Prints a Markdown table of medians over the seeds: time to the first
# complete tree, reachable belief nodes, roadmap vertices, peak memory and where the time went.
#
#   bench/scaling.sh [SEEDS] [CAP_SECONDS] [OUT_CSV]
#   defaults:         5       120          (a temporary file)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
seeds="${1:-5}"
cap="${2:-120}"
bench="${PTO_BENCH:-$here/build/release/bench/pto-bench}"
[[ -x "$bench" ]] || { echo "no $bench (build the pto-bench target of the release preset)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
csv="${3:-$tmp/scaling.csv}"
for k in 3 6 10; do
  python3 "$here/scenes/make_door_chain.py" "$k" > "$tmp/door_chain_$k.json"
done
"$bench" --seeds "$seeds" --time "$cap" --stop-at-first-complete --csv "$csv" \
  "$tmp/door_chain_3.json" "$tmp/door_chain_6.json" "$tmp/door_chain_10.json" \
  "$here/scenes/corridor.json" >&2
python3 - "$csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
scenes = list(dict.fromkeys(r["scene"] for r in rows))
parts = [("sampling+nn", "time_sampling_s"), ("collision", "time_collision_s"),
         ("observation", "time_observation_s"), ("dynamic programme", "time_dp_s"),
         ("extraction", "time_extraction_s")]
print("| scene | hypotheses | complete | first complete tree, median (worst) | belief nodes "
      "| vertices | peak RSS | " + " | ".join(p for p, _ in parts) + " |")
print("|---" * (7 + len(parts)) + "|")
for s in scenes:
    rs = [r for r in rows if r["scene"] == s]
    med = lambda key: statistics.median(float(r[key]) for r in rs)
    firsts = [float(r["first_complete_s"]) for r in rs if float(r["first_complete_s"]) >= 0]
    total = sum(float(r["elapsed_s"]) for r in rs) or 1e-9
    split = [100 * sum(float(r[key]) for r in rs) / total for _, key in parts]
    first = (f"{statistics.median(firsts):.3f} s ({max(firsts):.3f} s)" if firsts else "none")
    print(f"| {s} | {rs[0]['hypotheses']} | {sum(int(r['complete']) for r in rs)}/{len(rs)} "
          f"| {first} | {med('belief_nodes'):.0f} | {med('vertices'):.0f} "
          f"| {med('peak_rss_kb') / 1024:.0f} MB | " + " | ".join(f"{v:.0f}%" for v in split) + " |")
PY
