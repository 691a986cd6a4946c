#!/usr/bin/env bash
# Leave-one-out of `autorig learn` over ../shared/data/characters (docs/learning.md): learn the
# penalty weights on three characters, embed the fourth, against the built-in weights.
# Usage: bench/learn_loo.sh [BUILD_DIR] [SEED] [RESTARTS] [ROUNDS] [worst|best]
set -euo pipefail
build=${1:-build}
cmake --build "$build" --target bench_learn_loo -j1 >/dev/null
"$build/bench_learn_loo" "${2:-1}" "${3:-32}" "${4:-6}" "${5:-best}"
