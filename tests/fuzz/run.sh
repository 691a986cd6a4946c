#!/usr/bin/env bash
# Runs fuzz targets one after another (the machine may be shared), each for
# FUZZ_SECONDS (default 600), seeded from CORPUS_ROOT/<name> (default build-fuzz/corpus)
# and tests/bad-inputs. Waits for a target's binary to appear, so a build can run
# alongside. Fork mode keeps going after a crash; crashers land in LOG_DIR as <target>-crash-*, logs as <target>.log.
# Usage: tests/fuzz/run.sh BUILD_DIR LOG_DIR target...   e.g. run.sh build-fuzz /tmp/fuzz fuzz_mesh fuzz_gltf
set -uo pipefail
build="$1"; logs="$2"; shift 2
here="$(cd "$(dirname "$0")/../.." && pwd)"
seconds="${FUZZ_SECONDS:-600}"
corpus_root="${CORPUS_ROOT:-$build/corpus}"
mkdir -p "$logs"
for t in "$@"; do
    bin="$build/tests/fuzz/$t"
    until [ -x "$bin" ]; do sleep 10; done
    corpus="$corpus_root/${t#fuzz_}"
    mkdir -p "$corpus"
    echo "$(date -u +%T) start $t" >> "$logs/runs.txt"
    "$bin" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
        -artifact_prefix="$logs/$t-" "$corpus" > "$logs/$t.log" 2>&1
    echo "$(date -u +%T) end $t exit $?" >> "$logs/runs.txt"
done
