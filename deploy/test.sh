#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the test suite: the unit and validation
# tiers with the page's tests in headless Chromium (tests/web); then the unit tier again under
# AddressSanitizer + UBSan and under ThreadSanitizer (CMakePresets.json: asan, tsan; each its own
# build directory). The long tier is opt-in:
# POREFLOW_LONG=1 deploy/test.sh (or ctest -L long in build/). POREFLOW_SANITIZERS=0 skips the
# sanitizer builds (a quicker local run; CI runs them).
set -euo pipefail
cd "$(dirname "$0")/.."
phase() { echo "test.sh: $1 at ${SECONDS} s"; }  # where a run's time goes, for CI's logs
deploy/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
phase "release built"
# The page's tests drive Debian's chromium with playwright-core, pinned by tests/web/package-lock.json.
command -v npm >/dev/null || { echo "test.sh: npm is missing (it comes with Node.js 20)" >&2; exit 1; }
(cd tests/web && npm ci --no-audit --no-fund --loglevel=error)
if [ "${POREFLOW_LONG:-0}" = "1" ]; then
  (cd build && ctest --output-on-failure -j"$jobs")
else
  (cd build && ctest --output-on-failure -j"$jobs" -LE long)
fi
phase "release tested"
if [ "${POREFLOW_SANITIZERS:-1}" = "1" ]; then
  for preset in asan tsan; do
    cmake --preset "$preset"
    cmake --build --preset "$preset" -j"$jobs"
    phase "$preset built"
    ctest --preset "$preset" -j"$jobs"
    phase "$preset tested"
  done
fi
