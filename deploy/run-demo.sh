#!/usr/bin/env bash
# The main job until the daemon exists: installs what is missing, builds, and runs one small job
# of the paper's experiment (deploy/demo-job.json: D/dp = 3.5 through a 6 x 3 x 3 mm frame under
# a 2 mm bed, ~2,300 spheres, filled, settled, released, 0.1 s of flow; about a minute), writing
# demo-out/result.json (clog statistics, flow rate, Fr_m, ...), demo-out/series.json and a
# checkpoint. `poreflow run ... --resume` continues a stopped run.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc 2>/dev/null || echo 2)" --target poreflow

build/orchestrator/poreflow run deploy/demo-job.json --out demo-out
echo "demo: result in demo-out/result.json, series in demo-out/series.json"
