#!/usr/bin/env bash
# Indexed PLY at the speed of the STL path (issue 9): the generated statue (tools/meshgen
# --statue: bumpy, coloured, written patch by patch as a scanner would) resampled under
# --max-ram, every figure beside its baseline measured in the same run:
#   - a warm-cache `cat IN >/dev/null` of the same file (the second of two reads);
#   - the binary STL of the same surface;
#   - `--threads 1` against `--threads 2` on the scan-ordered PLY;
#   - with BEFORE=path/to/old/mimesh, the same PLY runs with the binary before the change;
#   - with BIG=N, an N-face scan-ordered PLY (generated, measured, deleted) against the SIZE run.
#
#   bench/ply_e2e.sh [BUILD_DIR] [WORK_DIR]      (defaults: build, a fresh mktemp dir)
#   SIZE=90000000 BIG=500000000 BEFORE=/tmp/old/mimesh bench/ply_e2e.sh build /work/tmp/ply_e2e
#
# The inputs go into WORK_DIR (about 2 GB per PLY of 90M faces, 4.5 GB for its STL, 10 GB for
# BIG=500000000, plus the spill of the shuffled run: check `df -h`), never into the repo;
# WORK_DIR is removed at the end unless KEEP=1. One tab-separated line per run on stdout.
set -euo pipefail

BUILD=${1:-build}
WORK=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-ply.XXXXXX")}
SIZE=${SIZE:-90000000}
BIG=${BIG:-}
CELLS=${CELLS:-10000000}
BUDGET=${BUDGET:-256M}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
# Copies, so a rebuild during a long run does not change the binaries half-way.
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$WORK/"
[[ -z ${BEFORE:-} ]] || cp "$BEFORE" "$WORK/mimesh-before"
MESHGEN=$WORK/meshgen

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo) RAM, kernel $(uname -r)," \
     "load $(cut -d' ' -f1-3 /proc/loadavg), --cells $CELLS --max-ram $BUDGET"
printf '# %s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' case faces file_MB threads wall_s cpu_s peak_rss_MiB \
  cat_s ratio_to_cat outliers disk_written_MB closed

# cat_seconds FILE: the second of two reads, so the page cache is warm.
cat_seconds() {
  cat "$1" >/dev/null
  local t0 t1
  t0=$(date +%s.%N); cat "$1" >/dev/null; t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l
}

declare -A WALL
# run CASE BINARY IN THREADS: one timed resample, its line on stdout, its wall time in WALL[CASE].
run() {
  local name=$1 bin=$2 in=$3 threads=$4
  local out=$WORK/out.ply log=$WORK/time.log json=$WORK/run.json
  local cat_s; cat_s=$(cat_seconds "$in")
  rm -f "$json"
  if ! /usr/bin/time -v "$bin" resample "$in" -o "$out" --cells "$CELLS" --max-ram "$BUDGET" --tmp-dir "$WORK" \
    --threads "$threads" --json "$json" -q 2>"$log"; then
    printf '%s\t-\t%s\t%s\tFAILED: %s\n' "$name" "$(( $(stat -c %s "$in") / 1000000 ))" "$threads" "$(head -1 "$log")"
    return 0
  fi
  local wall cpu rss faces closed outliers disk
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$log")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$log")
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$log")
  faces=$(grep -m1 '"input_triangles"' "$json" | tr -dc 0-9)
  outliers=$(grep -m1 '"outlier_faces"' "$json" | tr -dc 0-9 || true)
  disk=$(grep -m1 '"disk_bytes_written"' "$json" | tr -dc 0-9 || true)
  if "$WORK/mimesh" check -q "$out"; then closed=yes; else closed=NO; fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%.3f\t%.1f\t%s\t%s\t%s\n' "$name" "$faces" "$(( $(stat -c %s "$in") / 1000000 ))" \
    "$threads" "$wall" "$cpu" "$rss" "$cat_s" "$(echo "$wall / $cat_s" | bc -l)" "${outliers:--}" \
    "$([[ -n $disk ]] && echo $(( disk / 1000000 )) || echo -)" "$closed"
  WALL[$name]=$wall
  cp "$json" "$WORK/$name.json"
}

ratio() { echo "scale=2; $1 / $2" | bc -l; }

"$MESHGEN" --statue -n "$SIZE" --stl "$WORK/statue.stl" 2>/dev/null
run stl "$WORK/mimesh" "$WORK/statue.stl" 2
rm -f "$WORK/statue.stl"
"$MESHGEN" --statue -n "$SIZE" "$WORK/statue.ply" 2>/dev/null
run ply "$WORK/mimesh" "$WORK/statue.ply" 2
run ply-threads1 "$WORK/mimesh" "$WORK/statue.ply" 1
[[ -z ${BEFORE:-} ]] || run ply-before "$WORK/mimesh-before" "$WORK/statue.ply" 2
rm -f "$WORK/statue.ply"
"$MESHGEN" --statue -n "$SIZE" --shuffle "$WORK/shuffled.ply" 2>/dev/null
run ply-shuffled "$WORK/mimesh" "$WORK/shuffled.ply" 2
[[ -z ${BEFORE:-} ]] || run ply-shuffled-before "$WORK/mimesh-before" "$WORK/shuffled.ply" 2
rm -f "$WORK/shuffled.ply"
if [[ -n $BIG ]]; then
  "$MESHGEN" --statue -n "$BIG" "$WORK/big.ply" 2>/dev/null
  run ply-big "$WORK/mimesh" "$WORK/big.ply" 2
  rm -f "$WORK/big.ply"
fi

echo "# ply / stl wall: $(ratio "${WALL[ply]}" "${WALL[stl]}")x;" \
     "threads 1 / threads 2: $(ratio "${WALL[ply-threads1]}" "${WALL[ply]}")x"
[[ -z ${BEFORE:-} ]] || echo "# before / after: scan order $(ratio "${WALL[ply-before]}" "${WALL[ply]}")x," \
                             "shuffled $(ratio "${WALL[ply-shuffled-before]}" "${WALL[ply-shuffled]}")x"
[[ -z $BIG ]] || echo "# $BIG / $SIZE faces: size ratio $(ratio "$BIG" "$SIZE"), time ratio $(ratio "${WALL[ply-big]}" "${WALL[ply]}")"
