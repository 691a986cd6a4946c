#!/usr/bin/env bash
# Installs what autorig needs on Debian 12 / Ubuntu, as root or with sudo; only what is
# missing, so it is safe to run again.
#   install-deps.sh build   what building and rigging need (scripts/quickstart.sh)
#   install-deps.sh test    that and what the test suite needs (scripts/test.sh)
#   install-deps.sh --list build|test   print the set, one package a line, install nothing
set -euo pipefail
list=0
if [ "${1:-}" = "--list" ]; then
  list=1
  shift
fi
set_name="${1:-}"
case "$set_name" in
  build | test) ;;
  *)
    echo "install-deps: usage: install-deps.sh [--list] build|test" >&2
    exit 1
    ;;
esac
packages=(build-essential cmake pkg-config libeigen3-dev libopenmesh-dev libtinygltf-dev nlohmann-json3-dev
          libcli11-dev libstb-dev libassimp-dev)
if [ "$set_name" = test ]; then
  # Catch2 builds the test programs (AUTORIG_BUILD_TESTS, which scripts/quickstart.sh turns off).
  packages+=(catch2)
  # clang-format 14 (Debian 12's) checks the code's layout in the test suite (ctest format:check).
  packages+=(clang-format)
  # Debian's Assimp test models (FBX, COLLADA, X, B3D, MD5, MDL...) are read by tests/io/test_assimp_import.cpp.
  packages+=(assimp-testmodels)
  # Headless Chromium loads the batch report page in the tests (tests/tools/test_report_page.cpp).
  # With --list the set is printed whole, whatever this machine already has.
  { [ $list -eq 0 ] && command -v chromium >/dev/null 2>&1; } || packages+=(chromium)
  # Node.js runs the Khronos glTF validator and the three.js checks in the test suite.
  { [ $list -eq 0 ] && command -v node >/dev/null 2>&1; } || packages+=(nodejs)
  { [ $list -eq 0 ] && command -v npm >/dev/null 2>&1; } || packages+=(npm)
fi
if [ $list -eq 1 ]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi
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
