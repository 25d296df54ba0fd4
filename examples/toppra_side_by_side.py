"""cotopp and toppra side by side on the same constraint coefficients.

cotopp exports the reference task's canonical constraints (every joint torque as
a·s̈ + b·ṡ² + c within its limits, at every grid point); toppra (TOPP-RA, PyPI) solves
exactly those, with the same interpolation discretisation as cotopp's reachability
solver; cotopp solves them with both of its solvers. Prints T and the solve times.

    .venv/bin/python examples/toppra_side_by_side.py [--grid N] [--cotopp PATH]

(`bash tests/run.sh` makes the venv with toppra; build cotopp with
`cargo build --release` first.)
"""

import argparse
import json
import pathlib
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint as constraint

ROOT = pathlib.Path(__file__).resolve().parents[1]


class ExportedConstraint(constraint.LinearConstraint):
    """cotopp's rows lo ≤ a·u + b·x + c ≤ hi at its own grid points, as toppra's
    canonical linear constraint v = a·u + b·x + c, F·v ≤ g with F = [I; −I]."""

    def __init__(self, data):
        super().__init__()
        self.s = np.array(data["s"])
        n, k = len(self.s), data["k"]
        self.a, self.b, self.c = (np.array(data[key]).reshape(n, k) for key in ("a", "b", "c"))
        lo, hi = np.array(data["lo"]).reshape(n, k), np.array(data["hi"]).reshape(n, k)
        if np.any(np.array(data["d"]) != 0.0) or data["m"] != 0:
            raise ValueError("toppra's canonical form has no ṡ-linear terms or free variables")
        self.F = np.tile(np.vstack([np.eye(k), -np.eye(k)]), (n, 1, 1))
        self.g = np.hstack([hi, -lo])
        self.discretization_type = constraint.DiscretizationType.Interpolation
        self.dof = 1

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        if len(gridpoints) != len(self.s) or np.max(np.abs(gridpoints - self.s)) > 1e-12:
            raise ValueError("toppra must use cotopp's grid points")
        # toppra's own conversion: each stage also meets grid point i+1's rows on
        # (u, x + 2Δu), as in cotopp's reachability solver.
        return constraint.canlinear_colloc_to_interpolate(self.a, self.b, self.c, self.F, self.g, None, None, self.s)


def cotopp(cli, *args):
    """Runs `cotopp plan` and returns (T, solve seconds)."""
    out = subprocess.run([str(cli), "plan", *map(str, args)], check=True, capture_output=True, text=True).stdout
    t = float(re.search(r"^T = (\S+) s", out, re.M).group(1))
    solve_ms = float(re.search(r"solve (\S+) ms", out).group(1))
    return t, solve_ms * 1e-3


def toppra_solve(data, repeat):
    """toppra on the exported coefficients: (T, best solve seconds)."""
    cons = ExportedConstraint(data)
    s = cons.s
    # toppra wants a geometric path; the constraint ignores it (its coefficients are given).
    path = toppra.SplineInterpolator(s[[0, len(s) // 2, -1]], np.zeros((3, 1)))
    best, sd = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        algo = toppra.algorithm.TOPPRA([cons], path, gridpoints=s, solver_wrapper="seidel")
        _, sd, _, _ = algo.compute_parameterization(0.0, 0.0, return_data=True)
        best = min(best, time.perf_counter() - start)
    if sd is None or np.any(np.isnan(sd)):
        raise RuntimeError("toppra found no parameterisation")
    # Constant s̈ per stage: ṡ is linear in time across it, dt = 2Δs/(ṡ_i + ṡ_{i+1}).
    return float(np.sum(2.0 * np.diff(s) / (sd[:-1] + sd[1:]))), best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=20, help="runs per solver; the fastest counts")
    ap.add_argument("--cotopp", default=ROOT / "target" / "release" / "cotopp")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exported = pathlib.Path(tmp) / "constraints.json"
        grid = ["--grid", args.grid, "--repeat", args.repeat]
        t_ra, dt_ra = cotopp(args.cotopp, "--solver", "reachability", "--export-constraints", exported, *grid)
        t_pp, dt_pp = cotopp(args.cotopp, "--solver", "phase-plane", *grid)
        data = json.loads(exported.read_text())
    t_tp, dt_tp = toppra_solve(data, args.repeat)
    print(f"reference task, N = {args.grid}, {data['k']} torque constraints per grid point")
    print(f"{'solver':<28}{'T [s]':>14}{'solve [ms]':>12}")
    for name, t, dt in [("toppra 0.6 (seidel)", t_tp, dt_tp), ("cotopp reachability", t_ra, dt_ra), ("cotopp phase-plane", t_pp, dt_pp)]:
        print(f"{name:<28}{t:>14.9f}{dt * 1e3:>12.3f}")
    print(f"toppra vs cotopp reachability: relative ΔT = {abs(t_tp - t_ra) / t_ra:.2e}")
    return 0 if abs(t_tp - t_ra) / t_ra < 1e-5 else 1


if __name__ == "__main__":
    sys.exit(main())
