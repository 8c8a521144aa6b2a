#!/usr/bin/env bash
# The binaries that only read scene files and plan (pto-plan, pto-bench, the scene fuzz targets)
# must not link gRPC (nor cpp-httplib): they are built on pto::io, not pto::server.
# Usage: no_grpc_test.sh REFERENCE BINARY...  REFERENCE is pto-server, which must link gRPC, so the
# check is known to see gRPC where it is.
set -euo pipefail
pattern='lib(grpc|gpr|cpp-httplib|httplib)[^ ]*\.so'
reference="$1"
shift
# ldd's output is read whole before grep looks at it: `ldd | grep -q` under pipefail fails now and
# then, when grep stops at the first match and ldd is killed by SIGPIPE.
if ! grep -Eq "$pattern" <<<"$(ldd "$reference")"; then
  echo "no_grpc_test: the reference $reference shows no gRPC in ldd; the check cannot see it" >&2
  exit 1
fi
status=0
for binary in "$@"; do
  libraries="$(ldd "$binary")"
  if linked="$(grep -E "$pattern" <<<"$libraries")"; then
    echo "no_grpc_test: $binary links gRPC or httplib:" >&2
    echo "$linked" >&2
    status=1
  else
    echo "no_grpc_test: $binary links no gRPC"
  fi
done
exit $status
