"""The Python package against the CLI and against physics: shapes and units,
results equal to the CLI's, errors, parameters, many plans, sweeps."""

import csv
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import cotopp

ROOT = Path(__file__).resolve().parents[3]
SCRIPTS = ROOT / "scripts"
CLI = os.environ.get("COTOPP_CLI", str(ROOT / "target" / "release" / "cotopp"))
REFERENCE_T = 0.269293409  # docs/reference-task.md, N = 1000


def cli(*args, check=True):
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    if check and r.returncode != 0:
        raise AssertionError(f"cotopp {' '.join(map(str, args))} failed: {r.stderr}")
    return r


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture(scope="module")
def reference_plan():
    return cotopp.plan(cotopp.reference())


def test_reference_plan_and_its_summary(reference_plan):
    p = reference_plan
    assert p.duration == pytest.approx(REFERENCE_T, abs=1e-9)
    assert p.grid == 1000 and p.note is None
    assert [s["kind"] for s in p.switching_points]
    assert {s["limit"] for s in p.saturated} >= {"arm 2 joint 1"}
    for s in p.saturated:
        assert 0.0 <= s["s_from"] < s["s_to"] <= 1.0 and s["kind"] == "torque"
    assert set(p.timing) == {"coefficients", "solve", "total"}
    out = cli("plan")
    assert f"T = {p.duration:.9f} s" in out.stdout
    for s in p.saturated:
        assert f"  {s['limit']}: s ∈ [{s['s_from']:.6f}, {s['s_to']:.6f}]" in out.stdout


def test_samples_have_the_shapes_and_units_stated_and_obey_physics(reference_plan):
    p = reference_plan
    smp = p.sample()
    n = len(smp["t"])
    assert n == len(p.sample_times()) == int(np.floor(p.duration / 0.001)) + 2
    assert smp["t"][0] == 0.0 and smp["t"][-1] == p.duration
    for k in ("s", "sd", "sdd"):
        assert smp[k].shape == (n,) and smp[k].dtype == np.float64
    assert smp["object"].shape == (n, 3)
    assert len(smp["arms"]) == 2
    for arm in smp["arms"]:
        for k in ("q", "qd", "qdd", "tau"):
            assert arm[k].shape == (n, 3)
        assert arm["force"].shape == (n, 3)
    units = dict(p.columns)
    assert units["arm1.q[1]"] == "rad" and units["arm1.tau[1]"] == "N.m"
    # Rest to rest, s from 0 to 1.
    assert smp["s"][0] == 0.0 and smp["s"][-1] == 1.0
    assert smp["sd"][0] == pytest.approx(0.0, abs=1e-9) and smp["sd"][-1] == pytest.approx(0.0, abs=1e-9)

    # Physics, checked by finite differences on a fine uniform time grid, away from
    # the instants where s̈ (hence q̈ and the forces) jumps.
    dt = 1e-4
    t = np.arange(0.0, p.duration, dt)
    f = p.sample(t)
    smooth = np.ones(len(t), dtype=bool)
    jumps = np.abs(np.diff(f["sdd"])) > 1e-3 * np.abs(f["sdd"]).max()
    for k in np.flatnonzero(jumps):
        smooth[max(k - 2, 0) : k + 4] = False
    inner = np.flatnonzero(smooth[1:-1]) + 1
    for arm in f["arms"]:
        qd_fd = (arm["q"][inner + 1] - arm["q"][inner - 1]) / (2 * dt)
        assert np.abs(qd_fd - arm["qd"][inner]).max() < 1e-5 * np.abs(arm["qd"]).max()
        qdd_fd = (arm["qd"][inner + 1] - arm["qd"][inner - 1]) / (2 * dt)
        assert np.abs(qdd_fd - arm["qdd"][inner]).max() < 1e-3 * np.abs(arm["qdd"]).max()
    # Newton for the 1 kg sphere: the arms' forces sum to m (p̈ − g).
    p_dd = (f["object"][inner + 1] - 2 * f["object"][inner] + f["object"][inner - 1]) / dt**2
    force = f["arms"][0]["force"][inner] + f["arms"][1]["force"][inner]
    newton = 1.0 * (p_dd - np.array([0.0, 0.0, -9.81]))
    assert np.abs(force - newton).max() < 1e-3 * np.abs(force).max()
    # Every torque within its limit (PUMA 560: docs/reference-task.md), to the
    # phase plane's accuracy between its knots (~1e-8; the audit allows 2e-4).
    limits = [97.6, 186.4, 89.4]
    for arm in f["arms"]:
        assert (np.abs(arm["tau"]) <= np.array(limits) * (1 + 1e-7)).all()
    assert p.peak_grasp_force == pytest.approx(
        max(np.linalg.norm(a["force"], axis=1).max() for a in f["arms"]), rel=1e-3
    )


