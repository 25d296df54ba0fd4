// Two UR5e arms (the built-in preset: Universal Robots' published kinematics, masses
// and limits) lift a 3 kg box by 0.2 m while carrying it 0.15 m, holding its top at
// both ends with their flanges pointing down. The UR5e's speed limit (180°/s) binds
// in the middle of the motion; UR publishes no acceleration limits, so this task sets
// its own, 15 rad/s² on every joint, and they bind at the start and the end.

let grip = matrix([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]);
let home = [PI(), -PI() / 2.0, PI() / 2.0, -PI() / 2.0, -PI() / 2.0, 0.0];
let arm = ur5e().acceleration_limit(15.0);

let t = task("two-ur5e");
t.object = cuboid(3.0, [0.1, 0.3, 0.1]);
t.add_arm(#{ robot: arm, base: [0.0, 0.0, 0.0], seed: home, grasp: rigid_grasp([0.0, -0.15, 0.05], grip) });
t.add_arm(#{ robot: arm, base: [0.0, 0.9, 0.0], seed: home, grasp: rigid_grasp([0.0, 0.15, 0.05], grip) });
t.path = line([0.45, 0.45, 0.30], [0.60, 0.45, 0.50]);
t
