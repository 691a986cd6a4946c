#!/usr/bin/env bash
# Installs what autorig needs to build and test on Debian 12 / Ubuntu, as root or with sudo.
# Installs only what is missing; safe to run again.
set -euo pipefail
packages=(build-essential cmake pkg-config libeigen3-dev libopenmesh-dev libtinygltf-dev nlohmann-json3-dev
          libcli11-dev catch2 libstb-dev libassimp-dev)
# clang-format 14 (Debian 12's) checks the code's layout in the test suite (ctest format:check).
packages+=(clang-format)
# Debian's Assimp test models (FBX, COLLADA, X, B3D, MD5, MDL...) are read by tests/io/test_assimp_import.cpp.
packages+=(assimp-testmodels)
# Headless Chromium loads the batch report page in the tests (tests/tools/test_report_page.cpp).
command -v chromium >/dev/null 2>&1 || packages+=(chromium)
# Node.js runs the Khronos glTF validator and the three.js checks in the test suite.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install-deps: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}" >&2
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
