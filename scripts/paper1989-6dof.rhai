// The six-joint variant of the reference task (docs/reference-task.md) (the paper's theory): all six PUMA 560 joints
// move and each arm holds the sphere rigidly, applying a force and a moment.

import "lib/paper" as paper;

let t = task("paper1989-6dof");
t.object = sphere(1.0, 0.15);

// The tool's approach axis points forward and down in the object frame.
let r_o = paper::tool_rotation();
t.add_arm(#{
    robot: puma560(),
    base: [0.0, 0.0, 0.0],
    seed: deg([70, -9, -196, 52, 57, -152]),
    grasp: rigid_grasp(paper::GRASP_1, r_o),
});
t.add_arm(#{
    robot: puma560(),
    base: paper::BASE_2,
    seed: deg([-60, -19, -114, 66, -42, 70]),
    grasp: rigid_grasp(paper::GRASP_2, r_o),
});

// Eq. 28 (the same path as paper1989.rhai).
t.path = |s| #{
    position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22],
    rotation: rot_z(PI() * s / 6.0),
};
t
