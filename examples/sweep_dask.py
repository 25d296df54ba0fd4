"""A design sweep on a dask.distributed cluster: where to put the second arm's base
and how heavy a load the pair can carry, for the reference task's script.

    pip install cotopp[dask]
    python examples/sweep_dask.py                               # a local cluster
    python examples/sweep_dask.py --scheduler tcp://host:8786   # a real one

Every worker needs cotopp and the script at the same path. The table (one row per
point: mass, base_y, T or the error, the saturated limits, the peak grasp force) is
written to sweep.csv, whole or not at all.
"""

import argparse
import csv
import os
import tempfile
from pathlib import Path

from dask.distributed import Client, LocalCluster

import cotopp.dask

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "paper1989.rhai"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scheduler", help="address of a dask scheduler (default: a local cluster)")
    ap.add_argument("--mass", default="0.5:3:0.25", help="FROM:TO:STEP of the object's mass [kg]")
    ap.add_argument("--base-y", default="0.9:1.05:0.01", help="FROM:TO:STEP of arm 2's base along y [m]")
    ap.add_argument("--grid", type=int, default=1000)
    ap.add_argument("--batch", type=int, default=200, help="plans per dask task")
    ap.add_argument("--csv", default="sweep.csv")
    args = ap.parse_args()
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, dashboard_address=None))
    with client:
        rows = cotopp.dask.sweep(client, SCRIPT, {"mass": args.mass, "base_y": args.base_y},
                                 batch=args.batch, grid=args.grid)
    # Whole or not at all: written beside the target, then renamed over it.
    out = Path(args.csv)
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({**r, "saturated": "; ".join(r["saturated"])})
    os.replace(tmp, out)
    ok = [r for r in rows if r["error"] is None]
    print(f"{len(rows)} points, {len(ok)} planned; wrote {out}")
    if ok:
        best = min(ok, key=lambda r: r["T"])
        print(f"fastest: T = {best['T']:.6f} s at mass {best['mass']} kg, base_y {best['base_y']} m")


if __name__ == "__main__":
    main()
