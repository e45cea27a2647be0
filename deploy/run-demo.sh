#!/usr/bin/env bash
# The main job until the daemon exists: installs what is missing, builds, and runs the engine's
# demo scene (deploy/demo-scene.json: 2,000 spheres of dp = 0.3 mm poured into a 3 x 3 mm box,
# walls in x, periodic in y, floor), writing a trajectory CSV and VTK frames under demo-out/.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc 2>/dev/null || echo 2)" --target poreflow
mkdir -p demo-out
build/orchestrator/poreflow sim deploy/demo-scene.json --out demo-out/trajectory.csv
echo "demo: trajectory in demo-out/trajectory.csv, VTK frames in demo-out/ (open in ParaView)"
