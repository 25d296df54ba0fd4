// Three three-joint PUMA 560 arms carry the reference task's sphere along its path
// (docs/reference-task.md): a third arm, across the object from the first two, holds
// it at a third point. Three point grasps leave three internal forces (9 grasp-force
// components, 6 for the object's wrench); `--load-sharing optimal` chooses them.

let t = task("three-arms");
t.object = sphere(1.0, 0.15);
t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 0.0, 0.0], seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });
t.add_arm(#{ robot: puma560_3dof(), base: [0.7, 0.6, 0.0], seed: deg([-150, -20, -150]), grasp: point_grasp([0.06, 0.0, 0.0]) });
t.path = |s| #{
    position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22],
    rotation: rot_z(PI() * s / 6.0),
};
t
