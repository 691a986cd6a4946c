#!/usr/bin/env bash
# Whole `autorig rig` wall time and peak memory (issue 6): the Pinocchio demo meshes and
# CesiumMan subdivided to 10k, 100k and 200k triangles (bench/make_subdivided.cpp).
# Each mesh is rigged RUNS times (default 5) in its own process; the table gives the
# median wall time, the fastest and slowest run, and the median peak resident memory.
# Usage: bench/bench_rig.sh [BUILD_DIR] [RUNS] [THREADS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
runs="${2:-5}"
threads="${3:-0}"
cli="$build/autorig"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$build/make_subdivided" "$tmp" 10000 100000 200000 >/dev/null

meshes=("$here"/../shared/data/pinocchio/meshes/*.obj "$tmp"/cesiumman_10000.obj "$tmp"/cesiumman_100000.obj
        "$tmp"/cesiumman_200000.obj)
printf '%-26s %9s %9s %9s %9s %9s %8s\n' mesh vertices triangles median_s min_s max_s peak_MB
for mesh in "${meshes[@]}"; do
    walls=() mems=()
    for ((i = 0; i < runs; i++)); do
        /usr/bin/time -f '%e %M' -o "$tmp/time" "$cli" rig "$mesh" -o "$tmp/out.glb" -j "$threads" --json >"$tmp/report.json"
        read -r wall kb <"$tmp/time"
        walls+=("$wall") mems+=("$kb")
    done
    counts=$(python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['counts']; print(c['vertices'], c['triangles'])" "$tmp/report.json")
    python3 - "$(basename "$mesh")" "$counts" "${walls[*]}" "${mems[*]}" <<'PY'
import statistics, sys
name, counts, walls, mems = sys.argv[1], sys.argv[2].split(), [float(x) for x in sys.argv[3].split()], [int(x) for x in sys.argv[4].split()]
print(f"{name:26s} {counts[0]:>9s} {counts[1]:>9s} {statistics.median(walls):9.3f} {min(walls):9.3f} {max(walls):9.3f} {statistics.median(mems)/1024:8.1f}")
PY
done
