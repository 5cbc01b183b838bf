#!/usr/bin/env bash
# One command: install, build, and run the unit and verification tests (not the long
# validations: `ctest --test-dir build -L long` runs those).
set -euo pipefail
cd "$(dirname "$0")/.."
# python3-vtk9: VTK's own reader and glyph filters check the output files (tests/unit/io_vtk.cpp;
# those three tests skip without it).
SOYDEM_TEST_PACKAGES="python3-vtk9" bash scripts/setup.sh
BUILD_DIR=${SOYDEM_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" -LE long --output-on-failure -j "${SOYDEM_JOBS:-$(nproc)}" --timeout 900
