#!/usr/bin/env bash
# The end-to-end demo (the README's first command): starts pto-server on a free loopback port in
# the background, plans the doors scene with the pto CLI (live progress on a terminal), writes
# doors_tree.json, doors.svg and doors.png in the current folder, and stops the server.
# Usage: scripts/demo.sh [BUILD_DIR]   (default build/release)
set -euo pipefail

build="${1:-build/release}"
here="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
"$build/server/pto-server" --listen 127.0.0.1:0 --log-level warn >"$work/server.out" 2>"$work/server.log" &
server=$!
stop() {
  kill -TERM "$server" 2>/dev/null || true
  wait "$server" 2>/dev/null || true
  rm -rf "$work"
}
trap stop EXIT

port=""
for _ in $(seq 1 100); do
  port="$(sed -n 's/^pto-server listening on .*:\([0-9][0-9]*\)$/\1/p' "$work/server.out")"
  [ -n "$port" ] && break
  if ! kill -0 "$server" 2>/dev/null; then
    echo "demo: pto-server did not start:" >&2
    cat "$work/server.log" >&2
    exit 3
  fi
  sleep 0.1
done
[ -n "$port" ] || { echo "demo: pto-server printed no port" >&2; exit 3; }
echo "demo: pto-server on 127.0.0.1:$port"

pto=("$build/client/pto" --server "127.0.0.1:$port")
"${pto[@]}" health
"${pto[@]}" plan "$here/scenes/doors.json" --time 5s --out doors_tree.json --picture doors.svg
"$build/client/pto" render "$here/scenes/doors.json" doors_tree.json -o doors.png
echo "demo: wrote doors_tree.json, doors.svg and doors.png"
