#!/usr/bin/env bash
# Thread scaling of the large runs for docs/benchmarks.md (issue 9, item 4): `--threads 1`
# against `--threads 2` in one run, beside an older binary measured in the same run.
#
#   bench/threads_e2e.sh [BUILD_DIR] [BASELINE_MIMESH] [WORK_DIR]
#
# BUILD_DIR (default build) gives meshgen and the mimesh measured. BASELINE_MIMESH, when given,
# is an older mimesh run on the same inputs in the same run, and every output is compared byte
# for byte with the measured binary's. Inputs go into WORK_DIR (about 2.1 GB with the 90M case),
# removed at the end unless KEEP=1.
#
# Cases (CASES, default "statue-2048 statue-90m"):
#   statue-2048  meshgen --statue -n 10000000 (indexed PLY with colours, 0.2 GB) resampled at
#                --resolution 2048 --max-ram 256M: about 42M output triangles
#   statue-90m   meshgen --statue -n 90000000 (1.84 GB) at --cells 10000000 --max-ram 256M
# Each case runs REPEAT rounds (default 3); a round runs every binary with --threads 1 and
# --threads 2, in turn, so that a drift of the machine's speed touches all of them alike. One
# line per run (whole-process wall and CPU seconds and peak RSS from /usr/bin/time -v, stage
# seconds from --json), then per case and binary the medians and the median of the round by
# round ratio wall(threads 1) / wall(threads 2).
set -euo pipefail

BUILD=${1:-build}
BASELINE=${2:-}
WORK=${3:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-threads.XXXXXX")}
REPEAT=${REPEAT:-3}
CASES=${CASES:-statue-2048 statue-90m}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
# Copies, so that a rebuild during the run does not change the binaries half-way.
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$WORK/"
binaries=mimesh
if [[ -n $BASELINE ]]; then
  cp "$BASELINE" "$WORK/mimesh-baseline"
  binaries="mimesh mimesh-baseline"
fi

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
     "load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '# %s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' case binary threads round wall_s cpu_s peak_rss_MiB \
  out_triangles discretize_s seal_s reconstruct_s write_s same_bytes

RESULTS=$WORK/results.tsv
: >"$RESULTS"

# run CASE BINARY THREADS ROUND IN [resample args]: one run, its line on stdout and in RESULTS.
run() {
  local name=$1 bin=$2 threads=$3 round=$4 in=$5
  shift 5
  local out=$WORK/$name-$bin-$threads.ply log=$WORK/time.log json=$WORK/run.json
  /usr/bin/time -v "$WORK/$bin" resample "$in" -o "$out" --threads "$threads" --tmp-dir "$WORK" --json "$json" -q \
    "$@" 2>"$log"
  local wall cpu rss stages same=-
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$log")
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$log")
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$log")
  stages=$(python3 -c 'import json, sys
j = json.load(open(sys.argv[1])); s = j["seconds"]
print("\t".join([str(j["output_triangles"])] + ["%.2f" % s.get(k, 0) for k in ("discretize", "seal", "reconstruct", "write")]))' "$json")
  # Every output is compared with the first one of its case: threads and binaries alike.
  if [[ -f $WORK/$name-reference.ply ]]; then
    if cmp -s "$out" "$WORK/$name-reference.ply"; then same=yes; else same=NO; fi
  else
    mv "$out" "$WORK/$name-reference.ply"
  fi
  rm -f "$out"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$bin" "$threads" "$round" "$wall" "$cpu" "$rss" "$stages" "$same" |
    tee -a "$RESULTS"
}

# summary CASE: medians per binary and thread count, and the median of the round ratios.
summary() {
  python3 - "$RESULTS" "$1" <<'EOF'
import statistics, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if l.startswith(sys.argv[2] + "\t")]
by = {}
for r in rows:
    by.setdefault((r[1], r[2]), {})[r[3]] = (float(r[4]), float(r[5]), float(r[6]))
for binary in sorted({k[0] for k in by}):
    line = []
    for threads in ("1", "2"):
        runs = list(by.get((binary, threads), {}).values())
        if runs:
            line.append("threads %s: wall %.2f cpu %.2f rss %.1f MiB" % (threads, statistics.median(r[0] for r in runs),
                        statistics.median(r[1] for r in runs), max(r[2] for r in runs)))
    one, two = by.get((binary, "1"), {}), by.get((binary, "2"), {})
    ratios = [one[k][0] / two[k][0] for k in one if k in two and two[k][0] > 0]
    if ratios:
        line.append("wall threads 1 / threads 2: median %.2fx (%s)" % (statistics.median(ratios),
                    ", ".join("%.2f" % r for r in ratios)))
    print("# %s %s: %s" % (sys.argv[2], binary, "; ".join(line)))
EOF
}

for name in $CASES; do
  case $name in
    statue-2048)
      in=$WORK/statue-10m.ply
      [[ -f $in ]] || "$WORK/meshgen" -n 10000000 --statue "$in" 2>/dev/null
      args=(--resolution 2048 --max-ram 256M) ;;
    statue-90m)
      in=$WORK/statue-90m.ply
      [[ -f $in ]] || "$WORK/meshgen" -n 90000000 --statue "$in" 2>/dev/null
      args=(--cells 10000000 --max-ram 256M) ;;
    *) echo "unknown case $name" >&2; exit 2 ;;
  esac
  cat "$in" >/dev/null  # warm: every run reads the input from the page cache
  for ((round = 1; round <= REPEAT; ++round)); do
    for bin in $binaries; do
      for threads in 1 2; do run "$name" "$bin" "$threads" "$round" "$in" "${args[@]}"; done
    done
  done
  summary "$name"
  rm -f "$WORK/$name-reference.ply"
done
