"""toppra (TOPP-RA from PyPI) on cotopp's exported coefficients gives cotopp's T."""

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
