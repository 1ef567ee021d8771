#!/usr/bin/env bash
# Installs dependencies, builds everything with the tests, and runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DMI_BUILD_TESTS=ON
ctest --test-dir build --output-on-failure -j "$(nproc)"
