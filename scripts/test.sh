#!/usr/bin/env bash
# Install what is missing for building and testing (Chromium, Node.js, npm, Catch2, clang-format,
# assimp-testmodels too), build everything and run the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh test
# The suite on, also in a build folder the Quick start configured without it.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DAUTORIG_BUILD_TESTS=ON >/dev/null
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
