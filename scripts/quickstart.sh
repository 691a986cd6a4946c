#!/usr/bin/env bash
# Quick start: install what building and rigging need (not the test tools: scripts/test.sh),
# build autorig, rig the project's own example character.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh build
# No test suite here: it needs Catch2, which only the test set installs.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DAUTORIG_BUILD_TESTS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target autorig_cli
build/autorig example -o humanoid.obj && build/autorig rig humanoid.obj -o humanoid.rigged.glb
echo "wrote humanoid.rigged.glb"
