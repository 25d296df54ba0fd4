"""cotopp.dask.sweep on a dask.distributed LocalCluster of worker processes: the
same table as the local sweep; a batch that fails gives rows that say so."""

from pathlib import Path

import pytest

import cotopp
import cotopp.dask

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "paper1989.rhai"
AXES = {"mass": "0.5:2.5:0.5", "base_y": [0.95, 1.0, 1.05, 1.1]}


def without_time(rows):
    return [{k: v for k, v in r.items() if k != "plan_time"} for r in rows]


def test_a_cluster_sweep_gives_the_local_table():
    distributed = pytest.importorskip("distributed")
    local = cotopp.sweep(SCRIPT, axes=AXES, grid=300)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with distributed.Client(c) as client:
            rows = cotopp.dask.sweep(client, SCRIPT, AXES, batch=3, grid=300)
            # Tasks travel to the workers (pickled as their script and parameters).
            task = cotopp.load(SCRIPT, params={"mass": 1.5})
            remote = client.submit(lambda t: cotopp.plan(t, grid=300).duration, task).result()
    assert remote == cotopp.plan(task, grid=300).duration
    assert len(rows) == 20
    assert without_time(rows) == without_time(local)
    # Arm 2 placed too far away cannot reach the path: rows that say so, in place.
    failed = [r for r in rows if r["error"] is not None]
    assert failed and all(r["base_y"] > 1.0 and "no inverse-kinematics solution" in r["error"] for r in failed)


class _Failed:
    def result(self):
        raise RuntimeError("worker tcp://10.0.0.7:4242 died")


class _Done:
    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class _OneBatchFails:
    """A client whose second batch's worker dies (past dask's retries)."""

    def __init__(self):
        self.calls = 0

    def submit(self, fn, *args, retries, pure):
        self.calls += 1
        return _Failed() if self.calls == 2 else _Done(fn(*args))


def test_a_failed_batch_gives_rows_that_say_so_and_the_sweep_goes_on():
    rows = cotopp.dask.sweep(_OneBatchFails(), SCRIPT, {"mass": [1.0, 2.0, 3.0]}, batch=1, grid=200)
    assert [r["mass"] for r in rows] == [1.0, 2.0, 3.0]
    assert rows[0]["T"] is not None and rows[2]["T"] is not None
    assert rows[1]["T"] is None and "batch failed on the cluster: RuntimeError: worker tcp://10.0.0.7:4242 died" in rows[1]["error"]
    with pytest.raises(ValueError, match="batch must be at least 1"):
        cotopp.dask.sweep(_OneBatchFails(), SCRIPT, {"mass": [1.0]}, batch=0)


def test_the_example_runs_on_a_local_cluster(tmp_path):
    import subprocess
    import sys

    example = SCRIPT.parents[1] / "examples" / "sweep_dask.py"
    out = tmp_path / "table.csv"
    r = subprocess.run([sys.executable, example, "--mass", "1:2:1", "--base-y", "0.95:1:0.05", "--grid", "200",
                        "--batch", "1", "--csv", out], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "4 points, 4 planned" in r.stdout
    import csv

    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    local = cotopp.sweep(SCRIPT, axes={"mass": "1:2:1", "base_y": "0.95:1:0.05"}, grid=200)
    assert [float(t["T"]) for t in table] == [r["T"] for r in local]
