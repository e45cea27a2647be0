#!/usr/bin/env bash
# Compares poreflow's DEM throughput with LIGGGHTS 3.8 on the benchmark cases.
#
# Usage: tests/bench/compare_liggghts.sh [--case bed|pour|orifice|frame|all] [--steps S]
#                                        [--threads T] [--workdir DIR]
#
#   --case     which case to run (default: all = bed, pour, orifice, frame)
#   --steps    timed steps per case (default: the case's own default, bed 2000, pour 5000)
#   --threads  poreflow threads (default 1); LIGGGHTS always runs as 1 process
#   --workdir  where data files and logs go (default: a fresh temporary folder, kept)
#
# For each case, poreflow runs `poreflow bench --case C --threads T --steps S --json
# --write-liggghts-data DIR/C.data` (and, for orifice and frame, --write-liggghts-mesh
# DIR/C.stl: the plate or the frame as triangles), then LIGGGHTS runs tests/bench/liggghts/C.in
# on that same starting state for the same number of steps.  Throughput is particle-steps per second:
# poreflow's own particle_steps_per_second, and M*N/X from LIGGGHTS's
# "Loop time of X on 1 procs for N steps with M atoms".
#
# Environment: POREFLOW (poreflow binary; else build/orchestrator/poreflow, else poreflow on
# PATH), LIGGGHTS (liggghts binary; else liggghts on PATH, installed via
# deploy/install-deps.sh --with-liggghts when missing).
#
# Output: a table, then one JSON line per case (lines starting with '{') with the keys case,
# particles, steps, threads, poreflow_particle_steps_per_second,
# liggghts_particle_steps_per_second, ratio (poreflow/LIGGGHTS), poreflow_wall_s,
# liggghts_loop_s.  Exits non-zero if either code fails.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
decks="$here/liggghts"

die() { echo "compare_liggghts: $*" >&2; exit 1; }

case_sel=all
steps=""
threads=1
workdir=""
while [ $# -gt 0 ]; do
  case "$1" in
    --case)    [ $# -ge 2 ] || die "--case needs a value"; case_sel="$2"; shift 2 ;;
    --case=*)  case_sel="${1#*=}"; shift ;;
    --steps)   [ $# -ge 2 ] || die "--steps needs a value"; steps="$2"; shift 2 ;;
    --steps=*) steps="${1#*=}"; shift ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a value"; threads="$2"; shift 2 ;;
    --threads=*) threads="${1#*=}"; shift ;;
    --workdir) [ $# -ge 2 ] || die "--workdir needs a value"; workdir="$2"; shift 2 ;;
    --workdir=*) workdir="${1#*=}"; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare_liggghts: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done

case "$case_sel" in
  bed|pour|orifice|frame) cases=("$case_sel") ;;
  all)      cases=(bed pour orifice frame) ;;
  *) echo "compare_liggghts: --case must be bed, pour, orifice, frame or all (got '$case_sel')" >&2; exit 2 ;;
esac
if [ -n "$steps" ] && ! [[ "$steps" =~ ^[1-9][0-9]*$ ]]; then
  echo "compare_liggghts: --steps must be a positive integer (got '$steps')" >&2; exit 2
fi
if ! [[ "$threads" =~ ^[1-9][0-9]*$ ]]; then
  echo "compare_liggghts: --threads must be a positive integer (got '$threads')" >&2; exit 2
fi
command -v python3 >/dev/null 2>&1 || die "python3 is required"

# --- 1. LIGGGHTS -------------------------------------------------------------------
liggghts="${LIGGGHTS:-}"
if [ -z "$liggghts" ]; then
  if ! command -v liggghts >/dev/null 2>&1; then
    echo "compare_liggghts: liggghts not found; installing it with deploy/install-deps.sh --with-liggghts" >&2
    "$root/deploy/install-deps.sh" --with-liggghts || die "installing liggghts failed"
    hash -r
  fi
  liggghts="$(command -v liggghts || true)"
  [ -n "$liggghts" ] || die "liggghts is still not on PATH after deploy/install-deps.sh --with-liggghts"
fi
[ -x "$liggghts" ] || die "LIGGGHTS binary '$liggghts' is not executable"

