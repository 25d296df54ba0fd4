// Two three-joint PUMA 560 arms carry a 2 kg box along a straight line, built from
// the native blocks (no calculus): s is the arc length in metres.

let t = task("straight-carry");
t.object = cuboid(2.0, [0.10, 0.20, 0.10]);

t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 0.0, 0.0], seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.10, 0.0]) });
t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.10, 0.0]) });

// 0.35 m forward and 0.1 m up, box orientation held.
t.path = compose([line([0.22, 0.26, 0.22], [0.50, 0.40, 0.32])]);
t
