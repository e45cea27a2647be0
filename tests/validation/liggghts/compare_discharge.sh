#!/usr/bin/env bash
# The controlled comparison of issue 14 (docs/validation.md, "poreflow against LIGGGHTS near the
# transition"): one point drained by poreflow under the paper's law, by poreflow with each of the
# model switches that reproduce a LIGGGHTS choice, and by LIGGGHTS 3.8 from poreflow's own
# settled bed and frame. Opt-in: it runs for hours, not in the test suite.
#
# Usage: tests/validation/liggghts/compare_discharge.sh [--D-over-dp X] [--t-max S]
#          [--seeds 1,2,3] [--variants default,all_switches,...] [--liggghts-seeds 1] [--jobs N]
#          [--fine-mesh] [--workdir DIR] [--report-only]
#
#   --D-over-dp       the point's D/dp (default 4.5); the frame is 6 x 3 x 5 mm under a 6 mm bed
#   --t-max           simulated seconds after the release (default 0.3)
#   --seeds           packing seeds: every variant runs once per seed (default 1)
#   --variants        which poreflow variants (default all; see below)
#   --liggghts-seeds  seeds whose released bed LIGGGHTS also drains (default: the first seed;
#                     "none" for none)
#   --fine-mesh       LIGGGHTS also drains each of those beds through a finer mesh of the same
#                     frame (12-sided strut prisms, nodes as twice-subdivided octahedra, from
#                     `poreflow frame`) as liggghts_fine-<seed>: the released bed's mesh (6
#                     sides, octahedral nodes, what the bench uses) is thinner than the frame
#   --jobs            runs at a time, each on one thread (default 2: this machine's cores)
#   --workdir         where runs and logs go (default a new folder under /tmp); a run whose
#                     result is there already is not run again, so an interrupted study resumes
#   --report-only     only print the table from what --workdir holds
#
# Variants (the job's `model` object, docs/engine.md "Model switches"; they act from the
# release, so the variants of one seed start from one settled bed):
#   default         the paper's law
#   all_switches    every LIGGGHTS choice at once (coulomb_cap spring, rolling_normal_force
#                   elastic, rolling_guard false, rolling_resists_twist false,
#                   frame_contact_radius sphere; LIGGGHTS's mesh has nodes, so frame_nodes stays)
#   coulomb_spring, rolling_elastic, no_guard, no_twist, sphere_radius, no_nodes: one each
#   drain, all_switches_drain: default and all_switches with `reinsert: false`, the bed draining
#                   and sinking as LIGGGHTS's does (it inserts nothing), so that the re-insertion's
#                   share of a difference is measured, not inferred (not in "all")
#
# Output: per run, exits in each 20 ms window after the release and the rate over [0.12 s,
# t-max]; then one JSON line per run (lines starting with '{'). Environment: POREFLOW (the
# binary; else build/orchestrator/poreflow), LIGGGHTS (else liggghts on PATH; installed by
# deploy/install-deps.sh --with-liggghts).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
die() { echo "compare_discharge: $*" >&2; exit 1; }

D=4.5 t_max=0.3 seeds=1 variants=all lg_seeds="" jobs=2 workdir="" report_only=0 fine_mesh=0
while [ $# -gt 0 ]; do
  case "$1" in
    --D-over-dp) D="${2:?}"; shift 2 ;;
    --t-max) t_max="${2:?}"; shift 2 ;;
    --seeds) seeds="${2:?}"; shift 2 ;;
    --variants) variants="${2:?}"; shift 2 ;;
    --liggghts-seeds) lg_seeds="${2:?}"; shift 2 ;;
    --jobs) jobs="${2:?}"; shift 2 ;;
    --workdir) workdir="${2:?}"; shift 2 ;;
    --report-only) report_only=1; shift ;;
    --fine-mesh) fine_mesh=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare_discharge: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$seeds" =~ ^[0-9]+(,[0-9]+)*$ ]] || die "--seeds must be a comma-separated list of integers (got '$seeds')"
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "--jobs must be a positive integer (got '$jobs')"
[ -n "$lg_seeds" ] || lg_seeds="${seeds%%,*}"
[ "$lg_seeds" = none ] && lg_seeds=""
command -v python3 >/dev/null || die "python3 is required"
[ "$variants" = all ] && variants=default,all_switches,coulomb_spring,rolling_elastic,no_guard,no_twist,sphere_radius,no_nodes

poreflow="${POREFLOW:-$root/build/orchestrator/poreflow}"
[ -x "$poreflow" ] || die "no poreflow binary at $poreflow (build it, or set POREFLOW)"
[ -n "$workdir" ] || workdir="$(mktemp -d "${TMPDIR:-/tmp}/poreflow-discharge.XXXXXX")"
mkdir -p "$workdir" && workdir="$(cd "$workdir" && pwd)"
echo "compare_discharge: workdir $workdir" >&2

# The job of one (variant, seed), written as DIR/<variant>-<seed>.json.
write_job() {
  python3 - "$D" "$t_max" "$1" "$2" "$workdir/$1-$2.json" <<'PY'
import json, sys
D, t_max, variant, seed, out = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3], int(sys.argv[4]), sys.argv[5]
liggghts = {"coulomb_cap": "spring", "rolling_normal_force": "elastic", "rolling_guard": False,
            "rolling_resists_twist": False, "frame_contact_radius": "sphere"}
models = {"default": {}, "all_switches": liggghts,
          "coulomb_spring": {"coulomb_cap": "spring"}, "rolling_elastic": {"rolling_normal_force": "elastic"},
          "no_guard": {"rolling_guard": False}, "no_twist": {"rolling_resists_twist": False},
          "sphere_radius": {"frame_contact_radius": "sphere"}, "no_nodes": {"frame_nodes": False}}
