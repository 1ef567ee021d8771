#!/usr/bin/env bash
# Quick start: installs dependencies, builds, and resamples the bundled sample mesh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DMI_BUILD_TESTS=OFF
mkdir -p out
./build/tools/mimesh/mimesh resample docs/examples/bunny.ply -o out/bunny_mi.ply --cells 100000 --json out/bunny_mi.json
echo "wrote out/bunny_mi.ply and out/bunny_mi.json"
