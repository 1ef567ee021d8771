#!/usr/bin/env bash
# Installs the Debian packages mimesh builds and tests with. Idempotent: installs only what is missing.
#   scripts/install-deps.sh           what the build and the test suite need
#   scripts/install-deps.sh --bench   also the optional baselines of bench/ (OpenVDB for vs_openvdb.sh)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libtbb-dev libboost-iostreams-dev libboost-dev libzstd-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev libmeshoptimizer-dev
  libxxhash-dev time
  libopenmpi-dev openmpi-bin
  clang-14 libclang-rt-14-dev clang-format-14
  python3-matplotlib
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest
)
if [ "${1:-}" = "--bench" ]; then
  packages+=(libopenvdb-dev)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
