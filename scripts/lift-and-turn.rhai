// Two six-joint PUMA 560 arms lift a 4 kg cylinder 0.15 m while turning it 40° about
// the vertical: a C² spline through waypoints, orientation by a rotation spline.

import "lib/paper" as paper;

let t = task("lift-and-turn");
t.object = cylinder(4.0, 0.06, 0.15);

let r_o = paper::tool_rotation();
t.add_arm(#{ robot: puma560(), base: [0.0, 0.0, 0.0], seed: deg([70, -9, -196, 52, 57, -152]), grasp: rigid_grasp(paper::GRASP_1, r_o) });
t.add_arm(#{ robot: puma560(), base: paper::BASE_2, seed: deg([-60, -19, -114, 66, -42, 70]), grasp: rigid_grasp(paper::GRASP_2, r_o) });

let lift = spline([[0.22, 0.22, 0.22], [0.24, 0.27, 0.28], [0.27, 0.32, 0.33], [0.30, 0.36, 0.37]]);
t.path = compose([lift]).with_rotation(rotation_spline([identity(), rot_z(deg(15)), rot_z(deg(40))]));
t
