#!/usr/bin/env bash
# Times `poreflow clogstats` with its default options (1,000 bootstrap resamples, 200
# goodness-of-fit sets: 1,203 tail fits) on synthetic exit sequences of N clogs: avalanches of 5
# to 40 exits at exponential gaps of mean 1 ms, clogs of Pareto lifetimes (alpha 1.5, from
# 50 ms). The same seed gives the same sequences on every machine.
#
# Usage: tests/bench/clogstats_bench.sh [N ...]   (default: 2000 10000 100000)
# Environment: POREFLOW (the binary; else build/orchestrator/poreflow).
# Output: one line per N: clogs, wall seconds, alpha, x_min_s, n_tail.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
poreflow="${POREFLOW:-$root/build/orchestrator/poreflow}"
[ -x "$poreflow" ] || { echo "clogstats_bench: no poreflow at $poreflow (build first)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
[ $# -gt 0 ] || set -- 2000 10000 100000
for n in "$@"; do
  python3 - "$n" "$work/exits.json" <<'PY'
import json, random, sys
n, path = int(sys.argv[1]), sys.argv[2]
rng, t, times = random.Random(42), 0.0, []
for _ in range(n):
    for _ in range(rng.randint(5, 40)):
        t += rng.expovariate(1000.0)
        times.append(round(t, 9))
    t += 0.05 * (1 - rng.random()) ** (-1 / 1.5)
times.append(round(t, 9))
json.dump({"exit_times": times}, open(path, "w"))
PY
  start=$(date +%s.%N)
  "$poreflow" clogstats "$work/exits.json" --json > "$work/out.json"
  end=$(date +%s.%N)
  python3 - "$work/out.json" "$(echo "$end - $start" | bc)" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"clogs {d['n_clogs']:>7}  wall {float(sys.argv[2]):6.2f} s  alpha {d['alpha']:.4f}  "
      f"x_min_s {d['x_min_s']:.4f}  n_tail {d['n_tail']}")
PY
done
