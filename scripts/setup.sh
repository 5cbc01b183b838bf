#!/usr/bin/env bash
# Installs what soydem needs on Debian 12 (apt-get, when run as root or with sudo) and
# builds it into build/. Stops with a message naming what is missing otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(build-essential cmake ninja-build pkg-config libeigen3-dev libyaml-cpp-dev libcli11-dev
          libfmt-dev libopencv-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev python3)
# Packages only the tests use (scripts/test.sh names them), installed the same way.
read -r -a EXTRA <<< "${SOYDEM_TEST_PACKAGES:-}"
PACKAGES+=("${EXTRA[@]}")

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "soydem setup: these Debian packages are missing and apt-get is not available: ${missing[*]}" >&2
    exit 1
  fi
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
      echo "soydem setup: please install (as root): apt-get install ${missing[*]}" >&2
      exit 1
    fi
  fi
  echo "soydem setup: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

BUILD_DIR=${SOYDEM_BUILD_DIR:-build}
JOBS=${SOYDEM_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release ${SOYDEM_CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "$JOBS"