@pytest.mark.parametrize(
    "args,params,options",
    [
        ((), None, {}),
        (("scripts/paper1989.rhai", "--set", "mass=2", "--set", "base_y=0.95"), {"mass": 2, "base_y": 0.95}, {}),
        (("scripts/three-arms.rhai", "--friction"), None, {"friction": True}),
        (("scripts/straight-carry.rhai", "--solver", "reachability"), None, {"solver": "reachability"}),
        (("scripts/two-ur5e.rhai", "--grid", "400", "--velocity-scale", "0.8"), None,
         {"grid": 400, "velocity_scale": 0.8}),
        (("--load-sharing", "optimal", "--torque-scale", "0.9"), None,
         {"load_sharing": "optimal", "torque_scale": 0.9}),
    ],
)
def test_results_equal_the_clis(tmp_path, args, params, options):
    script = next((a for a in args if a.endswith(".rhai")), None)
    task = cotopp.load(ROOT / script, params=params) if script else cotopp.reference()
    p = cotopp.plan(task, **options)
    cli("plan", *args, "--csv", tmp_path / "cli.csv")
    header, cli_rows = read_csv(tmp_path / "cli.csv")
    p.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert header == ["time"] + [name for name, _ in p.columns]
    table = p.outputs()
    assert table.shape == cli_rows.shape
    assert np.allclose(table, cli_rows, rtol=1e-12, atol=1e-12)
    smp = p.sample()
    assert np.allclose(smp["arms"][0]["tau"], cli_rows[:, [header.index(f"arm1.tau[{j}]") for j in
                                                            task.joints[0]]], rtol=1e-12, atol=1e-12)


def test_constraints_are_the_clis_export(tmp_path, reference_plan):
    import json

    c = reference_plan.constraints()
    cli("plan", "--export-constraints", tmp_path / "c.json")
    doc = json.loads((tmp_path / "c.json").read_text())
    k = doc["k"]
    assert c["a"].shape == (len(doc["s"]), k) and c["e"].shape == (len(doc["s"]), k, 0)
    for name in ("a", "b", "c", "d", "lo", "hi"):
        assert np.array_equal(c[name].ravel(), np.array(doc[name])), name
    assert [(l["arm"], l["joint"], l["kind"]) for l in c["labels"]] == [
        (l["arm"], l["joint"], l["kind"]) for l in doc["labels"]
    ]
    # The plan keeps them: at the plan's own (s, ṡ, s̈), every row within its bounds.
    smp = reference_plan.sample()
    s, sd, sdd = smp["s"], smp["sd"], smp["sdd"]
    tau = np.hstack([a["tau"] for a in smp["arms"]])
    i = np.clip(np.searchsorted(c["s"], s) - 1, 0, len(c["s"]) - 2)
    w = ((s - c["s"][i]) / (c["s"][i + 1] - c["s"][i]))[:, None]
    lerp = lambda x: (1 - w) * x[i] + w * x[i + 1]
    row = lerp(c["a"]) * sdd[:, None] + lerp(c["b"]) * sd[:, None] ** 2 + lerp(c["c"]) + lerp(c["d"]) * sd[:, None]
    # Linear interpolation between nodes h = 1e-3 apart: O(h²) off.
    assert np.abs(row - tau).max() < 5e-5 * np.abs(tau).max()


