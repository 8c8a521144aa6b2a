#!/usr/bin/env bash
# Scaling study: door chains with 3, 6, 10, 14 and 16 doors (8 to 65 536 hypotheses; 3 and 6
# generated with scenes/make_door_chain.py into a temporary folder, 10, 14 and 16 shipped) and the
# corridor, each run stopping at its first complete tree. Prints a Markdown table of medians over
# the seeds: time to the first complete tree, belief nodes created and expanded, roadmap vertices,
# peak memory and where the time went; with PLOT, writes an SVG of time to the first tree and
# peak RSS against the number of hypotheses.
#
#   bench/scaling.sh [SEEDS] [CAP_SECONDS] [OUT_CSV] [DP] [PLOT]
#   defaults:         5       120          (temp)    auto    (none)
#   DP: the belief solvers, comma separated (auto, bounded, incremental, exhaustive), as pto-bench --dp.
#   PTO_SCALING_DOORS="3 6 10" picks the chains.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
seeds="${1:-5}"
cap="${2:-120}"
dp="${4:-auto}"
plot="${5:-}"
bench="${PTO_BENCH:-$here/build/release/bench/pto-bench}"
[[ -x "$bench" ]] || { echo "no $bench (build the pto-bench target of the release preset)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
csv="${3:-$tmp/scaling.csv}"
files=()
for k in ${PTO_SCALING_DOORS:-3 6 10 14 16}; do
  if [[ -f "$here/scenes/door_chain_$k.json" ]]; then
    files+=("$here/scenes/door_chain_$k.json")
  else
    python3 "$here/scenes/make_door_chain.py" "$k" > "$tmp/door_chain_$k.json"
    files+=("$tmp/door_chain_$k.json")
  fi
done
"$bench" --seeds "$seeds" --time "$cap" --stop-at-first-complete --dp "$dp" --csv "$csv" \
  "${files[@]}" "$here/scenes/corridor.json" >&2
python3 - "$csv" "$plot" <<'PY'
import csv, math, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
keys = list(dict.fromkeys((r["scene"], r["config"]) for r in rows))
parts = [("sampling+nn", "time_sampling_s"), ("collision", "time_collision_s"),
         ("observation", "time_observation_s"), ("dynamic programme", "time_dp_s"),
         ("extraction", "time_extraction_s")]
print("| scene | solver | hypotheses | complete | first complete tree, median (worst) "
      "| beliefs created / expanded | vertices | peak RSS, median (worst) | "
      + " | ".join(p for p, _ in parts) + " |")
print("|---" * (8 + len(parts)) + "|")
points = {}
for s, c in keys:
    rs = [r for r in rows if r["scene"] == s and r["config"] == c]
    med = lambda key: statistics.median(float(r[key]) for r in rs)
    firsts = [float(r["first_complete_s"]) for r in rs if float(r["first_complete_s"]) >= 0]
    rss = [float(r["peak_rss_kb"]) / 1024 for r in rs]
    total = sum(float(r["elapsed_s"]) for r in rs) or 1e-9
    split = [100 * sum(float(r[key]) for r in rs) / total for _, key in parts]
    first = (f"{statistics.median(firsts):.3f} s ({max(firsts):.3f} s)" if firsts else "none")
    solver = c.split("+", 1)[1] if "+" in c else "auto"
    print(f"| {s} | {solver} | {rs[0]['hypotheses']} | {sum(int(r['complete']) for r in rs)}/{len(rs)} "
          f"| {first} | {med('belief_nodes'):.0f} / {med('beliefs_expanded'):.0f} "
          f"| {med('vertices'):.0f} | {statistics.median(rss):.0f} MB ({max(rss):.0f} MB) | "
          + " | ".join(f"{v:.0f}%" for v in split) + " |")
    if s.startswith("door_chain") and firsts:
        points.setdefault(solver, []).append(
            (int(rs[0]["hypotheses"]), statistics.median(firsts), max(firsts), statistics.median(rss)))
if sys.argv[2] and points:
    # Two log-log panels: time to the first complete tree (median, bar to the worst seed) and
    # peak RSS, against the number of hypotheses.
    W, H, L, B, T = 360, 260, 60, 40, 20
    def panel(x0, title, values, lo, hi, unit):
        out = [f'<g transform="translate({x0},0)">',
               f'<text x="{L + (W - L) / 2}" y="14" text-anchor="middle" font-size="13">{title}</text>',
               f'<rect x="{L}" y="{T}" width="{W - L - 10}" height="{H - T - B}" fill="none" stroke="#888"/>']
        X = lambda n: L + (W - L - 10) * (math.log2(n) - 2) / (17 - 2)
        Y = lambda v: T + (H - T - B) * (1 - (math.log10(v) - lo) / (hi - lo))
        for n in (8, 64, 1024, 16384, 65536):
            out.append(f'<text x="{X(n)}" y="{H - B + 14}" text-anchor="middle" font-size="10">{n}</text>')
        for e in range(int(lo), int(hi) + 1):
            out.append(f'<text x="{L - 4}" y="{Y(10 ** e) + 3}" text-anchor="end" font-size="10">{10 ** e:g} {unit}</text>')
        out.append(f'<text x="{L + (W - L) / 2}" y="{H - 6}" text-anchor="middle" font-size="11">hypotheses</text>')
        for colour, (solver, pts) in zip(("#1f77b4", "#d62728"), sorted(points.items())):
            pts = sorted(pts)
            vals = [(n, values(p)) for n, *p in pts]
            out.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (
                colour, " ".join(f"{X(n):.1f},{Y(max(v[0], 10 ** lo)):.1f}" for n, v in vals)))
            for n, v in vals:
                out.append(f'<circle cx="{X(n):.1f}" cy="{Y(max(v[0], 10 ** lo)):.1f}" r="3" fill="{colour}"/>')
                if v[1] is not None:
                    out.append(f'<line x1="{X(n):.1f}" x2="{X(n):.1f}" y1="{Y(max(v[0], 10 ** lo)):.1f}" '
                               f'y2="{Y(max(v[1], 10 ** lo)):.1f}" stroke="{colour}"/>')
            out.append(f'<text x="{L + 8}" y="{T + 14 + 14 * list(sorted(points)).index(solver)}" '
                       f'font-size="11" fill="{colour}">{solver}</text>')
        return out + ["</g>"]
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * W}" height="{H}" font-family="sans-serif">',
           '<rect width="100%" height="100%" fill="white"/>']
    svg += panel(0, "first complete tree (median, bar: worst)", lambda p: (p[0], p[1]), -3, 2, "s")
    svg += panel(W, "peak RSS (median)", lambda p: (p[2], None), 1, 4, "MB")
    svg.append("</svg>")
    open(sys.argv[2], "w").write("\n".join(svg) + "\n")
PY
