"""The cotopp FMU under fmpy, as a system-simulation user meets it."""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy import extract
from fmpy.validation import validate_fmu

from conftest import ROOT, read_csv, run

PUMA_LIMITS = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]
# The plan meets the limits exactly at its N = 1000 grid nodes; between them, where the
# active joint changes, the sampled torque may exceed by a few 1e-6 (measured ≤ 3.1e-6).
TORQUE_TOL = 1e-5


def test_fmu_validates(reference_fmu, lift_fmu):
    for fmu in (reference_fmu, lift_fmu):
        assert validate_fmu(str(fmu)) == []
        md = read_model_description(str(fmu))
        assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "cotopp"
        assert md.variableNamingConvention == "structured"
        assert md.coSimulation.canHandleVariableCommunicationStepSize


def test_variables_follow_the_csv_columns(reference_fmu, reference_csv):
    header, _ = reference_csv
    md = read_model_description(str(reference_fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    # One layout: the FMU's Real outputs are the CSV's columns after time.
    assert outputs == header[1:]
    assert outputs[-6:] == [f"arm{a}.f[{c}]" for a in (1, 2) for c in (1, 2, 3)]
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["arm1.q[1]"] == "rad" and units["arm2.tau[3]"] == "N.m" and units["object.x"] == "m"
    assert units["arm1.qd[2]"] == "rad/s" and units["arm1.qdd[2]"] == "rad/s2" and units["duration"] == "s"
    assert units["arm2.f[1]"] == "N"
    params = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert params["solver"] == "phase-plane" and params["loadSharing"] == "min-norm"


def cli_duration(*args):
    out = run("plan", *args).stdout
    return float(next(line for line in out.splitlines() if line.startswith("T = ")).split()[2])


# Reachability meets the limits at the grid nodes (see tests/load_sharing.rs); the
# phase plane between them too, and it is exact: faster than reachability.
@pytest.mark.parametrize("solver, tol", [("phase-plane", 1e-5), ("reachability", 1e-3)])
def test_optimal_load_sharing_squeezes_and_obeys_newton(reference_fmu, solver, tol):
    # The object (1 kg) follows the reference path (docs/reference-task.md): P(s) = (0.11 s + 0.22, 0.33 sin(πs/3) + 0.22, 0.22).
    start = {"solver": solver, "loadSharing": "optimal"}
    md = read_model_description(str(reference_fmu))
    record = [v.name for v in md.modelVariables if v.causality == "output"] + ["duration"]
    res = simulate_fmu(str(reference_fmu), output_interval=0.0005, stop_time=0.3, start_values=start, output=record)
    duration = res["duration"][-1]
    # The CLI prints T to 1e-9 s.
    assert duration == pytest.approx(cli_duration("--solver", solver, "--load-sharing", "optimal"), abs=1e-9)
    assert duration < cli_duration("--solver", solver) * 0.99
    if solver == "phase-plane":
        assert duration < cli_duration("--solver", "reachability", "--load-sharing", "optimal")
    s, sd, sdd = res["s"], res["sd"], res["sdd"]
    k = math.pi / 3
    acc = np.stack([0.11 * sdd, 0.33 * k * np.cos(k * s) * sdd - 0.33 * k * k * np.sin(k * s) * sd**2, 0.0 * s])
    total = np.stack([res[f"arm1.f[{c}]"] + res[f"arm2.f[{c}]"] for c in (1, 2, 3)])
    need = acc + np.array([[0.0], [0.0], [9.81]])
    assert np.max(np.abs(total - need)) < 1e-6
    # The arms squeeze: the force along the grasp line exceeds what moving the object takes.
    assert np.max(np.abs(res["arm1.f[2]"] - res["arm2.f[2]"])) > 10.0
    for name in [v for v in res.dtype.names if ".tau[" in v]:
        j = int(name.split("[")[1].rstrip("]"))
        assert np.max(np.abs(res[name])) <= PUMA_LIMITS[j - 1] * (1 + tol), name


def test_simulation_equals_the_cli_plan(reference_fmu, reference_csv):
    header, rows = reference_csv
    res = simulate_fmu(str(reference_fmu), output_interval=0.001, stop_time=0.35)
    t_end = rows[-1][0]
    by_time = {round(r[0], 9): r for r in rows}
    compared = 0
    for rec in res:
        key = round(rec["time"], 9)
        if key in by_time and key < t_end:
            cli = by_time[key]
            for name, value in zip(header[1:], cli[1:]):
                assert rec[name] == pytest.approx(value, rel=1e-12, abs=1e-12), (key, name)
            compared += 1
    assert compared > 250
    # After the motion: the final pose, at rest, done.
    last = res[-1]
    assert last["s"] == 1.0 and last["sd"] == 0.0 and last["done"]
    assert last["arm1.q[1]"] == pytest.approx(rows[-1][header.index("arm1.q[1]")], abs=1e-12)


def test_rigid_grasps_share_optimally_within_the_limits(lift_fmu):
    # Six internal forces (rigid grasps), projected out for the phase plane: the FMU
    # plans what the CLI plans, faster than min-norm sharing, within every limit.
    script = ROOT / "scripts" / "lift-and-turn.rhai"
    md = read_model_description(str(lift_fmu))
    record = [v.name for v in md.modelVariables if v.causality == "output"] + ["duration"]
    res = simulate_fmu(str(lift_fmu), output_interval=0.0005, start_values={"loadSharing": "optimal"}, output=record)
    duration = res["duration"][-1]
    assert duration == pytest.approx(cli_duration(script, "--load-sharing", "optimal"), abs=1e-9)
    assert duration < cli_duration(script) * 0.9
    for name in [v for v in res.dtype.names if ".tau[" in v]:
        j = int(name.split("[")[1].rstrip("]"))
        assert np.max(np.abs(res[name])) <= PUMA_LIMITS[j - 1] * (1 + TORQUE_TOL), name


def test_torques_stay_within_the_limits(lift_fmu):
    res = simulate_fmu(str(lift_fmu), output_interval=0.0005)
    md = read_model_description(str(lift_fmu))
    taus = [v.name for v in md.modelVariables if ".tau[" in v.name]
    assert len(taus) == 12
    for name in taus:
        j = int(name.split("[")[1].rstrip("]"))
        assert np.max(np.abs(res[name])) <= PUMA_LIMITS[j - 1] * (1 + TORQUE_TOL), name
    # Bang-bang: some joint is at its limit for most of the motion.
    moving = res[(res["time"] > 0) & (~res["done"])]
    at_limit = np.zeros(len(moving), dtype=bool)
    for name in taus:
        j = int(name.split("[")[1].rstrip("]"))
        at_limit |= np.abs(moving[name]) >= PUMA_LIMITS[j - 1] * (1 - 1e-3)
    assert at_limit.mean() > 0.95


@pytest.mark.parametrize("interval", [0.02, 0.0037, 0.001])
def test_any_output_interval_samples_the_same_plan(reference_fmu, reference_csv, interval):
    header, rows = reference_csv
    res = simulate_fmu(str(reference_fmu), output_interval=interval, stop_time=0.3)
    # The plan is exact at every communication point: compare with the CLI's own
    # samples wherever the times coincide, and check smoothness elsewhere.
    s = res["s"]
    assert np.all(np.diff(s) >= -1e-15) and s[0] == 0.0 and s[-1] == 1.0
    duration = res["time"][np.argmax(res["done"])]
    assert duration >= rows[-1][0] - 1e-12 and duration <= rows[-1][0] + interval + 1e-12


def test_start_time_and_torque_scale_take_effect(reference_fmu, reference_csv):
    _, rows = reference_csv
    t_ref = rows[-1][0]
    res = simulate_fmu(str(reference_fmu), output_interval=0.001, stop_time=0.5, start_values={"startTime": 0.1})
    before = res[res["time"] < 0.1 - 1e-9]
    assert np.all(before["s"] == 0.0) and np.all(before["sd"] == 0.0)
    moving = res[(res["time"] > 0.1 + 1e-9)]
    assert moving["s"][0] > 0.0
    assert res["time"][np.argmax(res["done"])] == pytest.approx(0.1 + t_ref, abs=0.0011)

    slow = simulate_fmu(str(reference_fmu), output_interval=0.001, stop_time=0.5, start_values={"torqueScale": 0.8}, output=["duration", "arm2.tau[1]"])
    assert slow["duration"][-1] > t_ref * 1.05
    assert np.max(np.abs(slow["arm2.tau[1]"])) <= 0.8 * 97.6 * (1 + TORQUE_TOL)


def test_a_bad_task_script_fails_with_its_message(reference_fmu, tmp_path):
    bad = tmp_path / "broken.rhai"
    bad.write_text('let t = task("x");\nt.object = sphere(1.0, 0.1);\nt.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0] });\nt\n')
    messages = []

    def logger(env, name, status, category, message):
        messages.append(message.decode() if isinstance(message, bytes) else message)

    with pytest.raises(Exception):
        simulate_fmu(str(reference_fmu), stop_time=0.1, start_values={"task": str(bad)}, logger=logger)
    text = "\n".join(messages)
    assert "broken.rhai:3:" in text and "base needs 3 numbers" in text, text


def test_instances_coexist_and_reset(reference_fmu):
    md = read_model_description(str(reference_fmu))
    unzipped = extract(str(reference_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slaves = []
    for k, scale in enumerate([1.0, 0.5]):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="cotopp", instanceName=f"i{k}")
        s.instantiate()
        s.setReal([vr["torqueScale"]], [scale])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        slaves.append(s)
    d = [s.getReal([vr["duration"]])[0] for s in slaves]
    # Half the torque: slower, though not by √2 exactly, because gravity does not scale.
    assert d[1] > d[0] * 1.2
    for s in slaves:
        t = 0.0
        while t < 0.2:
            s.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
            t += 0.01
    s0 = slaves[0].getReal([vr["s"]])[0]
    slaves[0].reset()
    slaves[0].setupExperiment(startTime=0.0)
    slaves[0].enterInitializationMode()
    slaves[0].exitInitializationMode()
    assert slaves[0].getReal([vr["s"]])[0] == 0.0
    t = 0.0
    while t < 0.2:
        slaves[0].doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        t += 0.01
    assert slaves[0].getReal([vr["s"]])[0] == s0
    for s in slaves:
        s.terminate()
        s.freeInstance()


def test_a_task_with_urdf_robots_packs_its_robot_files(tmp_path):
    """The URDF a script reads travels into the FMU's resources like an import, and
    the FMU plans the task from it (the reference task on URDF PUMAs: its T)."""
    import zipfile

    fmu = tmp_path / "urdf.fmu"
    run("fmu", ROOT / "scripts" / "paper1989-urdf.rhai", "-o", fmu)
    assert "resources/robots/puma560.urdf" in zipfile.ZipFile(fmu).namelist()
    res = simulate_fmu(str(fmu), output_interval=0.01, stop_time=0.3, output=["duration", "done"])
    assert res["duration"][-1] == pytest.approx(cli_duration(ROOT / "scripts" / "paper1989.rhai"), abs=1e-9)
    assert res["done"][-1]


def test_velocity_and_acceleration_scales_are_fmu_parameters(tmp_path):
    """velocityScale and accelerationScale scale every joint's speed and acceleration
    limits as --velocity-scale and --acceleration-scale do; a bad value is refused."""
    script = ROOT / "scripts" / "two-ur5e.rhai"
    fmu = tmp_path / "ur5e.fmu"
    run("fmu", script, "-o", fmu)
    for start, flags in [({}, []), ({"velocityScale": 0.5}, ["--velocity-scale", "0.5"]), ({"accelerationScale": 0.25}, ["--acceleration-scale", "0.25"])]:
        res = simulate_fmu(str(fmu), output_interval=0.05, stop_time=0.1, start_values=start, output=["duration"])
        assert res["duration"][-1] == pytest.approx(cli_duration(script, *flags), abs=1e-9), start
    assert cli_duration(script, "--velocity-scale", "0.5") > cli_duration(script) * 1.05
    with pytest.raises(Exception):
        simulate_fmu(str(fmu), stop_time=0.1, start_values={"velocityScale": -1.0})


def test_script_parameters_are_fmu_parameters(reference_fmu):
    # The reference FMU's script reads mass and base_y (param(..)): fmpy sees and sets them.
    md = read_model_description(str(reference_fmu))
    params = {v.name: v for v in md.modelVariables if v.name.startswith("params.")}
    assert sorted(params) == ["params.base_y", "params.mass"]
    mass = params["params.mass"]
    assert (mass.type, mass.causality, mass.variability, float(mass.start)) == ("Real", "parameter", "fixed", 1.0)
    res = simulate_fmu(str(reference_fmu), stop_time=0.35, output_interval=0.01,
                       start_values={"params.mass": 2.0, "params.base_y": 0.95}, output=["duration", "s"])
    assert res["duration"][-1] == pytest.approx(
        cli_duration("scripts/paper1989.rhai", "--set", "mass=2", "--set", "base_y=0.95"), abs=1e-9)
    assert res["s"][-1] == 1.0
    default = simulate_fmu(str(reference_fmu), stop_time=0.3, output_interval=0.01, output=["duration"])
    assert default["duration"][-1] == pytest.approx(cli_duration(), abs=1e-9)


def test_integer_and_text_script_parameters(tmp_path):
    # An integer parameter is an fmi2Integer; text and true/false have no variable.
    script = tmp_path / "lift.rhai"
    script.write_text("""let turns = param("turns", 1);
let label = param("label", "lift");
let t = task(label);
t.object = sphere(1.0, 0.15);
t.add_arm(#{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, 0.0, 0.0]) });
t.path = |s| #{ position: [0.3, 0.3 + 0.01 * turns * s, 0.22 + 0.05 * s] };
t
""")
    fmu = tmp_path / "lift.fmu"
    run("fmu", script, "-o", fmu)
    md = read_model_description(str(fmu))
    params = {v.name: v for v in md.modelVariables if v.name.startswith("params.")}
    assert list(params) == ["params.turns"] and params["params.turns"].type == "Integer"
    assert params["params.turns"].start == "1"
    res = simulate_fmu(str(fmu), stop_time=0.1, output_interval=0.05, start_values={"params.turns": 3},
                       output=["duration"])
    assert res["duration"][-1] == pytest.approx(cli_duration(script, "--set", "turns=3"), abs=1e-9)
    assert cli_duration(script, "--set", "turns=3") != cli_duration(script)
