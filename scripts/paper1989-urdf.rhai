// The reference task (docs/reference-task.md) with both PUMA 560 arms read from a
// URDF file, robots/puma560.urdf, instead of the built-in preset: it plans exactly
// like paper1989.rhai. URDF carries the links and joints; what it has no element for
// (motor inertia and gear ratio) the script adds per joint. Motor friction too would
// come from the script (`viscous`, `coulomb`): without it `--friction` adds none here.

fn puma_from_urdf() {
    urdf("robots/puma560.urdf", #{ base: "base_link", tip: "flange" })
        .motor_inertia([200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6])
        .gear([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686])
        .lock(4, 0.0).lock(5, 0.0).lock(6, 0.0)
}

let t = task("paper1989-urdf");
t.object = sphere(1.0, 0.15);
t.add_arm(#{ robot: puma_from_urdf(), base: [0.0, 0.0, 0.0], seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
t.add_arm(#{ robot: puma_from_urdf(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });
t.path = |s| #{
    position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22],
    rotation: rot_z(PI() * s / 6.0),
};
t
