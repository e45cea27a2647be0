#!/usr/bin/env python3
"""The table of compare_discharge.sh: exits per 20 ms window after the release, per run.

Usage: discharge_report.py WORKDIR

poreflow's runs are WORKDIR/<variant>-<seed>/ (series.json: exit_times_s since the release;
result.json: clogs, state); LIGGGHTS's are WORKDIR/liggghts[_fine]-<seed>.exits (lines "t_s exits",
cumulative, every ~1 ms). Prints a Markdown table, then one JSON line per run.
"""
import bisect
import glob
import json
import os
import sys

WINDOW_S = 0.02
STEADY_FROM_S = 0.12  # after the release's transient (issue 14's table uses the same)


def poreflow_runs(workdir):
    for series in sorted(glob.glob(os.path.join(workdir, "*-*", "series.json"))):
        run = os.path.dirname(series)
        times = json.load(open(series))["exit_times_s"]
        result = json.load(open(os.path.join(run, "result.json")))
        t_max = json.load(open(os.path.join(run, "job.json")))["window"]["t_max_s"]
        count = lambda t, times=times: bisect.bisect_right(times, t)
        yield os.path.basename(run), "poreflow", count, t_max, result["clogs"]["n_clogs"], result["state"]


def liggghts_runs(workdir):
    for path in sorted(glob.glob(os.path.join(workdir, "liggghts*-*.exits"))):
        rows = [tuple(map(float, l.split())) for l in open(path) if l.strip() and not l.startswith("#")]
        if not rows:
            continue
        ts = [r[0] for r in rows]
        ns = [r[1] for r in rows]

        def count(t, ts=ts, ns=ns):  # exits by time t, linear between the ~1 ms samples
            k = bisect.bisect_right(ts, t)
            if k == 0:
                return 0.0
            if k == len(ts):
                return ns[-1]
            f = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
            return ns[k - 1] + f * (ns[k] - ns[k - 1])
        name = os.path.basename(path)[: -len(".exits")]
        yield name, "LIGGGHTS", count, ts[-1], None, None


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    workdir = sys.argv[1]
    runs = list(poreflow_runs(workdir)) + list(liggghts_runs(workdir))
    if not runs:
        sys.exit("discharge_report: no finished run in " + workdir)
    t_end = min(r[3] for r in runs)
    edges = [k * WINDOW_S for k in range(int(t_end / WINDOW_S + 1e-9) + 1)]
    head = ["run", "code"] + ["%g" % (1e3 * e) for e in edges[1:]] + ["exits/s after %g s" % STEADY_FROM_S, "clogs", "state"]
    print("exits per 20 ms window ending at t ms after the release:\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    lines = []
    for name, code, count, t_max, clogs, state in runs:
        windows = [count(b) - count(a) for a, b in zip(edges, edges[1:])]
        steady = (count(t_max) - count(STEADY_FROM_S)) / (t_max - STEADY_FROM_S) if t_max > STEADY_FROM_S else None
        cells = [name, code] + ["%d" % round(w) for w in windows] + \
                ["%.0f" % steady if steady is not None else "-", "-" if clogs is None else str(clogs), state or "-"]
        print("| " + " | ".join(cells) + " |")
        lines.append({"run": name, "code": code, "window_s": WINDOW_S, "exits_per_window": [round(w) for w in windows],
                      "exits_per_s_after_0_12_s": steady, "clogs": clogs, "state": state, "t_max_s": t_max})
    print()
    for l in lines:
        print(json.dumps(l))


if __name__ == "__main__":
    main()
