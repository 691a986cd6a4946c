#!/usr/bin/env bash
# Preview speed (issue: 512x512 of a 100k-triangle character in <= 0.3 s).
# Usage: bench/bench_preview.sh [BUILD_DIR] [RUNS]
set -euo pipefail
build=${1:-build}
runs=${2:-7}
cmake --build "$build" --target bench_preview -j1 >/dev/null
"$build/bench_preview" "$runs"