# --- 2. poreflow -------------------------------------------------------------------
poreflow="${POREFLOW:-}"
if [ -z "$poreflow" ]; then
  if [ -x "$root/build/orchestrator/poreflow" ]; then
    poreflow="$root/build/orchestrator/poreflow"
  else
    poreflow="$(command -v poreflow || true)"
  fi
fi
[ -n "$poreflow" ] || die "no poreflow binary: set POREFLOW, build build/orchestrator/poreflow, or put poreflow on PATH"
[ -x "$poreflow" ] || die "poreflow binary '$poreflow' is not executable"

if [ -z "$workdir" ]; then
  workdir="$(mktemp -d "${TMPDIR:-/tmp}/poreflow-vs-liggghts.XXXXXX")"
fi
mkdir -p "$workdir"
workdir="$(cd "$workdir" && pwd)"
echo "compare_liggghts: poreflow=$poreflow liggghts=$liggghts workdir=$workdir" >&2

# LIGGGHTS writes screen output through stdio; when it aborts (MPI_Abort) with stdout not a
# terminal, buffered output - including the ERROR line - is lost unless it is line buffered.
linebuf=()
command -v stdbuf >/dev/null 2>&1 && linebuf=(stdbuf -oL -eL)

results="$workdir/results.jsonl"
: > "$results"

for c in "${cases[@]}"; do
  deck="$decks/$c.in"
  [ -f "$deck" ] || die "missing LIGGGHTS deck $deck"
  data="$workdir/$c.data"
  mesh="$workdir/$c.stl"
  rm -f "$data" "$mesh"
  mesh_args=()
  lg_mesh_args=()
  if [ "$c" = orifice ] || [ "$c" = frame ]; then
    mesh_args=(--write-liggghts-mesh "$mesh")
    lg_mesh_args=(-var meshfile "$mesh")
  fi
  steps_args=()
  [ -n "$steps" ] && steps_args=(--steps "$steps")

  # --- 3a. poreflow ----------------------------------------------------------------
  echo "compare_liggghts: [$c] poreflow bench ..." >&2
  pf_out="$workdir/$c.poreflow.json"
  pf_err="$workdir/$c.poreflow.err"
  rc=0
  "$poreflow" bench --case "$c" --threads "$threads" "${steps_args[@]}" --json \
      --write-liggghts-data "$data" "${mesh_args[@]}" > "$pf_out" 2> "$pf_err" || rc=$?
  if [ "$rc" -ne 0 ]; then
    tail -n 20 "$pf_err" >&2 || true
    die "[$c] poreflow bench failed with exit status $rc (stdout in $pf_out, stderr in $pf_err)"
  fi
  [ -s "$data" ] || die "[$c] poreflow bench did not write the LIGGGHTS data file $data"

  pf_fields="$(python3 - "$pf_out" "$c" <<'PY'
import json, sys
path, case = sys.argv[1], sys.argv[2]
obj = None
for line in open(path, encoding="utf-8", errors="replace"):
    line = line.strip()
    if line.startswith("{"):
        try:
            cand = json.loads(line)
        except ValueError:
            continue
        if isinstance(cand, dict):
            obj = cand
if obj is None:
    try:
        obj = json.load(open(path))
    except Exception:
        sys.exit("no JSON object in poreflow's output")
for k in ("case", "particles", "steps", "particle_steps_per_second", "wall_s"):
    if k not in obj:
        sys.exit("poreflow's JSON lacks '%s'" % k)
if obj["case"] != case:
    sys.exit("poreflow ran case '%s', expected '%s'" % (obj["case"], case))
print(int(obj["particles"]), int(obj["steps"]), float(obj["particle_steps_per_second"]),
      float(obj["wall_s"]))
