// Two three-joint PUMA 560 arms carry a 1 kg sphere straight ahead, round a
// quarter circle of 0.1 m radius, and straight on: the centripetal load at the
// corner dips the maximum velocity curve, so the motion brakes into the corner and
// accelerates out of it (several switching points). s is the arc length in metres.

let t = task("round-the-corner");
t.object = sphere(1.0, 0.15);

t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 0.0, 0.0], seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });

t.path = compose([
    line([0.10, 0.30, 0.22], [0.30, 0.30, 0.22]),
    arc([0.30, 0.40, 0.22], [0.30, 0.30, 0.22], [0.0, 0.0, 1.0], PI() / 2.0),
    line([0.40, 0.40, 0.22], [0.40, 0.60, 0.22]),
]);
t
