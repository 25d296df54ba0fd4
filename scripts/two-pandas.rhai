// Two Franka Emika Pandas (the built-in preset: seven joints, Franka's published
// kinematics and joint limits) lift a 2 kg box by 0.15 m while carrying it 0.1 m,
// holding its top at both ends with their flanges pointing down. Seven joints for a
// rigid grasp's six task coordinates: each arm's joint path follows the redundancy
// rule about its posture (here its seed, Panda's "ready" pose; scripts/README.md).
// The Panda's own joint speed and acceleration limits bind along the motion.

let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

let t = task("two-pandas");
t.object = cuboid(2.0, [0.1, 0.3, 0.1]);
t.add_arm(#{ robot: panda(), base: [0.0, 0.0, 0.0], seed: ready, posture: ready, grasp: rigid_grasp([0.0, -0.15, 0.05], rot_x(PI())) });
t.add_arm(#{ robot: panda(), base: [0.0, 0.9, 0.0], seed: ready, posture: ready, grasp: rigid_grasp([0.0, 0.15, 0.05], rot_x(PI())) });
t.path = line([0.45, 0.45, 0.30], [0.55, 0.45, 0.45]);
t
