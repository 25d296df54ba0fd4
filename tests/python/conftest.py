"""Fixtures: the cotopp CLI, FMUs packaged from it, and its CSV plans."""

import csv
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "cotopp"


def run(*args, check=True):
    """Runs the cotopp CLI; returns the completed process."""
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise RuntimeError(f"cotopp {' '.join(map(str, args))} failed:\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def reference_fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu") / "reference.fmu"
    run("fmu", "-o", out)
    return out


@pytest.fixture(scope="session")
def lift_fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu") / "lift.fmu"
    run("fmu", ROOT / "scripts" / "lift-and-turn.rhai", "-o", out)
    return out


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


@pytest.fixture(scope="session")
def reference_csv(tmp_path_factory):
    out = tmp_path_factory.mktemp("csv") / "plan.csv"
    # The same script the reference FMU carries in its resources.
    run("plan", ROOT / "scripts" / "paper1989.rhai", "--csv", out, "--dt", "0.001")
    return read_csv(out)
