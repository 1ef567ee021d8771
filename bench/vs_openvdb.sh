#!/usr/bin/env bash
# mimesh against OpenVDB 10 (issue 3, docs/benchmarks.md): the same closed input at the same
# cell size, `mimesh resample` against bench/openvdb_remesh (meshToLevelSet + volumeToMesh,
# voxel centres on mimesh's grid nodes), both under /usr/bin/time -v, errors from
# `mimesh compare OUT IN` in cell diagonals.
#
#   bench/vs_openvdb.sh [BUILD_DIR] [WORK_DIR]     (defaults: build-vdb, a fresh mktemp dir)
#   FACES=1000000 CELLS="100000 500000" REPEAT=3 MESHES="/path/a.ply ..." bench/vs_openvdb.sh
#
# BUILD_DIR needs -DMI_BUILD_BENCH=ON and OpenVDB (scripts/install-deps.sh --bench) for the
# openvdb_remesh target. The generated input (tools/meshgen, a closed genus-0 blob as binary
# PLY) goes into WORK_DIR, removed at the end unless KEEP=1. MESHES are extra inputs (unset:
# cgal_armadillo.ply of the shared meshes when present; empty: none). Each program runs REPEAT times per
# case; the table gives the fastest wall time of each and the CPU seconds and peak RSS of that
# run. Tab-separated lines on stdout.
set -euo pipefail

BUILD=${1:-build-vdb}
WORK=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-vdb.XXXXXX")}
FACES=${FACES:-1000000}
CELLS=${CELLS:-"100000 500000"}
REPEAT=${REPEAT:-3}
SHARED=${MIMESH_MESHES:-$(dirname "$0")/../../shared/data/meshes}
MESHES=${MESHES-$( [[ -f $SHARED/cgal_armadillo.ply ]] && echo "$SHARED/cgal_armadillo.ply" || true)}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
for b in tools/meshgen/meshgen tools/mimesh/mimesh bench/openvdb_remesh; do
  [[ -x $BUILD/$b ]] || { echo "vs_openvdb: $BUILD/$b missing (build with -DMI_BUILD_BENCH=ON and OpenVDB)" >&2; exit 2; }
  # Copies, so a rebuild during the run does not change the binaries half-way.
  cp "$BUILD/$b" "$WORK/"
done
MIMESH=$WORK/mimesh
VDB=$WORK/openvdb_remesh

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo) RAM, kernel $(uname -r), uptime: $(uptime)"
columns=(mesh faces cells grid mi_wall_s mi_cpu_s mi_rss_MiB vdb_wall_s vdb_cpu_s vdb_rss_MiB vdb_stages_rss_MiB vdb/mi_wall vdb/mi_cpu
         mi_mean mi_rms mi_max vdb_mean vdb_rms vdb_max mi_closed vdb_closed load)
(IFS=$'\t'; echo "# ${columns[*]}")

# timed LOG CMD...: runs CMD under /usr/bin/time -v (stderr to LOG, stdout kept).
timed() {
  local log=$1
  shift
  /usr/bin/time -v "$@" 2>"$log"
}
wall_of() { awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$1"; }
cpu_of() { awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$1"; }
rss_of() { awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$1"; }
json() { python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# best NAME: keeps $WORK/NAME.best.{log,json} from the fastest of the runs in $WORK/NAME.{log,json}.
best() {
  if [[ ! -f $WORK/$1.best.log ]] || (( $(echo "$(wall_of "$WORK/$1.log") < $(wall_of "$WORK/$1.best.log")" | bc -l) )); then
    cp "$WORK/$1.log" "$WORK/$1.best.log"
    cp "$WORK/$1.json" "$WORK/$1.best.json"
  fi
}

# compare OUT IN H: "mean rms max" of the symmetric distance, in cell diagonals.
errors() {
  "$MIMESH" compare "$1" "$2" --cell-size "$3" --json "$WORK/cmp.json" -q
  json "$WORK/cmp.json" '" ".join("%.4f" % j["symmetric"]["cell_diagonals"][k] for k in ("mean", "rms", "max"))'
}

closed() { if "$MIMESH" check -q "$1"; then echo yes; else echo NO; fi; }

run_case() {
  local name=$1 in=$2 cells=$3
  rm -f "$WORK"/{mi,vdb}.best.{log,json}
  local load_before; load_before=$(cut -d' ' -f1 /proc/loadavg)
  for ((r = 0; r < REPEAT; ++r)); do
    timed "$WORK/mi.log" "$MIMESH" resample "$in" -o "$WORK/mi.ply" --cells "$cells" --json "$WORK/mi.json" -q
    best mi
  done
  local h origin grid faces
  h=$(json "$WORK/mi.json" 'repr(j["grid"]["cell_size"])')
  origin=$(json "$WORK/mi.json" '",".join(repr(v) for v in j["grid"]["origin"])')
  grid=$(json "$WORK/mi.json" '"x".join(str(v) for v in j["grid"]["cells"])')
  faces=$(json "$WORK/mi.json" 'j["input_triangles"]')
  for ((r = 0; r < REPEAT; ++r)); do
    timed "$WORK/vdb.log" "$VDB" "$in" "$WORK/vdb.ply" --voxel-size "$h" --origin "$origin" >"$WORK/vdb.json"
    best vdb
  done
  # openvdb_remesh resets the kernel's high-water mark between its stages, so /usr/bin/time
  # understates its peak: take the whole-process and the stages-only figures from its JSON.
  local vdb_rss vdb_stages_rss
  vdb_rss=$(json "$WORK/vdb.best.json" '"%.1f" % (j["peak_rss_bytes"] / 1048576)')
  vdb_stages_rss=$(json "$WORK/vdb.best.json" '"%.1f" % (j["peak_rss_openvdb_stages_bytes"] / 1048576)')
  local mw vw mc vc
  mw=$(wall_of "$WORK/mi.best.log"); vw=$(wall_of "$WORK/vdb.best.log")
  mc=$(cpu_of "$WORK/mi.best.log"); vc=$(cpu_of "$WORK/vdb.best.log")
  local mi_err vdb_err
  mi_err=$(errors "$WORK/mi.ply" "$in" "$h")
  vdb_err=$(errors "$WORK/vdb.ply" "$in" "$h")
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%.1f\t%.1f\t%s\t%s\t%s\t%s\t%s\n' "$name" "$faces" "$cells" "$grid" \
    "$mw" "$mc" "$(rss_of "$WORK/mi.best.log")" "$vw" "$vc" "$vdb_rss" "$vdb_stages_rss" \
    "$(echo "$vw / $mw" | bc -l)" "$(echo "$vc / $mc" | bc -l)" \
    "${mi_err// /$'\t'}" "${vdb_err// /$'\t'}" "$(closed "$WORK/mi.ply")" "$(closed "$WORK/vdb.ply")" \
    "$load_before-$(cut -d' ' -f1 /proc/loadavg)"
  cp "$WORK/vdb.best.json" "$WORK/$name-$cells-vdb.json"
  cp "$WORK/mi.best.json" "$WORK/$name-$cells-mi.json"
}

"$WORK/meshgen" -n "$FACES" "$WORK/blob.ply" 2>/dev/null
for c in $CELLS; do run_case blob "$WORK/blob.ply" "$c"; done
for m in $MESHES; do
  for c in $CELLS; do run_case "$(basename "$m" .ply)" "$m" "$c"; done
done
