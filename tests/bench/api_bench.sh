#!/usr/bin/env bash
# The API's speed with 10^4 jobs in the database while every core simulates: wrk (Debian's) on
# GET /api/v1/jobs/{random id} and GET /api/v1/phase-diagram (a 25 x 20 plane of the 25 x 20 x
# 5 x 4 grid), requests/s and latency percentiles, ROUNDS times each, interleaved. The jobs are
# small, so they finish during the runs and the diagram's kept answer is rebuilt; each run says
# how many finished in it. Usage: [WORKERS=N] [WORKER_NICE=10] [ROUNDS=3] tests/bench/api_bench.sh
# [BUILD_DIR] (WORKERS defaults to the CPUs; the workers run at WORKER_NICE, the HTTP threads at 0).
set -euo pipefail
build=${1:-build}
workers=${WORKERS:-$(nproc)}
rounds=${ROUNDS:-3}
daemon="$build/orchestrator/poreflowd"
command -v wrk >/dev/null || { echo "api_bench: needs wrk (apt-get install wrk)" >&2; exit 2; }
data=$(mktemp -d)
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null; rm -rf "$data"' EXIT
"$daemon" --listen 127.0.0.1:0 --data "$data" --workers "$workers" --worker-nice "${WORKER_NICE:-10}" 2>"$data/log" &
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
done_jobs() { curl -s "${url}api/v1/healthz" | python3 -c 'import json,sys; print(json.load(sys.stdin)["jobs"]["done"])'; }
running() { curl -s "${url}api/v1/healthz" | python3 -c 'import json,sys; print(json.load(sys.stdin)["jobs"]["running"])'; }
# Every worker simulating, and a first job done, before measuring.
for _ in $(seq 600); do [ "$(running)" -ge "$workers" ] && [ "$(done_jobs)" -ge 1 ] && break; sleep 0.2; done
echo "$workers worker(s) at nice ${WORKER_NICE:-10} on $(nproc) CPUs, $(running) running, $(done_jobs) done"
measure() {  # NAME PATH [LUA]
  local before after
  before=$(done_jobs)
  echo "== $1 (round $r)"
  wrk -t1 -c8 -d10s --latency ${3:+-s "$3"} "$url${2#/}" | grep -E 'Requests/sec|50%|90%|99%|Non-2xx|errors'
  after=$(done_jobs)
  echo "   jobs finished meanwhile: $((after - before)); load $(cut -d' ' -f1 /proc/loadavg)"
}
for r in $(seq "$rounds"); do
  measure "GET /api/v1/jobs/{id}" "/api/v1/jobs/1" "$data/random_job.lua"
  measure "GET /api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.6&Lx_mm=6 (500 cells)" \
    "/api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.6&Lx_mm=6"
done
curl -s "${url}api/v1/healthz"; echo
