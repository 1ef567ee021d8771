#!/usr/bin/env bash
# Every mode under one budget, then interrupted half-way: the promises of the README checked
# where users meet them (docs/benchmarks.md, "Every mode under a budget").
#
#   bench/modes_e2e.sh [BUILD_DIR] [WORK_DIR]
#
# BUILD_DIR (default build) gives meshgen and mimesh. Inputs go into WORK_DIR (about 0.5 GB),
# removed at the end unless KEEP=1. BUDGET (default 64M) is the --max-ram of every run.
#
# Per mode, one line on stdout (tab-separated): the run's exit status, wall and CPU seconds,
# peak RSS against the budget, and what it left in the output and temporary folders; then the
# same command sent SIGINT at half its wall time: the exit status (130 expected), whether an
# output appeared, and what was left. Inputs: the statue (meshgen --statue, indexed PLY with
# colours, scan order) and a dirty blob (noise, holes, overlapping sheets, flipped patches,
# shuffled faces, as a binary STL), FACES faces each (default 2000000).
set -euo pipefail

BUILD=${1:-build}
WORK=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-modes.XXXXXX")}
BUDGET=${BUDGET:-64M}
FACES=${FACES:-2000000}
mkdir -p "$WORK"
[[ ${KEEP:-0} == 1 ]] || trap 'rm -rf "$WORK"' EXIT
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$WORK/"
[[ ! -x $BUILD/tools/mimesh/mimesh-mpi ]] || cp "$BUILD/tools/mimesh/mimesh-mpi" "$WORK/"
M=$WORK/mimesh

"$WORK/meshgen" --statue -n "$FACES" "$WORK/statue.ply" 2>/dev/null
"$WORK/meshgen" -n "$FACES" --noise 0.01 --holes 8 --sheets 2 --flipped 3 --shuffle --stl --seed 7 \
  "$WORK/dirty.stl" 2>/dev/null
mkdir -p "$WORK/archive/a" "$WORK/archive/b"
ln -sf "$WORK/statue.ply" "$WORK/archive/a/statue.ply"
ln -sf "$WORK/dirty.stl" "$WORK/archive/b/dirty.stl"
cat >"$WORK/scene.json" <<EOF
{ "root": {"op": "difference", "children": [
    {"mesh": "statue.ply"},
    {"implicit": "sin(9*x)*cos(9*y) + sin(9*y)*cos(9*z) + sin(9*z)*cos(9*x) + 0.8",
     "bounds": [[-0.5, -2, -2], [2, 2, 2]]}]}}
EOF

budget_bytes=$(numfmt --from=iec "$BUDGET")
echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), budget $BUDGET," \
     "inputs $FACES faces, mimesh $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null || echo '?')"
printf '# %s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' mode exit wall_s cpu_s peak_MiB peak_over_budget left_behind \
  sigint_exit sigint_output sigint_left_behind

# leftovers OUTPUT_DIR: output temporaries there ("NAME.tmp-PID...") and anything at all in the
# run's temporary folder.
leftovers() {
  echo $(($(find "$1" -name '*.tmp-*' 2>/dev/null | wc -l) + $(find "$WORK/tmp" -mindepth 1 2>/dev/null | wc -l)))
}

# mode NAME OUTPUT COMMAND...: COMMAND writes OUTPUT (a file or a folder) and puts its temporary
# files under $WORK/tmp.
mode() {
  local name=$1 output=$2
  shift 2
  rm -rf "$output" "$WORK/tmp" && mkdir -p "$WORK/tmp"
  local log=$WORK/time.log status=0
  /usr/bin/time -v "$@" 2>"$log" >/dev/null || status=$?
  local wall cpu rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s}' "$log")
  cpu=$(awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$log")
  rss=$(awk -F': ' '/Maximum resident set size/ {print $2 * 1024}' "$log")
  local left
  left=$(leftovers "$(dirname "$output")")
  [[ $status == 0 ]] || { echo "## $name failed:"; grep -v '^\s' "$log" | head -5; } >&2

  # The same, interrupted at half its wall time.
  rm -rf "$output" "$WORK/tmp" && mkdir -p "$WORK/tmp"
  "$@" >/dev/null 2>&1 &
  local pid=$! sig_status=0
  sleep "$(echo "$wall / 2" | bc -l)"
  kill -INT "$pid" 2>/dev/null || true
  wait "$pid" || sig_status=$?
  local produced=no
  [[ -e $output ]] && produced=yes
  printf '%s\t%s\t%s\t%s\t%.1f\t%.2f\t%s\t%s\t%s\t%s\n' "$name" "$status" "$wall" "$cpu" "$(echo "$rss / 1048576" | bc -l)" \
    "$(echo "$rss / $budget_bytes" | bc -l)" "$left" "$sig_status" "$produced" \
    "$(leftovers "$(dirname "$output")")"
}

O=$WORK/out
mkdir -p "$O"
common=(--max-ram "$BUDGET" --tmp-dir "$WORK/tmp" -q)
mode resample-statue "$O/r.ply" "$M" resample "$WORK/statue.ply" -o "$O/r.ply" --resolution 800 "${common[@]}"
mode resample-dirty "$O/d.ply" "$M" resample "$WORK/dirty.stl" -o "$O/d.ply" --resolution 800 "${common[@]}"
mode lods "$O/l.ply" "$M" resample "$WORK/statue.ply" -o "$O/l.ply" --resolution 800 --lods 3 "${common[@]}"
mode target-faces "$O/t.ply" "$M" resample "$WORK/statue.ply" -o "$O/t.ply" --target-faces 100000 "${common[@]}"
mode boolean "$O/b.ply" "$M" boolean difference "$WORK/statue.ply" "$WORK/dirty.stl" -o "$O/b.ply" \
  --resolution 600 "${common[@]}"
# csg keeps its intercepts in RAM (docs/csg.md): no --tmp-dir.
mode csg "$O/c.ply" "$M" csg "$WORK/scene.json" -o "$O/c.ply" --resolution 600 --max-ram "$BUDGET" -q
mode batch "$O/batch" "$M" batch "$WORK/archive" -o "$O/batch" --resolution 600 "${common[@]}"
if [[ -x $WORK/mimesh-mpi ]] && command -v mpirun >/dev/null; then
  # Peak RSS here is the largest rank's (getrusage of the children).
  mode mpi-2-ranks "$O/m.ply" mpirun --oversubscribe --allow-run-as-root -np 2 "$WORK/mimesh-mpi" resample "$WORK/statue.ply" \
    -o "$O/m.ply" --resolution 800 "${common[@]}"
fi
