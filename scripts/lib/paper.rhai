// Shared definitions of the paper's tasks, for `import "lib/paper" as paper;`.
// Imports are for what a script builds at load time (robots, grasps, constants);
// path functions run later, during planning, and cannot call imported modules.

/// Arm 2's base position: 1.0 m along y from arm 1's (the paper's spacing).
export const BASE_2 = [0.0, 1.0, 0.0];

/// Grasp points in the object frame (eq. 27).
export const GRASP_1 = [0.0, -0.06, 0.0];
export const GRASP_2 = [0.0, 0.09, 0.0];

/// The rigid grasps' tool orientation in the object frame: Rx(π)·Ry(π/4).
fn tool_rotation() {
    rot_x(PI()) * rot_y(PI() / 4.0)
}
