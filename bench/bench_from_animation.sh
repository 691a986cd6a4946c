#!/usr/bin/env bash
# Skinning-decomposition benchmark: one process per case (so peak memory is per case),
# one JSON line each (bench/bench_from_animation.cpp says what the cases are).
# Usage: bench/bench_from_animation.sh [path/to/bench_from_animation] [quick|full]
#   quick (default): tube, CesiumMan raw/welded, CesiumMan x16 subdivided, 5k x 60/180
#   full: also the 40k and 100k x 60/180 frame grid (needs ~2 GB and several minutes)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
exe="${1:-$here/build/bench_from_animation}"
mode="${2:-quick}"
run() { "$exe" "$@"; }
run tube
run cesium raw
run cesium
run cesium41k
run grid 5000 60
run grid 5000 180
if [ "$mode" = full ]; then
    run grid 40000 60
    run grid 40000 180
    run grid 100000 60
    run grid 100000 180
fi
