"""The co-simulation example keeps working: the servo tracks the planner's reference."""

import importlib.util

from conftest import ROOT


def test_servo_loop_tracks_the_plan(reference_fmu):
    spec = importlib.util.spec_from_file_location("servo_loop", ROOT / "examples" / "cosim" / "servo_loop.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # PD gains kp = 400, kd = 40 with feed-forward: the error stays within a few mrad.
    assert mod.main(str(reference_fmu)) < 5e-3
