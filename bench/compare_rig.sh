#!/usr/bin/env bash
# Rig wall time of two builds side by side (a change against its base): each mesh is rigged
# RUNS times (default 7) by each build, alternating, so that the machine's noise falls on
# both alike. Prints the medians and their ratio B / A per mesh. Meshes: the Pinocchio demo
# meshes and CesiumMan subdivided to 100k triangles (bench/make_subdivided.cpp).
# Usage: bench/compare_rig.sh BUILD_A BUILD_B [RUNS] [MESH...]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
a="$1/autorig" b="$2/autorig" build_b="$2" runs="${3:-7}"
shift 3 2>/dev/null || shift $#
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [ $# -gt 0 ]; then meshes=("$@"); else
    "$build_b/make_subdivided" "$tmp" 100000 >/dev/null
    meshes=("$here"/../shared/data/pinocchio/meshes/*.obj "$tmp"/cesiumman_100000.obj)
fi
printf '%-24s %10s %10s %7s\n' mesh A_median_s B_median_s B/A
for mesh in "${meshes[@]}"; do
    ta=() tb=()
    for ((i = 0; i < runs; i++)); do
        for which in a b; do
            cli="${!which}"
            s=$(date +%s%N)
            "$cli" rig "$mesh" -o "$tmp/out.glb" -q
            e=$(date +%s%N)
            if [ $which = a ]; then ta+=($((e - s))); else tb+=($((e - s))); fi
        done
    done
    python3 - "$(basename "$mesh")" "${ta[*]}" "${tb[*]}" <<'PY'
import statistics, sys
name, a, b = sys.argv[1], [int(x) / 1e9 for x in sys.argv[2].split()], [int(x) / 1e9 for x in sys.argv[3].split()]
ma, mb = statistics.median(a), statistics.median(b)
print(f"{name:24s} {ma:10.3f} {mb:10.3f} {mb / ma:7.3f}")
PY
done
