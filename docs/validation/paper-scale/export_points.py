#!/usr/bin/env python3
"""Copies the finished jobs of poreflowd sweeps into points/, one folder per point.

Each folder holds what a reader needs to pool or redraw the point without the daemon: the job
(its spec, state, attempts and sweeps, as GET /jobs/{id} gives them), result.json and
series.json. Checkpoints and fills stay in the daemon's data directory.

Usage: export_points.py --url http://127.0.0.1:PORT/api/v1 --sweep NAME [--sweep NAME ...]
                        [--out DIR]   (default: points/ beside this script)
"""
import argparse
import json
import os
import sys
import urllib.request


def get(url):
    with urllib.request.urlopen(url, timeout=60) as r:
        return json.load(r)


def sweeps_named(api, names):
    found = {}
    for name in names:
        listed = get(f"{api}/sweeps?name={urllib.request.quote(name)}&limit=1000")["sweeps"]
        exact = [s for s in listed if s["name"] == name]
        if not exact:
            sys.exit(f"export_points: no sweep is named {name!r}")
        for s in exact:
            found[s["id"]] = name
    return found


def label(spec):
    """The point's folder: the paper's axes, the frame's height and the packing seed."""
    return (f"Ddp{spec['D_over_dp']:g}-mu{spec['mu_s']:g}-e{spec['e']:g}-Lx{spec['Lx_mm']:g}"
            f"-Lz{spec['Lz_mm']:g}-seed{spec['seeds']['packing']}-{spec.get('fill', 'growth')}"
            f"-T{spec['window']['t_max_s']:g}")


def write(path, doc, indent=1):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=indent, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--url", required=True)
    p.add_argument("--sweep", action="append", required=True)
    p.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "points"))
    a = p.parse_args()
    api = a.url.rstrip("/")
    for sweep_id, name in sweeps_named(api, a.sweep).items():
        for job in get(f"{api}/jobs?sweep={sweep_id}&limit=1000")["jobs"]:
            if job["state"] != "done":
                print(f"export_points: job {job['id']} of {name} is {job['state']}: skipped")
                continue
            detail = get(f"{api}/jobs/{job['id']}")
            result = get(f"{api}/jobs/{job['id']}/result")
            folder = os.path.join(a.out, label(result["spec"]))
            os.makedirs(folder, exist_ok=True)
            write(os.path.join(folder, "job.json"), detail)
            write(os.path.join(folder, "result.json"), result)
            # The series is thousands of numbers: one line, not one per number.
            write(os.path.join(folder, "series.json"), get(f"{api}/jobs/{job['id']}/series"), indent=None)
            print(f"export_points: job {job['id']} of {name} -> {os.path.relpath(folder)}")


if __name__ == "__main__":
    main()
