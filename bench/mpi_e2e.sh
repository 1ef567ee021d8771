#!/usr/bin/env bash
# One mesh across MPI ranks, for docs/distributed.md: a generated scan-like STL (tools/meshgen)
# resampled at about CELLS cells under --max-ram BUDGET by `mpirun -np R` for each R in RANKS,
# after the single-process run of the same binary; every ranked output is compared byte for
# byte with the single one, and the per-rank figures of the JSON report are printed.
#
#   bench/mpi_e2e.sh [BUILD_DIR] [WORK_DIR]       (defaults: build, a fresh mktemp dir)
#   FACES=90000000 CELLS=10000000 BUDGET=256M RANKS="1 2 4" bench/mpi_e2e.sh build /tmp/mpi90
#
# The input (4.5 GB for 90M faces) is made in WORK_DIR unless WORK_DIR/blob.stl exists; WORK_DIR
# is kept. Needs mpirun (Open MPI) and python3.
set -euo pipefail

BUILD=${1:-build}
WORK=${2:-$(mktemp -d "${TMPDIR:-/tmp}/mimesh-mpi.XXXXXX")}
FACES=${FACES:-90000000}
CELLS=${CELLS:-10000000}
BUDGET=${BUDGET:-256M}
RANKS=${RANKS:-"1 2 4"}
mkdir -p "$WORK"
cp "$BUILD/tools/meshgen/meshgen" "$BUILD/tools/mimesh/mimesh" "$BUILD/tools/mimesh/mimesh-mpi" "$WORK/"
IN=$WORK/blob.stl
[[ -e $IN ]] || "$WORK/meshgen" -n "$FACES" --stl "$IN"
root=()
[[ $(id -u) -ne 0 ]] || root=(--allow-run-as-root)

echo "# date $(date -u +%F\ %T) UTC, $(nproc) cores, $(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)," \
     "load $(cut -d' ' -f1-3 /proc/loadavg), input $(( $(stat -c %s "$IN") / 1000000 )) MB, --cells $CELLS --max-ram $BUDGET"

# timed LABEL CMD...: wall and CPU seconds of the whole command (all ranks) on one line.
timed() {
  local label=$1
  shift
  /usr/bin/time -f "$label wall_s %e cpu_s %U+%S max_rss_kb %M" -o "$WORK/time.txt" "$@"
  cat "$WORK/time.txt"
}

timed single "$WORK/mimesh" resample "$IN" -o "$WORK/single.ply" --cells "$CELLS" --max-ram "$BUDGET" \
  --tmp-dir "$WORK" --json "$WORK/single.json" -q
for r in $RANKS; do
  timed "ranks=$r" mpirun "${root[@]}" --oversubscribe -np "$r" "$WORK/mimesh-mpi" resample "$IN" -o "$WORK/ranked.ply" \
    --cells "$CELLS" --max-ram "$BUDGET" --tmp-dir "$WORK" --json "$WORK/ranks-$r.json" -q
  if cmp -s "$WORK/single.ply" "$WORK/ranked.ply"; then echo "ranks=$r same bytes as single"; else echo "ranks=$r DIFFERENT"; fi
  python3 - "$WORK/ranks-$r.json" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"  slabs {j['grid'].get('slabs')}, intercepts found {j['intercepts']['found']}, output {j['output_triangles']} triangles")
print("  rank faces slabs records_sent record_MB slab_MB spilled peak_rss_MiB discretize_s exchange_s seal_send_s")
for r in j["ranks"]:
    s = r["seconds"]
    print(f"  {r['rank']} {r['faces']} {r['slabs'][0]}-{r['slabs'][1]} {r['records_sent']} "
          f"{r['record_bytes_sent'] / 1e6:.1f} {r['slab_bytes_sent'] / 1e6:.1f} {r['records_spilled']} "
          f"{r['peak_rss_bytes'] / 2**20:.1f} {s['discretize']:.2f} {s['exchange']:.2f} {s['seal_send']:.2f}")
EOF
done
