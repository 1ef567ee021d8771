#!/usr/bin/env bash
# End-to-end out-of-core runs for docs/benchmarks.md: generated scan-like meshes (tools/meshgen)
# resampled at about 10M cells under --max-ram, timed with /usr/bin/time -v next to a warm-cache
# `cat IN >/dev/null` of the same file measured in the same run.
#
#   bench/ooc_e2e.sh [BUILD_DIR] [WORK_DIR]     (defaults: build-ooc2, a fresh mktemp dir)
#   SIZES="1000000 10000000 90000000" CELLS=10000000 bench/ooc_e2e.sh
#
# The inputs go into WORK_DIR (several GB for 90M faces: check `df -h`), never into the repo;
# WORK_DIR is removed at the end unless KEEP=1. One line per run on stdout, tab-separated.
set -euo pipefail

BUILD=${1:-build-ooc2}
WORK=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-e2e.XXXXXX")}
SIZES=${SIZES:-"1000000 10000000 90000000"}
CELLS=${CELLS:-10000000}
BUDGETS=${BUDGETS:-"64M 256M 1G"}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
# Copies, so a rebuild during a long run does not change the binaries half-way.
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$WORK/"
MESHGEN=$WORK/meshgen
MIMESH=$WORK/mimesh

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo) RAM, kernel $(uname -r)," \
     "load $(cut -d' ' -f1-3 /proc/loadavg)"
# cpu_s (user + system) is the fairer figure when the machine is shared (see the load above).
printf '# %s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' case faces file_MB budget wall_s cpu_s peak_rss_MiB cat_s ratio_to_cat closed

# cat_seconds FILE: the second of two reads, so the page cache is warm.
cat_seconds() {
  cat "$1" >/dev/null
  local t0 t1
  t0=$(date +%s.%N); cat "$1" >/dev/null; t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l
}

# run CASE IN BUDGET [extra resample args]: one timed resample, its line on stdout.
run() {
  local name=$1 in=$2 budget=$3
  shift 3
  local out=$WORK/out.ply log=$WORK/time.log
  local cat_s; cat_s=$(cat_seconds "$in")
  if ! /usr/bin/time -v "$MIMESH" resample "$in" -o "$out" --cells "$CELLS" --max-ram "$budget" --tmp-dir "$WORK" \
    --json "$WORK/run.json" -q "$@" 2>"$log"; then
    printf '%s\t-\t%s\t%s\tFAILED: %s\n' "$name" "$(( $(stat -c %s "$in") / 1000000 ))" "$budget" "$(head -1 "$log")"
    return 0
  fi
  local wall cpu rss faces closed
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$log")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$log")
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$log")
  faces=$(grep -m1 '"input_triangles"' "$WORK/run.json" | tr -dc 0-9)
  if "$MIMESH" check -q "$out"; then closed=yes; else closed=NO; fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%.3f\t%.1f\t%s\n' "$name" "$faces" "$(( $(stat -c %s "$in") / 1000000 ))" "$budget" \
    "$wall" "$cpu" "$rss" "$cat_s" "$(echo "$wall / $cat_s" | bc -l)" "$closed"
  cp "$WORK/run.json" "$WORK/$name-$faces-$budget.json"
}

largest=${SIZES##* }
# Time against input size, binary STL (faces mapped and streamed, no vertex array).
for n in $SIZES; do
  "$MESHGEN" -n "$n" --stl "$WORK/blob-$n.stl" 2>/dev/null
  run stl "$WORK/blob-$n.stl" 256M
  [[ $n == "$largest" ]] || rm -f "$WORK/blob-$n.stl"
done
# Peak RSS against the budget, on the largest input.
for b in $BUDGETS; do
  [[ $b == 256M ]] || run stl-budget "$WORK/blob-$largest.stl" "$b"
done
rm -f "$WORK/blob-$largest.stl"
# The same surface with the faces shuffled.
"$MESHGEN" -n "$largest" --stl --shuffle "$WORK/shuffled.stl" 2>/dev/null
run stl-shuffled "$WORK/shuffled.stl" 256M
rm -f "$WORK/shuffled.stl"
# Indexed PLY, whose vertex array is larger than the budget at 90M faces (external dereferencing).
"$MESHGEN" -n "$largest" "$WORK/indexed.ply" 2>/dev/null
run ply-indexed "$WORK/indexed.ply" 256M
"$MESHGEN" -n "$largest" --shuffle "$WORK/indexed-shuffled.ply" 2>/dev/null
run ply-indexed-shuffled "$WORK/indexed-shuffled.ply" 256M
