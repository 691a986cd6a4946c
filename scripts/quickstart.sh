#!/usr/bin/env bash
# Quick start: install what is missing, build autorig, rig the bundled example character.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target autorig_cli
./build/autorig rig data/characters/cesiumman.obj -o cesiumman.rigged.glb
echo "wrote cesiumman.rigged.glb"
