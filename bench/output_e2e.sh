#!/usr/bin/env bash
# Large outputs, small inputs and thread scaling for docs/benchmarks.md ("Seal, reconstruct and
# write"): whole-process wall time, CPU time and peak RSS from /usr/bin/time -v, best of REPEAT.
#
#   bench/output_e2e.sh [BUILD_DIR] [BASELINE_MIMESH] [WORK_DIR]
#
# BUILD_DIR (default build) gives meshgen and the mimesh measured. BASELINE_MIMESH, when given,
# is an older mimesh binary run on the same inputs in the same run (the "before" column), and
# the outputs of both are compared byte for byte. Inputs go into WORK_DIR (about 0.3 GB), removed
# at the end unless KEEP=1. One line per run on stdout, tab-separated.
#
# Cases: the 10M-face statue (meshgen --statue, indexed PLY with colours) at --resolution 2048
# under --max-ram 256M with --threads 1 and 2 (about 42M output triangles); the 1M-face blob
# at 100k and 500k cells with the default budget, --threads 2.
set -euo pipefail

BUILD=${1:-build}
BASELINE=${2:-}
WORK=${3:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-output.XXXXXX")}
REPEAT=${REPEAT:-3}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
# Copies, so a rebuild during the run does not change the binaries half-way.
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$WORK/"
[[ -z $BASELINE ]] || cp "$BASELINE" "$WORK/mimesh-baseline"

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '# %s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' case binary threads wall_s cpu_s peak_rss_MiB out_triangles Mtri_per_s same_bytes

# run CASE BINARY THREADS IN [resample args]: the best wall time of REPEAT runs, its line on stdout.
run() {
  local name=$1 bin=$2 threads=$3 in=$4
  shift 4
  local out=$WORK/$name-$bin-$threads.ply log=$WORK/time.log best="" cpu="" rss=""
  for ((i = 0; i < REPEAT; ++i)); do
    /usr/bin/time -v "$WORK/$bin" resample "$in" -o "$out" --threads "$threads" --tmp-dir "$WORK" \
      --json "$WORK/run.json" -q "$@" 2>"$log"
    local wall
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$log")
    if [[ -z $best ]] || (( $(echo "$wall < $best" | bc -l) )); then
      best=$wall
      cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$log")
      rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$log")
    fi
  done
  local tris same=-
  tris=$(grep -m1 '"output_triangles"' "$WORK/run.json" | tr -dc 0-9)
  if [[ $bin != mimesh ]]; then
    if cmp -s "$out" "$WORK/$name-mimesh-$threads.ply"; then same=yes; else same=NO; fi
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%.2f\t%s\n' "$name" "$bin" "$threads" "$best" "$cpu" "$rss" "$tris" \
    "$(echo "$tris / $best / 1000000" | bc -l)" "$same"
}

binaries=mimesh
[[ -z $BASELINE ]] || binaries="mimesh mimesh-baseline"

"$WORK/meshgen" -n 1000000 "$WORK/blob-1m.ply" 2>/dev/null
for bin in $binaries; do
  run blob-100k "$bin" 2 "$WORK/blob-1m.ply" --cells 100000
  run blob-500k "$bin" 2 "$WORK/blob-1m.ply" --cells 500000
done

"$WORK/meshgen" -n 10000000 --statue "$WORK/statue-10m.ply" 2>/dev/null
for bin in $binaries; do
  for threads in 1 2; do
    run statue-2048 "$bin" "$threads" "$WORK/statue-10m.ply" --resolution 2048 --max-ram 256M
  done
done
if cmp -s "$WORK/statue-2048-mimesh-1.ply" "$WORK/statue-2048-mimesh-2.ply"; then
  echo "# statue-2048: --threads 1 and --threads 2 outputs are byte-identical"
else
  echo "# statue-2048: --threads 1 and --threads 2 outputs DIFFER"
fi
