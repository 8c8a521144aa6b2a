#!/usr/bin/env bash
# Installs the Debian 12 packages that pto needs to build, test and run. Idempotent: packages
# already present are left as they are, and apt is only asked when something is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libfcl-dev libhwy-dev libeigen3-dev libosmesa6-dev libspdlog-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto openssl
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libcpp-httplib-dev libcairo2-dev libssl-dev liburdfdom-dev
  chromium chromium-driver python3-selenium  # the web view's real-browser test
  libpq-dev postgresql-15  # the shared scene registry and job queue (--database-url) and their tests
  python3-yaml  # the deploy manifests' consistency test
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q "${missing[@]}"
