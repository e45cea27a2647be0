#!/usr/bin/env bash
# The API's speed with 10^4 jobs in the database while a worker simulates: wrk (Debian's) on
# GET /api/v1/jobs/{random id} and GET /api/v1/phase-diagram (a 25 x 20 plane of the 25 x 20 x
# 5 x 4 grid), requests/s and latency percentiles. Usage: tests/bench/api_bench.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build}
daemon="$build/orchestrator/poreflowd"
command -v wrk >/dev/null || { echo "api_bench: needs wrk (apt-get install wrk)" >&2; exit 2; }
data=$(mktemp -d)
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null; rm -rf "$data"' EXIT
"$daemon" --listen 127.0.0.1:0 --data "$data" --workers 1 2>"$data/log" &
pid=$!
for _ in $(seq 100); do [ -s "$data/poreflowd.url" ] && break; sleep 0.1; done
url=$(cat "$data/poreflowd.url")
python3 - "$url" <<'PY'
import json, sys, urllib.request
d = [round(2.0 + 0.1 * k, 3) for k in range(25)]
mu = [round(0.1 + 0.025 * k, 3) for k in range(20)]
sweep = {"name": "bench", "base": {"Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.05, "arrest_s": 0.02}},
         "grid": {"D_over_dp": d, "mu_s": mu, "e": [0.2, 0.4, 0.6, 0.8, 0.9], "Lx_mm": [6, 8, 10, 12]}}
req = urllib.request.Request(sys.argv[1] + "api/v1/sweeps", json.dumps(sweep).encode(), {"Content-Type": "application/json"})
print("submitted", len(json.load(urllib.request.urlopen(req))["job_ids"]), "jobs")
PY
cat > "$data/random_job.lua" <<'LUA'
request = function() return wrk.format(nil, "/api/v1/jobs/" .. math.random(1, 10000)) end
LUA
sleep 2  # the worker is simulating
echo "== GET /api/v1/jobs/{id}"
wrk -t1 -c8 -d10s --latency -s "$data/random_job.lua" "$url" | grep -E 'Requests/sec|50%|90%|99%|Non-2xx|errors'
echo "== GET /api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.6&Lx_mm=6 (500 cells)"
wrk -t1 -c8 -d10s --latency "${url}api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.6&Lx_mm=6" | grep -E 'Requests/sec|50%|90%|99%|Non-2xx|errors'
curl -s "${url}api/v1/healthz"; echo