models["drain"], models["all_switches_drain"] = models["default"], liggghts
if variant not in models:
    sys.exit("compare_discharge: unknown variant '%s' (known: %s)" % (variant, ", ".join(models)))
job = {"D_over_dp": D, "Lz_mm": 5, "bed_height_mm": 6, "window": {"t_max_s": t_max}, "seeds": {"packing": seed}}
if models[variant]:
    job["model"] = models[variant]
if variant.endswith("drain"):
    job["reinsert"] = False
json.dump(job, open(out, "w"), indent=1)
PY
}

# One poreflow run; the default variant also writes the released bed for LIGGGHTS.
run_poreflow() {
  local variant="$1" seed="$2" out="$workdir/$1-$2"
  [ -f "$out/result.json" ] && return 0
  local export=()
  [ "$variant" = default ] && export=(--write-liggghts-at-release "$workdir/release-$seed")
  "$poreflow" run "$workdir/$variant-$seed.json" --out "$out" --quiet --threads 1 "${export[@]}" \
    > "$out.log" 2>&1 || { tail -n 5 "$out.log" >&2; die "poreflow run $variant-$seed failed (log $out.log)"; }
  echo "compare_discharge: poreflow $variant-$seed done" >&2
}

# LIGGGHTS from the released bed of `seed`, for the same window, exits every 1 ms; with "fine",
# through the finer mesh of the same frame (the job's: 6 x 3 x 5 mm, frame seed 1, periodic y).
run_liggghts() {
  local seed="$1" rel="$workdir/release-$1" out="$workdir/liggghts-$1" mesh="$workdir/release-$1.stl"
  if [ "${2:-}" = fine ]; then
    out="$workdir/liggghts_fine-$1" mesh="$workdir/release-$1-fine.stl"
    "$poreflow" frame --lx-mm 6 --ly-mm 3 --lz-mm 5 --seed 1 --periodic-y --samples 1000 \
      --mesh-segments 12 --node-levels 2 --wrap-y --stl "$mesh" > /dev/null || die "poreflow frame failed"
  fi
  [ -f "$out.exits" ] && grep -q . "$out.done" 2>/dev/null && return 0
  local liggghts="${LIGGGHTS:-$(command -v liggghts || true)}"
  [ -n "$liggghts" ] || die "liggghts not found: deploy/install-deps.sh --with-liggghts, or set LIGGGHTS"
  local vars
  vars="$(python3 - "$rel.json" "$t_max" <<'PY'
import json, sys
s, t_max = json.load(open(sys.argv[1])), float(sys.argv[2])
print("-var dt %r -var skin %r -var lx %r -var n0 %d -var steps %d -var every %d -var E %r -var nu %r -var e %r "
      "-var mu_s %r -var mu_r %r" % (s["dt_s"], s["skin_m"], s["box_hi_m"][0] - s["box_lo_m"][0], s["particles"],
      round(t_max / s["dt_s"]), max(1, round(1e-3 / s["dt_s"])), s["E_Pa"], s["nu"], s["e"], s["mu_s"], s["mu_r"]))
PY
)"
  local zremove
  zremove="$(awk '/^Atoms/{a=1;next} a&&NF==7{print -3*$3; exit}' "$rel.data")"  # -3 dp, as poreflow
  local linebuf=()
  command -v stdbuf >/dev/null && linebuf=(stdbuf -oL -eL)
  # shellcheck disable=SC2086
  (cd "$workdir" && "${linebuf[@]}" "$liggghts" -nocite -echo none -log "$out.log" -in "$here/discharge.in" \
      -var datafile "$rel.data" -var meshfile "$mesh" -var exits "$out.exits" -var zremove "$zremove" $vars \
      > "$out.screen" 2>&1) || { grep -E "ERROR" "$out.screen" >&2 || tail -n 5 "$out.screen" >&2; die "LIGGGHTS failed (see $out.screen)"; }
  echo done > "$out.done"
  echo "compare_discharge: $(basename "$out") done" >&2
}

if [ "$report_only" = 0 ]; then
  IFS=, read -ra seed_list <<< "$seeds"
  IFS=, read -ra variant_list <<< "$variants"
  IFS=, read -ra lg_list <<< "$lg_seeds"
  tasks=()
  # The default runs first: LIGGGHTS starts from their released beds.
  for s in "${seed_list[@]}"; do write_job default "$s"; tasks+=("poreflow default $s"); done
  for s in "${lg_list[@]}"; do
    tasks+=("liggghts $s coarse")
    [ "$fine_mesh" = 1 ] && tasks+=("liggghts $s fine")
  done
  for v in "${variant_list[@]}"; do
    [ "$v" = default ] && continue
    for s in "${seed_list[@]}"; do write_job "$v" "$s"; tasks+=("poreflow $v $s"); done
  done
  export -f run_poreflow run_liggghts die
  export workdir poreflow here t_max
  # LIGGGHTS waits for its seed's default run (the released bed) to be written.
  printf '%s\n' "${tasks[@]}" | xargs -P "$jobs" -I{} bash -c '
    set -euo pipefail; read -r what a b <<< "{}"
    if [ "$what" = liggghts ]; then
      while [ ! -f "$workdir/release-$a.json" ]; do
        [ -f "$workdir/default-$a.log" ] && grep -q "failed\|error" "$workdir/default-$a.log" && exit 1
        sleep 5
      done
      run_liggghts "$a" "$b"
    else run_poreflow "$a" "$b"; fi'
fi

python3 "$here/discharge_report.py" "$workdir"