def test_errors_carry_the_clis_messages(tmp_path):
    assert issubclass(cotopp.ScriptError, cotopp.Error) and issubclass(cotopp.PlanError, cotopp.Error)
    bad = tmp_path / "bad.rhai"
    bad.write_text('let t = task("x");\nt.object = sphere(-1.0, 0.1);\nt\n')
    with pytest.raises(cotopp.ScriptError) as e:
        cotopp.load(bad)
    said = cli("plan", bad, check=False)
    assert said.returncode != 0 and said.stderr.strip() == f"error: {e.value}"
    assert f"{bad}:2:" in str(e.value)
    with pytest.raises(cotopp.ScriptError, match=r"parameter 'mas' set but the script does not read it"):
        cotopp.load(SCRIPTS / "paper1989.rhai", params={"mas": 2.0})
    with pytest.raises(cotopp.ScriptError, match=r"parameter 'mass' must be a number like its default 1.0"):
        cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": True})
    with pytest.raises(TypeError, match="parameter 'mass' must be a float, int, bool or str"):
        cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": [1.0]})
    with pytest.raises(ValueError, match="must be finite"):
        cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": float("nan")})
    with pytest.raises(ValueError, match="'ma ss' is not a parameter name"):
        cotopp.load(SCRIPTS / "paper1989.rhai", params={"ma ss": 1.0})
    with pytest.raises(cotopp.ScriptError, match="cannot read"):
        cotopp.load(tmp_path / "missing.rhai")
    task = cotopp.reference()
    with pytest.raises(cotopp.PlanError) as e:
        cotopp.plan(task, grid=1)
    assert cli("plan", "--grid", "1", check=False).stderr.strip() == f"error: {e.value}"
    with pytest.raises(ValueError, match=r'unknown solver "fast" \(expected phase-plane or reachability\)'):
        cotopp.plan(task, solver="fast")
    with pytest.raises(ValueError, match="unknown load sharing"):
        cotopp.plan(task, load_sharing="even")
    for call in (lambda: cotopp.plan(task, gird=500), lambda: cotopp.plan_many([task], gird=500),
                 lambda: cotopp.sweep(SCRIPTS / "paper1989.rhai", gird=500)):
        with pytest.raises(TypeError, match=r"unknown option 'gird' \(the options are grid, solver"):
            call()
    for bad, says in [({"grid": -1}, "grid must be an integer ≥ 0, got -1"), ({"grid": 1.5}, "grid must be an integer"),
                      ({"solver": 3}, "solver must be a str, got 3"), ({"torque_scale": "x"}, "torque_scale must be a number"),
                      ({"friction": "yes"}, "friction must be True, False or None")]:
        with pytest.raises(TypeError, match=says):
            cotopp.plan(task, **bad)
    p = cotopp.plan(task, grid=200)
    with pytest.raises(ValueError, match=r"times must be ascending: times\[0\] = 0.2 > times\[1\] = 0.1"):
        p.sample(np.array([0.2, 0.1]))
    with pytest.raises(ValueError, match="not finite"):
        p.sample(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="times must be one-dimensional"):
        p.sample(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="1000001 times is more than a plan is sampled at at once"):
        p.sample(np.zeros(1_000_001))
    # Any array-like: a list, float32, a strided view, all the same instants.
    t = np.linspace(0.0, p.duration, 9)
    for same in (list(t), np.repeat(t, 2)[::2]):
        assert np.array_equal(p.sample(same)["s"], p.sample(t)["s"])
    t32 = t.astype(np.float32)
    assert np.array_equal(p.sample(t32)["s"], p.sample(t32.astype(np.float64))["s"])
    with pytest.raises(ValueError, match="more than plan_many may use"):
        cotopp.plan_many([task], threads=10**6)
    with pytest.raises(cotopp.PlanError, match=r"the sample interval must be > 0 and finite, got 0 \(dt\)"):
        p.sample(dt=0.0)
    with pytest.raises(cotopp.PlanError, match=r"\(torque_scale\)"):
        cotopp.plan(task, torque_scale=-1.0)
    with pytest.raises(cotopp.PlanError, match="cannot write"):
        p.to_csv(tmp_path / "no" / "such" / "folder.csv")


