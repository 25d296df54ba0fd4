"""URDF robots as cotopp reads them, against Pinocchio (`pin` from PyPI) reading the
same files: the robots of the `example-robot-data` package (Panda, UR5, both of
Baxter's arms) give the same forward kinematics, Jacobian and inverse dynamics at
random states."""

import json
import pathlib
import sysconfig

import numpy as np
import pinocchio as pin
import pytest

from conftest import run

ROBOTS = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"

CHAINS = [
    ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
    ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    ("baxter_description/urdf/baxter.urdf", "base", "left_gripper"),
    ("baxter_description/urdf/baxter.urdf", "base", "right_gripper"),
]


def reduced(urdf, base, tip):
    """Pinocchio's model of the chain from `base` to `tip`: every other joint locked
    at zero (their links ride along, as cotopp's chain carries them)."""
    full = pin.buildModelFromUrdf(str(urdf))
    tip_joint = full.frames[full.getFrameId(tip)].parentJoint
    base_joint = full.frames[full.getFrameId(base)].parentJoint
    chain = []
    j = tip_joint
    while j != base_joint and j != 0:
        chain.append(j)
        j = full.parents[j]
    assert j == base_joint, "base is not above tip"
    lock = [j for j in range(1, full.njoints) if j not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    assert model.nq == model.nv == len(chain), "only one-dof joints on the chain"
    return model


@pytest.mark.parametrize("file,base,tip", CHAINS)
def test_urdf_chains_match_pinocchio(file, base, tip, tmp_path):
    compare(ROBOTS / file, base, tip, ["robot", ROBOTS / file, "--base", base, "--tip", tip], tmp_path)


def test_the_panda_preset_is_example_robot_datas_panda(tmp_path):
    """cotopp's built-in Panda (its numbers typed in from the sources it cites) is
    Pinocchio's reading of example-robot-data's Panda URDF without its hand, to the
    flange (the preset is the arm alone)."""
    import xml.etree.ElementTree as ET

    doc = ET.parse(ROBOTS / CHAINS[0][0])
    root = doc.getroot()
    hand = {"panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"}
    for e in list(root):
        if (e.tag == "link" and e.get("name") in hand) or (e.tag == "joint" and e.find("child").get("link") in hand):
            root.remove(e)
    arm = tmp_path / "panda_arm.urdf"
    doc.write(arm)
    compare(arm, "panda_link0", "panda_link8", ["robot", "panda"], tmp_path)


def compare(urdf, base, tip, command, tmp_path):
    """cotopp's `command` (a `cotopp robot …`) against Pinocchio on `urdf`'s chain."""
    model = reduced(urdf, base, tip)
    data = model.createData()
    n = model.nq
    rng = np.random.default_rng(20261217)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    states = []
    for _ in range(8):
        q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        states.append((q, rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)))
    bf, tf = model.getFrameId(base), model.getFrameId(tip)
    # cotopp's base frame is the base link's: gravity and results in its axes.
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    base_pose = data.oMf[bf].copy()
    rb = base_pose.rotation
    g_base = rb.T @ model.gravity.linear
    spec = tmp_path / "states.json"
    spec.write_text(json.dumps([{"q": list(q), "qd": list(v), "qdd": list(a), "gravity": list(g_base)} for q, v, a in states]))
    got = json.loads(run(*command, "--states", spec).stdout)
    for (q, v, a), c in zip(states, got):
        pin.framesForwardKinematics(model, data, q)
        rel = base_pose.inverse() * data.oMf[tf]
        assert np.allclose(c["position"], rel.translation, rtol=0, atol=1e-12)
        assert np.allclose(c["rotation"], rel.rotation, rtol=0, atol=1e-12)
        jac = pin.computeFrameJacobian(model, data, q, tf, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        jac = np.vstack([rb.T @ jac[:3], rb.T @ jac[3:]])
        assert np.allclose(c["jacobian"], jac, rtol=0, atol=1e-12)
        tau = pin.rnea(model, data, q, v, a)
        assert np.allclose(c["tau"], tau, rtol=1e-10, atol=1e-10 * (1 + np.max(np.abs(tau)))), (c["tau"], tau)


def test_a_urdf_chain_is_described_with_its_limits():
    out = run("robot", ROBOTS / "panda_description/urdf/panda.urdf", "--base", "panda_link0", "--tip", "panda_hand").stdout
    assert out.startswith("robot 'panda': 7 joints") and "joint 4: revolute, q ∈ [-3.0718, -0.0698], torque ≤ 87, speed ≤ 2.175" in out
    bad = run("robot", ROBOTS / "panda_description/urdf/panda.urdf", "--base", "panda_link0", "--tip", "nowhere", check=False)
    assert bad.returncode != 0 and "there is no link 'nowhere'" in bad.stderr


def test_baxters_own_two_arms_carry_a_box(tmp_path):
    """A dual-arm task on Baxter's two seven-joint arms, read from example-robot-data's
    URDF: both grippers hold a 1.2 m bar at its ends (rigid grasps, so each arm
    follows the redundancy rule), lift it 0.1 m while moving it 0.05 m; it plans and
    passes the audit (the CLI refuses a plan that does not), within Baxter's own
    torque and speed limits."""
    import shutil

    urdf = tmp_path / "baxter.urdf"
    shutil.copy(ROBOTS / "baxter_description/urdf/baxter.urdf", urdf)
    pose = {"left": [-0.3, -0.2, 0.0, 1.8, 0.0, 0.0, 0.0], "right": [0.3, -0.2, 0.0, 1.8, 0.0, 0.0, 0.0]}
    grippers = {}
    for side, q in pose.items():
        spec = tmp_path / f"{side}.json"
        spec.write_text(json.dumps([{"q": q}]))
        out = run("robot", urdf, "--base", "base", "--tip", f"{side}_gripper", "--states", spec).stdout
        grippers[side] = json.loads(out)[0]
    centre = (np.array(grippers["left"]["position"]) + np.array(grippers["right"]["position"])) / 2
    arms = ""
    for side, q in pose.items():
        g = [float(v) for v in np.array(grippers[side]["position"]) - centre]
        rot = grippers[side]["rotation"]
        arms += (
            f't.add_arm(#{{ robot: urdf("baxter.urdf", #{{ base: "base", tip: "{side}_gripper" }}), seed: {q}, '
            f"grasp: rigid_grasp({g}, matrix({rot})) }});\n"
        )
    c = [float(v) for v in centre]
    end = [float(v) for v in centre + [0.05, 0.0, 0.1]]
    script = tmp_path / "baxter-bar.rhai"
    script.write_text(f'let t = task("baxter-bar");\nt.object = cuboid(1.0, [0.05, 1.2, 0.05]);\n{arms}t.path = line({c}, {end});\nt\n')
    for extra in ([], ["--load-sharing", "optimal"]):
        out = run("plan", script, *extra).stdout
        t = float(out.split("T = ")[1].split()[0])
        assert 0.05 < t < 5.0, out
        assert "saturated joints:\n  arm" in out, out
