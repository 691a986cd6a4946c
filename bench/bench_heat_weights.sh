#!/usr/bin/env bash
# Heat-weight time and peak memory for the 18 weighted joints of the human template on
# CesiumMan refined to 5k, 20k, 80k and 200k vertices. Prints a Markdown table.
# Usage: bench/bench_heat_weights.sh [BUILD_DIR] [THREADS]   (default build, 0 = all cores)
# Times are medians of several runs in one process; memory is the process's peak RSS
# (mesh, refinement and all runs included), so it bounds the stage's own peak from above.
set -euo pipefail
build=${1:-build}
threads=${2:-0}
exe="$build/bench_heat_weights"
if [[ ! -x "$exe" ]]; then
    echo "missing $exe: build the target bench_heat_weights first" >&2
    exit 1
fi
echo "| vertices | faces | joints | threads | median s | CPU s | visibility s | assembly s | factorization s | solves s | peak RSS MB |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for spec in 5000:7 20000:5 80000:5 200000:3; do
    n=${spec%%:*}
    runs=${spec##*:}
    line=$("$exe" --vertices "$n" --runs "$runs" --threads "$threads")
    python3 - "$line" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
print(f"| {r['vertices']} | {r['faces']} | {r['bones']} | {r['threads']} | {r['seconds']:.3f} | {r['cpu_seconds']:.3f} | {r['visibility']:.3f} | "
      f"{r['assembly']:.3f} | {r['factorization']:.3f} | {r['solves']:.3f} | {r['peak_rss_mb']:.0f} |")
PY
done
