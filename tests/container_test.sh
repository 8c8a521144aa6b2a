#!/usr/bin/env bash
# The pto-server container image end to end: builds it with deploy/build-image.sh from BUILD_DIR,
# runs it with podman (runc, host network on 127.0.0.1 only, a named volume for /var/lib/pto) and
# drives it with the host's pto CLI: health (and the image's healthcheck command, on the test's
# port), metrics, scene put, plans with both camera models (the rendered one needs OSMesa and
# llvmpipe in the image), a detached job watched and cancelled, a restart that keeps the scene,
# and a SIGTERM stop that exits 0. Prints "SKIPPED: reason" and exits 77 where podman cannot run a container.
# Usage: container_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"
source="$(cd "$2" && pwd)"
skip() { echo "SKIPPED: $*"; exit 77; }

command -v podman >/dev/null || skip "podman is not installed"
command -v runc >/dev/null || skip "runc is not installed"
podman=(timeout 120 podman --runtime runc)
limits=(--ulimit nofile=1024:1024 --ulimit nproc=1024:1024)
image="localhost/pto-server:ctest-$$"
name="pto-ctest-$$"
volume="pto-ctest-$$"
work="$(mktemp -d)"
cleanup() {
  local rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ] && "${podman[@]}" container exists "$name" 2>/dev/null; then
    echo "container_test: failed; the server's log:" >&2
    "${podman[@]}" logs "$name" 2>&1 | tail -40 >&2 || true
  fi
  "${podman[@]}" rm -f -v -t 0 "$name" >/dev/null 2>&1 || true
  "${podman[@]}" volume rm -f "$volume" >/dev/null 2>&1 || true
  "${podman[@]}" rmi -f "$image" >/dev/null 2>&1 || true
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT
fail() { echo "container_test: FAIL: $*" >&2; exit 1; }
started=$SECONDS
step() { echo "container_test: [$((SECONDS - started)) s] $*"; }

step "building $image from $build"
PTO_IMAGE="$image" bash "$source/deploy/build-image.sh" "$build"
if ! "${podman[@]}" run --rm "${limits[@]}" --network=none --no-healthcheck \
    --entrypoint /usr/local/bin/pto "$image" --help >"$work/probe.out" 2>"$work/probe.err"; then
  skip "podman cannot run a container here: $(grep -v 'level=' "$work/probe.err" | head -1)"
fi
healthcheck="$("${podman[@]}" image inspect --format '{{.HealthCheck.Test}}' "$image")"
[ "$healthcheck" = "[CMD /usr/local/bin/pto --server 127.0.0.1:50051 --timeout 3 health]" ] ||
  fail "the image's healthcheck is '$healthcheck'"

# A free loopback port (nothing answers on it), at most 50 tries.
free_port() {
  local p
  for _ in $(seq 1 50); do
    p=$((20000 + RANDOM % 40000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then echo "$p"; return 0; fi
  done
  return 1
}
port="$(free_port)" || fail "no free port"
metrics_port="$(free_port)" || fail "no free port"
[ "$port" != "$metrics_port" ] || metrics_port=$((port + 1))
pto() { timeout 90 "$build/client/pto" --server "127.0.0.1:$port" "$@"; }
# Waits (at most 20 s) until the server answers SERVING.
wait_healthy() {
  for _ in $(seq 1 100); do
    if [ "$(pto --timeout 1 health 2>/dev/null)" = "SERVING" ]; then return 0; fi
    sleep 0.2
  done
  fail "the server in the container is not SERVING after 20 s"
}

step "starting $name on 127.0.0.1:$port (metrics $metrics_port), volume $volume"
"${podman[@]}" volume create "$volume" >/dev/null
"${podman[@]}" run -d --name "$name" "${limits[@]}" --network=host \
  -e "PTO_LISTEN=127.0.0.1:$port" -e "PTO_METRICS_ADDRESS=127.0.0.1:$metrics_port" \
  --health-cmd "[\"/usr/local/bin/pto\", \"--server\", \"127.0.0.1:$port\", \"--timeout\", \"3\", \"health\"]" \
  -v "$volume:/var/lib/pto" "$image" >/dev/null 2>"$work/run.err" || { cat "$work/run.err" >&2; fail "podman run"; }
wait_healthy
"${podman[@]}" healthcheck run "$name" 2>/dev/null || fail "the image's healthcheck is not healthy"
inside="$("${podman[@]}" exec "$name" /usr/local/bin/pto --server "127.0.0.1:$port" health)" || true
[ "$inside" = "SERVING" ] || fail "the CLI inside the image does not reach the server: $inside"
(exec 3<>"/dev/tcp/127.0.0.1/$metrics_port" &&
  printf 'GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3 && timeout 10 cat <&3) >"$work/metrics.txt" 2>&1 || true
grep -q '^pto_jobs_submitted_total' "$work/metrics.txt" || fail "no metrics on 127.0.0.1:$metrics_port"

step "scene put and plans"
pto scene put "$source/scenes/doors.json" | tee "$work/put.out"
grep -q "stored doors version 1" "$work/put.out" || fail "scene put"
pto plan --scene doors --time 2s --out "$work/tree.json" >"$work/plan.out" || fail "plan exit $?"
grep -q '"nodes"' "$work/tree.json" || fail "plan wrote no tree"
pto plan --scene doors --time 2s --set observation_model=RENDERED >"$work/rendered.out" ||
  fail "rendered plan exit $?: $(tail -3 "$work/rendered.out")"

step "a detached job, watched and cancelled"
job="$(pto plan --scene doors --time 120s --detach)"
[[ "$job" =~ ^job- ]] || fail "plan --detach printed '$job'"
pto job watch "$job" >"$work/watch.out" 2>&1 &
watcher=$!
for _ in $(seq 1 50); do
  grep -q improvement "$work/watch.out" && break
  sleep 0.2
done
pto job cancel "$job" >/dev/null || fail "job cancel"
watch_rc=0
wait "$watcher" || watch_rc=$?
[ "$watch_rc" -eq 1 ] || fail "job watch exited $watch_rc, not 1 (cancelled): $(tail -3 "$work/watch.out")"
grep -q "cancelled by CancelJob" "$work/watch.out" || fail "job watch did not report the cancellation"
pto job get "$job" >"$work/get.out"
grep -q "^$job  *cancelled" "$work/get.out" || fail "job get: not cancelled: $(head -1 "$work/get.out")"

step "restart: the scene is still there"
"${podman[@]}" restart -t 30 "$name" >/dev/null 2>&1 || fail "podman restart"
wait_healthy
pto scene ls | tee "$work/ls.out"
grep -q '^doors ' "$work/ls.out" || fail "scene ls after the restart does not list doors"

step "stop (SIGTERM)"
"${podman[@]}" stop -t 30 "$name" >/dev/null 2>&1 || fail "podman stop"
code="$("${podman[@]}" inspect --format '{{.State.ExitCode}}' "$name")"
[ "$code" = "0" ] || fail "pto-server exited $code after SIGTERM, not 0"
"${podman[@]}" logs "$name" >"$work/server.log" 2>&1
grep -q "event=server_stopped" "$work/server.log" || fail "no server_stopped in the log"
step "passed"
