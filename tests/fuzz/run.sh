#!/usr/bin/env bash
# Fuzzes each parser for SECONDS (default 60) with libFuzzer, growing the corpus in
# tests/fuzz/corpus/<target>; a crash leaves its input as crash-* here and fails the run.
# Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS]   (BUILD_DIR configured with clang++-14 and
# -DPOREFLOW_FUZZ=ON; see tests/fuzz/CMakeLists.txt)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [SECONDS]}
seconds=${2:-60}
here=$(cd "$(dirname "$0")" && pwd)
cmake --build "$build" -j"$(nproc)" --target fuzz_job_spec fuzz_sweep
for target in job_spec sweep; do
  "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
    -dict="$here/json.dict" "$here/corpus/$target"
done
