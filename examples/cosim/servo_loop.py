"""A co-simulation master loop with fmpy: the cotopp planner FMU drives a servo model.

Every communication step the master reads the planner's outputs (joint reference
q, q̇, q̈ of arm 1) and hands them to a second model — here a PD servo with
acceleration feed-forward on each joint, integrated by the master — then advances
both by the same step. The planner is exact at any step size, so the servo sees
the time-optimal reference without interpolation error.

    bash tests/run.sh                       # builds target/release and .venv once
    target/release/cotopp fmu -o target/fmu/cotopp.fmu
    .venv/bin/python examples/cosim/servo_loop.py target/fmu/cotopp.fmu
"""

import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class JointServo:
    """q̈ = q̈_ref + kd·(q̇_ref − q̇) + kp·(q_ref − q) per joint (semi-implicit Euler)."""

    def __init__(self, q0, kp=400.0, kd=40.0):
        self.q = list(q0)
        self.qd = [0.0] * len(q0)
        self.kp, self.kd = kp, kd

    def step(self, dt, q_ref, qd_ref, qdd_ref):
        for j in range(len(self.q)):
            acc = qdd_ref[j] + self.kd * (qd_ref[j] - self.qd[j]) + self.kp * (q_ref[j] - self.q[j])
            self.qd[j] += acc * dt
            self.q[j] += self.qd[j] * dt


def main(fmu_path, dt=0.0005, stop=0.4):
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    planner = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="planner")
    planner.instantiate()
    planner.setupExperiment(startTime=0.0)
    planner.enterInitializationMode()
    planner.exitInitializationMode()

    joints = [n for n in vr if n.startswith("arm1.q[")]
    ref = lambda kind: planner.getReal([vr[n.replace(".q[", f".{kind}[")] for n in joints])
    servo = JointServo(ref("q"))
    worst, t = 0.0, 0.0
    while t < stop:
        q_ref, qd_ref, qdd_ref = ref("q"), ref("qd"), ref("qdd")
        servo.step(dt, q_ref, qd_ref, qdd_ref)
        planner.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        t += dt
        worst = max(worst, max(abs(a - b) for a, b in zip(servo.q, ref("q"))))
    duration = planner.getReal([vr["duration"]])[0]
    done = planner.getBoolean([vr["done"]])[0]
    planner.terminate()
    planner.freeInstance()
    print(f"planned T = {duration:.6f} s, done = {bool(done)}, worst servo tracking error = {worst:.2e} rad")
    return worst


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "target/fmu/cotopp.fmu")
