#!/usr/bin/env bash
# The main job: installs what is missing, builds, starts poreflowd on ./data (embedded SQLite,
# nothing else to run) and submits the demo sweep (deploy/demo-sweep.json: D/dp 2, 3, 4, 5 x
# mu_s 0.2, 0.5 through a 6 x 3 x 3 mm frame under a 2 mm bed, up to 0.15 s of flow each; about
# 4 minutes on two cores). Reduced-size points are not quantitatively the paper's system. It prints the
# sweep's progress until it is done; the daemon keeps serving until Ctrl-C (which checkpoints
# what runs and stops it cleanly). Usage: deploy/run-demo.sh [PORT]
set -euo pipefail
cd "$(dirname "$0")/.."
port=${1:-8080}
deploy/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc 2>/dev/null || echo 2)" --target poreflow poreflowd

build/orchestrator/poreflowd --listen "127.0.0.1:$port" --data data &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon' INT TERM
url="http://127.0.0.1:$port/api/v1"
for _ in $(seq 100); do curl -sf "$url/healthz" >/dev/null && break; sleep 0.2; done
answer=$(curl -sf -X POST "$url/sweeps" -H 'Content-Type: application/json' --data @deploy/demo-sweep.json)
sweep=$(sed -E 's/.*"sweep_id":([0-9]+).*/\1/' <<<"$answer")
echo "demo: sweep $sweep submitted; watch it at http://127.0.0.1:$port/#/sweeps/$sweep"
echo "  (its phase diagram: http://127.0.0.1:$port/#/diagram?sweep=$sweep), or try:"
echo "  curl $url/sweeps/$sweep"
echo "  curl '$url/jobs?sweep=$sweep'"
echo "  curl $url/jobs/1/result"
while :; do
  status=$(curl -sf "$url/sweeps/$sweep") || break
  counts=$(sed -E 's/.*"counts":(\{[^}]*\}).*/\1/' <<<"$status")
  echo "demo: $counts"
  grep -q "\"finished\":$(sed -E 's/.*"jobs":([0-9]+).*/\1/' <<<"$status")," <<<"$status" && break
  sleep 10
done
echo "demo: done; poreflowd keeps serving http://127.0.0.1:$port/ (Ctrl-C stops it)"
wait $daemon