def test_a_script_cannot_exhaust_the_interpreters_memory(tmp_path):
    # 10 000 map entries each holding a copy of a 100 000-element array: ~16 GB
    # unchecked; the sandbox stops it at its budget, as in the CLI.
    mem = tmp_path / "mem.rhai"
    mem.write_text('let m = #{}; let b = []; b.pad(99999, 1.0); for i in 0..9999 { m["k" + i] = b; }\nm\n')
    with pytest.raises(cotopp.ScriptError, match="memory budget of 1024 MiB"):
        cotopp.load(mem)


def test_a_scripts_print_reaches_sys_stderr(tmp_path, capsys):
    src = (SCRIPTS / "paper1989.rhai").read_text()
    noisy = tmp_path / "noisy.rhai"
    noisy.write_text('print("loading");\n' + src.replace("t.path = |s| #{", 't.path = |s| { if s < 1e-12 { print("at the start") } #{')
                     .replace("rotation: rot_z(PI() * s / 6.0),\n};", "rotation: rot_z(PI() * s / 6.0),\n}};"))
    task = cotopp.load(noisy)
    assert capsys.readouterr().err == "[script] loading\n"
    # The path prints from the pool's threads, which take the GIL for it.
    cotopp.plan_many([task, task], grid=100, threads=2)
    err = capsys.readouterr().err
    assert err and set(err.splitlines()) == {"[script] at the start"}


def test_parameters_take_their_defaults_type():
    t = cotopp.load(SCRIPTS / "paper1989.rhai")
    assert t.params == {"mass": 1.0, "base_y": 1.0} == t.defaults
    heavy = cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": 3})
    assert heavy.params["mass"] == 3.0 and isinstance(heavy.params["mass"], float)
    assert heavy.defaults["mass"] == 1.0
    assert cotopp.plan(heavy).duration > cotopp.plan(t).duration
    # The script's default plans the reference task itself.
    assert cotopp.plan(t).duration == pytest.approx(REFERENCE_T, abs=1e-9)


def test_plan_many_equals_one_by_one_and_reports_failures_in_place():
    ok = cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": 1.5})
    unreachable = cotopp.load(SCRIPTS / "paper1989.rhai", params={"base_y": 1.1})
    tasks = [cotopp.reference(), ok, cotopp.reference(six_joint=True)]
    one_by_one = [cotopp.plan(t, grid=300).duration for t in tasks]
    for threads in (1, 2, None):
        many = cotopp.plan_many(tasks, threads=threads, grid=300)
        assert [p.duration for p in many] == one_by_one
    mixed = cotopp.plan_many([ok, unreachable, ok], return_exceptions=True, grid=300)
    assert isinstance(mixed[0], cotopp.Plan) and isinstance(mixed[2], cotopp.Plan)
    assert isinstance(mixed[1], cotopp.PlanError) and "no inverse-kinematics solution" in str(mixed[1])
    with pytest.raises(cotopp.PlanError, match=r"task 1 \('paper1989'\): arm 2 at s = 0"):
        cotopp.plan_many([ok, unreachable], grid=300)


def test_planning_releases_the_gil():
    # While plans run in one thread, this one keeps running Python. Were the GIL
    # held, it would get at most the one switch interval before the planning thread
    # took the GIL back; released, it runs the whole time (≈ 100 intervals).
    import sys
    import time

    task = cotopp.reference()
    per_interval, end = 0, time.perf_counter() + sys.getswitchinterval()
    while time.perf_counter() < end:
        per_interval += 1
    started, done = threading.Event(), threading.Event()

    def plans():
        started.set()
        cotopp.plan_many([task] * 100, threads=1)
        done.set()

    th = threading.Thread(target=plans)
    th.start()
    started.wait()
    ticks = 0
    while not done.is_set():
        time.perf_counter()
        ticks += 1
    th.join()
    assert ticks > 10 * per_interval


