#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the test suite: unit and validation tiers.
# The long tier is opt-in: POREFLOW_LONG=1 deploy/test.sh (or ctest -L long in build/).
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
cd build
if [ "${POREFLOW_LONG:-0}" = "1" ]; then
  ctest --output-on-failure -j"$jobs"
else
  ctest --output-on-failure -j"$jobs" -LE long
fi
