// The reference task of docs/reference-task.md (Cho & Jeon 1989, eqs. 27–29): two three-joint
// PUMA 560 arms, 1.0 m apart, carry a 1 kg sphere of 0.15 m diameter along the
// paper's path, holding it at two points. `cotopp plan scripts/paper1989.rhai`.
//
// Two parameters for design studies, the paper's values by default:
// `cotopp plan scripts/paper1989.rhai --set mass=2`,
// `cotopp sweep scripts/paper1989.rhai --set mass=0.5:3:0.5 --set base_y=0.9:1.1:0.05`.
let mass = param("mass", 1.0);      // the object's mass [kg]
let base_y = param("base_y", 1.0);  // where arm 2's base is along y [m]

let t = task("paper1989");
t.object = sphere(mass, 0.15);

// Arm 1's base is the world frame; arm 2's is base_y (1.0 m) along y.
t.add_arm(#{
    robot: puma560_3dof(),
    base: [0.0, 0.0, 0.0],
    seed: deg([69, -9, -196]),
    grasp: point_grasp([0.0, -0.06, 0.0]),
});
t.add_arm(#{
    robot: puma560_3dof(),
    base: [0.0, base_y, 0.0],
    seed: deg([-60, -19, -114]),
    grasp: point_grasp([0.0, 0.09, 0.0]),
});

// Eq. 28: s is a jet here, so the planner gets exact dP/ds and d²P/ds².
t.path = |s| #{
    position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22],
    rotation: rot_z(PI() * s / 6.0),
};
// s runs from 0 to 1, rest to rest (the defaults).
t