def test_sweep_equals_the_clis_table(tmp_path):
    axes = {"mass": "0.5:2:0.5", "base_y": [0.95, 1.0, 1.1]}
    rows = cotopp.sweep(SCRIPTS / "paper1989.rhai", axes=axes, grid=300)
    assert len(rows) == 12 and list(rows[0])[:2] == ["mass", "base_y"]
    cli("sweep", "scripts/paper1989.rhai", "--set", "mass=0.5:2:0.5", "--set", "base_y=0.95,1.0,1.1",
        "--grid", "300", "--csv", tmp_path / "sweep.csv")
    with open(tmp_path / "sweep.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows)
    for r, c in zip(rows, table):
        assert float(c["mass"]) == r["mass"] and float(c["base_y"]) == r["base_y"]
        if r["error"] is None:
            assert float(c["T_s"]) == pytest.approx(r["T"], abs=1e-12)
            assert c["saturated"] == "; ".join(r["saturated"])
            assert float(c["peak_grasp_force_N"]) == pytest.approx(r["peak_grasp_force"], abs=1e-6)
        else:
            assert c["error"] == r["error"] and c["T_s"] == ""
    assert sum(r["error"] is not None for r in rows) == 4  # base_y = 1.1 is out of reach
    # Each row is the plan of its point.
    one = cotopp.plan(cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": 1.5, "base_y": 0.95}), grid=300)
    assert rows[6]["T"] == one.duration
    # The points of a batch give the same rows.
    points = cotopp.sweep_points(axes)
    assert points[1] == {"mass": 0.5, "base_y": 1.0}
    batch = cotopp.sweep(SCRIPTS / "paper1989.rhai", points=points[3:7], grid=300)
    assert [r["T"] for r in batch] == [r["T"] for r in rows[3:7]]


def test_tasks_pickle_as_how_they_were_made(tmp_path, monkeypatch):
    import pickle

    t = cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": 2.0})
    monkeypatch.chdir(tmp_path)  # a relative script path would not survive this
    again = pickle.loads(pickle.dumps(t))
    assert again.params == t.params and again.script == t.script
    assert cotopp.plan(again, grid=200).duration == cotopp.plan(t, grid=200).duration
    six = pickle.loads(pickle.dumps(cotopp.reference(six_joint=True)))
    assert six.joints == [[1, 2, 3, 4, 5, 6]] * 2


def test_plans_pickle_as_their_task_and_options_and_come_back_the_same():
    import pickle

    t = cotopp.load(SCRIPTS / "paper1989.rhai", params={"mass": 2.0})
    p = cotopp.plan(t, grid=300, friction=True, load_sharing="optimal")
    again = pickle.loads(pickle.dumps(p))
    assert again.duration == p.duration and again.grid == p.grid
    a, b = p.sample(dt=0.01), again.sample(dt=0.01)
    def same(x, y):  # arrays, lists of them and dicts of them (the arms), to the bit
        if isinstance(x, dict):
            return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
        if isinstance(x, list):
            return len(x) == len(y) and all(map(same, x, y))
        return np.array_equal(x, y)

    assert same(a, b)
    # The options came along: without them the plan differs.
    assert cotopp.plan(t, grid=300).duration != p.duration
    many = cotopp.plan_many([cotopp.reference(), t], grid=200)
    assert [q.duration for q in pickle.loads(pickle.dumps(many))] == [q.duration for q in many]


def test_a_python_sweep_writes_the_clis_table(tmp_path):
    axes = {"mass": [1.0, 2.0], "base_y": [1.0, 1.1]}
    cotopp.sweep(SCRIPTS / "paper1989.rhai", axes=axes, grid=200, csv=tmp_path / "py.csv")
    cli("sweep", "scripts/paper1989.rhai", "--set", "mass=1.0,2.0", "--set", "base_y=1.0,1.1", "--grid", "200",
        "--csv", tmp_path / "cli.csv")
    strip = lambda rows: [{k: v for k, v in r.items() if k != "plan_ms"} for r in rows]
    tables = [list(csv.DictReader(open(tmp_path / f, newline=""))) for f in ("py.csv", "cli.csv")]
    assert len(tables[0]) == 4 and strip(tables[0]) == strip(tables[1])


def test_sweep_refuses_bad_axes():
    with pytest.raises(cotopp.SweepError, match="step must be > 0"):
        cotopp.sweep_points({"mass": "1:2:0"})
    with pytest.raises(cotopp.SweepError, match="runs backwards"):
        cotopp.sweep_points({"mass": "2:1:0.5"})
    with pytest.raises(cotopp.SweepError, match=r"1002001 points, more than 100000 \(pass --yes"):
        cotopp.sweep_points({"a": "0:1000:1", "b": "0:1:0.001"})
    with pytest.raises(cotopp.SweepError, match=r"121 points, more than 100 "):
        cotopp.sweep_points({"a": "0:10:1", "b": "0:1:0.1"}, cap=100)
    assert len(cotopp.sweep_points({"a": "0:10:1", "b": "0:1:0.1"}, cap=121)) == 121
    # friction=True / False forces it on / off, None leaves each script's own.
    on = cotopp.sweep(SCRIPTS / "paper1989.rhai", axes={"mass": [1.0]}, grid=200, friction=True)[0]["T"]
    off = cotopp.sweep(SCRIPTS / "paper1989.rhai", axes={"mass": [1.0]}, grid=200, friction=False)[0]["T"]
    assert on == cotopp.plan(cotopp.load(SCRIPTS / "paper1989.rhai"), grid=200, friction=True).duration > off
    rows = cotopp.sweep(SCRIPTS / "paper1989.rhai", axes={"mas": [1.0]}, grid=100)
    assert "parameter 'mas' set but the script does not read it" in rows[0]["error"]


def test_docstrings_are_written_for_python():
    # help(cotopp.plan) lists the options; no docstring carries rustdoc's markup (an
    # escaped "\[s]", a link "[`parse_options`]" to a function Python has not got).
    names = ("load", "plan", "plan_many", "reference", "sweep", "sweep_points")
    docs = {n: getattr(cotopp, n).__doc__ or "" for n in names}
    for cls in (cotopp.Plan, cotopp.Task):
        docs[cls.__name__] = cls.__doc__ or ""
        for m in dir(cls):
            if not m.startswith("_"):
                docs[f"{cls.__name__}.{m}"] = getattr(cls, m).__doc__ or ""
    for name, doc in docs.items():
        assert doc.strip(), f"{name} has no docstring"
        assert "\\[" not in doc and "[`" not in doc, f"{name}: {doc!r}"
    for option in ("grid", "solver", "load_sharing", "torque_scale", "velocity_scale", "acceleration_scale", "friction"):
        assert option in docs["plan"], option


def test_friction_asked_of_a_task_without_any_warns_that_it_changes_nothing():
    # The URDF PUMA has no motor friction (URDF has none): friction=True planned it
    # without a word, as if friction had been taken into account.
    import warnings

    bare = cotopp.load(SCRIPTS / "paper1989-urdf.rhai")
    with pytest.warns(UserWarning, match="no joint of this task has any"):
        p = cotopp.plan(bare, grid=200, friction=True)
    assert p.duration == cotopp.plan(bare, grid=200).duration
    with pytest.warns(UserWarning, match="tasks 1: friction is on"):
        cotopp.plan_many([cotopp.reference(), bare], grid=200, friction=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cotopp.plan(cotopp.load(SCRIPTS / "paper1989.rhai"), grid=200, friction=True)