PY
)" || die "[$c] could not read poreflow's JSON output ($pf_out)"
  read -r pf_particles pf_steps pf_rate pf_wall <<< "$pf_fields"
  [ -n "$steps" ] && [ "$pf_steps" != "$steps" ] && die "[$c] poreflow ran $pf_steps steps, asked for $steps"

  # --- 3b. LIGGGHTS on the same starting state, same steps, 1 process ---------------
  echo "compare_liggghts: [$c] LIGGGHTS $pf_steps steps ..." >&2
  lg_log="$workdir/$c.log"
  lg_screen="$workdir/$c.screen"
  rm -f "$lg_log"
  rc=0
  (cd "$workdir" && "${linebuf[@]}" "$liggghts" -nocite -echo none -log "$lg_log" \
      -in "$deck" -var datafile "$data" "${lg_mesh_args[@]}" -var steps "$pf_steps" > "$lg_screen" 2>&1) || rc=$?
  if [ "$rc" -ne 0 ]; then
    grep -E "ERROR|WARNING" "$lg_screen" >&2 || tail -n 20 "$lg_screen" >&2 || true
    die "[$c] LIGGGHTS failed with exit status $rc (screen output in $lg_screen, log in $lg_log)"
  fi
  lg_fields="$(python3 - "$lg_log" "$lg_screen" <<'PY'
import re, sys
pat = re.compile(r"Loop time of\s+(\S+)\s+on\s+(\d+)\s+procs\s+for\s+(\d+)\s+steps\s+with\s+(\d+)\s+atoms")
m = None
for path in sys.argv[1:]:
    try:
        text = open(path, encoding="utf-8", errors="replace").read()
    except OSError:
        continue
    found = pat.findall(text)
    if found:
        m = found[-1]
        break
if m is None:
    sys.exit("no 'Loop time of ...' line in LIGGGHTS's log")
x, procs, n, atoms = float(m[0]), int(m[1]), int(m[2]), int(m[3])
if x <= 0:
    sys.exit("LIGGGHTS loop time is not positive")
print(x, procs, n, atoms)
PY
)" || die "[$c] could not parse LIGGGHTS's loop time ($lg_log)"
  read -r lg_loop lg_procs lg_steps lg_atoms <<< "$lg_fields"
  [ "$lg_procs" = 1 ] || echo "compare_liggghts: [$c] WARNING: LIGGGHTS ran on $lg_procs processes, not 1" >&2
  [ "$lg_steps" = "$pf_steps" ] || die "[$c] LIGGGHTS ran $lg_steps steps, poreflow $pf_steps"
  if [ "$lg_atoms" != "$pf_particles" ]; then
    echo "compare_liggghts: [$c] WARNING: LIGGGHTS ends with $lg_atoms atoms, poreflow reports $pf_particles particles" >&2
  fi

  python3 - "$c" "$pf_particles" "$pf_steps" "$threads" "$pf_rate" "$pf_wall" \
            "$lg_loop" "$lg_steps" "$lg_atoms" >> "$results" <<'PY'
import json, sys
c, particles, steps, threads, pf_rate, pf_wall, lg_loop, lg_steps, lg_atoms = sys.argv[1:]
lg_rate = int(lg_atoms) * int(lg_steps) / float(lg_loop)
pf_rate = float(pf_rate)
print(json.dumps({
    "case": c, "particles": int(particles), "steps": int(steps), "threads": int(threads),
    "poreflow_particle_steps_per_second": pf_rate,
    "liggghts_particle_steps_per_second": lg_rate,
    "ratio": pf_rate / lg_rate,
    "poreflow_wall_s": float(pf_wall), "liggghts_loop_s": float(lg_loop)}))
PY
done

# --- 4. report ------------------------------------------------------------------------
python3 - "$results" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
hdr = ("case", "particles", "steps", "threads", "poreflow p-steps/s", "LIGGGHTS p-steps/s",
       "ratio (poreflow/LIGGGHTS)")
cells = [hdr] + [(r["case"], str(r["particles"]), str(r["steps"]), str(r["threads"]),
                  "%.4g" % r["poreflow_particle_steps_per_second"],
                  "%.4g" % r["liggghts_particle_steps_per_second"],
                  "%.3f" % r["ratio"]) for r in rows]
w = [max(len(row[i]) for row in cells) for i in range(len(hdr))]
for k, row in enumerate(cells):
    print("  ".join(s.ljust(w[i]) if i == 0 else s.rjust(w[i]) for i, s in enumerate(row)))
    if k == 0:
        print("  ".join("-" * x for x in w))
if any(r["threads"] != 1 for r in rows):
    print("(poreflow ran with %d threads; LIGGGHTS ran as 1 process)" % rows[0]["threads"])
for r in rows:
    print(json.dumps(r))
PY
