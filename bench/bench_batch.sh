#!/usr/bin/env bash
# Batch throughput: files per second at -j1 and -j2 over a folder of >= 20 meshes, and peak memory.
# Usage: bench/bench_batch.sh [BUILD_DIR] [RUNS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
runs="${2:-3}"
cli="$build/autorig"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/in"
# 24 meshes: copies of the shared humans and Pinocchio's demo meshes (each copy is rigged from scratch).
i=0
for k in 1 2 3; do
  for f in "$here"/../shared/data/characters/cesiumman.obj "$here"/../shared/data/characters/riggedfigure.obj \
           "$here"/../shared/data/pinocchio/meshes/{human_male,human_female,anime_male,anime_female,cheb}.obj \
           "$here"/../shared/data/characters/brainstem.obj; do
    cp "$f" "$work/in/$(printf %02d $i)_$(basename "$f")"; i=$((i + 1))
  done
done
n=$(ls "$work/in" | wc -l)
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
# -j1 and -j2 alternate within each repetition, so both see the same machine state;
# the speed-up is the median of the per-repetition ratios.
w1=(); w2=(); m1=(); m2=(); ratio=()
run() {
  rm -rf "$work/out"
  /usr/bin/time -f "%e %M" -o "$work/time" "$cli" batch "$work/in" -o "$work/out" -j"$1" -q --force >/dev/null 2>&1 || true
  cat "$work/time"
}
for r in $(seq "$runs"); do
  read -r t1 k1 < <(run 1)
  read -r t2 k2 < <(run 2)
  w1+=("$t1"); w2+=("$t2"); m1+=("$k1"); m2+=("$k2")
  ratio+=("$(echo "$t1 / $t2" | bc -l)")
done
med1=$(printf '%s\n' "${w1[@]}" | median); med2=$(printf '%s\n' "${w2[@]}" | median)
mm1=$(printf '%s\n' "${m1[@]}" | median); mm2=$(printf '%s\n' "${m2[@]}" | median)
printf '%-6s %6s %10s %10s %10s\n' jobs files "wall s" "files/s" "peak MB"
printf '%-6s %6d %10.2f %10.2f %10d\n' -j1 "$n" "$med1" "$(echo "$n / $med1" | bc -l)" $((mm1 / 1024))
printf '%-6s %6d %10.2f %10.2f %10d\n' -j2 "$n" "$med2" "$(echo "$n / $med2" | bc -l)" $((mm2 / 1024))
printf 'speed-up -j2 vs -j1: %.2f (median of %d paired runs)\n' "$(printf '%s\n' "${ratio[@]}" | median)" "$runs"
