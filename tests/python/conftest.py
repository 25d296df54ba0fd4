"""Fixtures: the cotopp CLI, FMUs packaged from it, and its CSV plans."""

import csv
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "cotopp"


@pytest.fixture(autouse=True)
def _fmpy_logger_proxy():
    """Works around fmpy 0.3.32 keeping the last logger it was given in a C global:
    `simulate_fmu(..., logger=f)` points fmpy's native logging proxy at a thunk of `f`
    that is freed when the call returns, and the next simulation without a logger of
    its own calls it through the proxy (a segmentation fault in fmpy's logging.so,
    whatever FMU it runs). After each test the proxy points at fmpy's own printer
    again, through a thunk kept alive here."""
    yield
    from ctypes import byref

    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    addLoggerProxy(byref(callbacks))
    _KEPT.append(callbacks)


_KEPT = []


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
