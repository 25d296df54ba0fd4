"""toppra (TOPP-RA from PyPI) on cotopp's exported coefficients gives cotopp's T."""

import json
import subprocess
import sys

from conftest import ROOT


def test_toppra_side_by_side_agrees():
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "toppra_side_by_side.py"), "--grid", "500", "--repeat", "3"], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    rows = {line[:28].strip(): line[28:].split() for line in p.stdout.splitlines() if line.startswith(("toppra 0.6", "cotopp "))}
    t = {name: float(v[0]) for name, v in rows.items()}
    # Same discretisation, same answer; the phase plane (exact between nodes) is faster.
    assert abs(t["toppra 0.6 (seidel)"] - t["cotopp reachability"]) < 1e-6 * t["cotopp reachability"]
    assert t["cotopp phase-plane"] < t["cotopp reachability"]


# Two kinematic-only PUMA 560 arms on the reference path: joint speed and
# acceleration limits alone.
RATE_LIMITED = """
let t = task("rate-limited");
t.object = sphere(1.0, 0.15);
let arm = puma560_3dof().no_torque_limit().velocity_limit([2.5, 3.0, 3.5, 4.0, 4.0, 4.0]).acceleration_limit(40.0);
t.add_arm(#{ robot: arm, base: [0.0, 0.0, 0.0], seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
t.add_arm(#{ robot: arm, base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });
t.path = |s| #{ position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22], rotation: rot_z(PI() * s / 6.0) };
t
"""
SPEED = [2.5, 3.0, 3.5] * 2
ACCEL = [40.0] * 6


def test_joint_speed_and_acceleration_limits_match_toppras_own_constraints(tmp_path):
    """toppra's JointVelocityConstraint and JointAccelerationConstraint on cotopp's
    joint path (q′, q″ at its grid points, from --export-constraints) give the T of
    cotopp's reachability solver: the same discretisation of the same limits,
    written independently (toppra builds its rows from q′ and q″ itself)."""
    import numpy as np
    import toppra
    import toppra.algorithm
    import toppra.constraint as constraint

    from conftest import run

    script = tmp_path / "rates.rhai"
    script.write_text(RATE_LIMITED)
    exported = tmp_path / "c.json"
    out = run("plan", script, "--solver", "reachability", "--grid", 500, "--export-constraints", exported).stdout
    t_ra = float(out.split("T = ")[1].split()[0])
    assert "speed" in out and "acceleration" in out, out
    data = json.loads(exported.read_text())
    s = np.array(data["s"])
    # Both arms' joints side by side: a six-joint path.
    q, dq, ddq = (np.hstack([np.array(arm[k]) for arm in data["joint_path"]]) for k in range(3))

    class GridPath(toppra.interpolator.AbstractGeometricPath):
        """cotopp's joint path, known at its own grid points only."""

        def __call__(self, ss, order=0):
            i = np.searchsorted(s, ss)
            assert np.allclose(s[i], ss, rtol=0, atol=1e-12), "toppra must use cotopp's grid points"
            return (q, dq, ddq)[order][i]

        @property
        def dof(self):
            return 6

        @property
        def path_interval(self):
            return np.array([s[0], s[-1]])

    cons = [
        constraint.JointVelocityConstraint(np.array(SPEED)),
        constraint.JointAccelerationConstraint(np.array(ACCEL), discretization_scheme=constraint.DiscretizationType.Interpolation),
    ]
    algo = toppra.algorithm.TOPPRA(cons, GridPath(), gridpoints=s, solver_wrapper="seidel")
    _, sd, _, _ = algo.compute_parameterization(0.0, 0.0, return_data=True)
    assert sd is not None and not np.any(np.isnan(sd))
    t_tp = float(np.sum(2.0 * np.diff(s) / (sd[:-1] + sd[1:])))
    assert abs(t_tp - t_ra) < 1e-6 * t_ra, (t_tp, t_ra)
    # The phase plane is exact between the grid points: faster, and within the
    # reachability solver's first-order gap.
    t_pp = float(run("plan", script, "--grid", 500).stdout.split("T = ")[1].split()[0])
    assert t_pp < t_ra and t_ra - t_pp < 5e-3 * t_pp, (t_pp, t_ra)
