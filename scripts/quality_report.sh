#!/usr/bin/env bash
# Error against output size for the real meshes of ../shared/data/meshes (docs/quality.md):
# resample each mesh at several grids, compare the output with the input (Metro-style, in cell
# diagonals), and keep every run's JSON report; then plot them with scripts/plot_quality.py.
# Not part of the test suite: about 5 minutes on 2 cores.
#
# usage: scripts/quality_report.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
build=${1:-build}
out=${2:-quality-report}
meshes_dir=${MIMESH_MESHES:-"$(dirname "$0")/../../shared/data/meshes"}
mimesh="$build/tools/mimesh/mimesh"
meshes=(npm_bunny cgal_fandisk cgal_armadillo acj_horse cgal_chinese_dragon)
resolutions=(64 128 256 512)
samples=${SAMPLES:-300000}
threads=${THREADS:-2}
mkdir -p "$out"
for m in "${meshes[@]}"; do
  in="$meshes_dir/$m.ply"
  for r in "${resolutions[@]}"; do
    base="$out/${m}_r$r"
    "$mimesh" resample "$in" -o "$base.ply" --resolution "$r" --threads "$threads" -q --json "$base.resample.json"
    h=$(python3 -c "import json,sys; print(repr(json.load(open(sys.argv[1]))['grid']['cell_size']))" "$base.resample.json")
    "$mimesh" compare "$in" "$base.ply" --samples "$samples" --cell-size "$h" --threads "$threads" -q \
      --json "$base.compare.json"
    "$mimesh" check "$base.ply" -q --json "$base.check.json" || echo "warning: $base.ply is not closed/manifold/oriented" >&2
    rm -f "$base.ply"
    echo "$m r=$r done" >&2
  done
done
"${PYTHON:-/usr/bin/python3}" "$(dirname "$0")/plot_quality.py" "$out" docs/quality.png  # Debian python3-matplotlib
