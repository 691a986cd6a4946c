#!/usr/bin/env bash
# Quick start: install what is missing, build autorig, rig the project's own example character.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target autorig_cli
build/autorig example -o humanoid.obj && build/autorig rig humanoid.obj -o humanoid.rigged.glb
echo "wrote humanoid.rigged.glb"
