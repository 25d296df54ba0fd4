//! The reference task (docs/reference-task.md): two PUMA 560 arms carry a 1 kg sphere along
//! the paper's path (eqs. 27–29), in its three-joint (point grasp) and six-joint
//! (rigid grasp) forms.

use super::cooperative::{Arm, Task};
use super::grasp::Grasp;
use super::object::Object;
use super::path::PaperPath;
use crate::math::{JVec, Mat3, Vec3, rot_x, rot_y};
use crate::robot::{Robot, puma560, puma560_3dof};
use std::f64::consts::{FRAC_PI_4, PI};
use std::sync::Arc;

fn deg(v: &[f64]) -> JVec {
    let mut q = JVec::zeros();
    for (i, d) in v.iter().enumerate() {
        q[i] = d.to_radians();
    }
    q
}

/// Arm 2's base: 1.0 m along y from arm 1's, same orientation.
fn placed(robot: Robot, arm: usize) -> Robot {
    let y = if arm == 1 { 0.0 } else { 1.0 };
    robot.with_base(Vec3::new(0.0, y, 0.0), Mat3::identity())
}

fn paper_task(name: &str, arms: Vec<Arm>) -> Task {
    Task {
        name: name.into(),
        arms,
        object: Object::sphere(1.0, 0.15),
        path: Arc::new(PaperPath),
        s_start: 0.0,
        s_end: 1.0,
        sd_start: 0.0,
        sd_end: 0.0,
        friction: false,
        gravity: Vec3::new(0.0, 0.0, -9.81),
        object_limits: Default::default(),
    }
}

/// Grasp points P_o1, P_o2 of paper eq. 27 [m, object frame].
pub const GRASP_POINTS: [[f64; 3]; 2] = [[0.0, -0.06, 0.0], [0.0, 0.09, 0.0]];

/// The paper's simulation: three-joint arms, point grasps.
pub fn paper1989() -> Task {
    let seeds = [deg(&[69.0, -9.0, -196.0]), deg(&[-60.0, -19.0, -114.0])];
    let arms = (0..2)
        .map(|i| Arm {
            robot: placed(puma560_3dof(), i + 1),
            seed: seeds[i],
            grasp: Grasp::Point(Vec3::from(GRASP_POINTS[i])),
            grasp_force_limit: None,
            posture: None,
        })
        .collect();
    paper_task("paper1989", arms)
}

/// The paper's theory: six-joint arms holding the object rigidly with
/// R_o1 = R_o2 = Rx(π)·Ry(π/4).
pub fn paper1989_6dof() -> Task {
    let seeds = [deg(&[70.0, -9.0, -196.0, 52.0, 57.0, -152.0]), deg(&[-60.0, -19.0, -114.0, 66.0, -42.0, 70.0])];
    let r_o = rot_x(PI) * rot_y(FRAC_PI_4);
    let arms = (0..2)
        .map(|i| Arm {
            robot: placed(puma560(), i + 1),
            seed: seeds[i],
            grasp: Grasp::Rigid(Vec3::from(GRASP_POINTS[i]), r_o),
            grasp_force_limit: None,
            posture: None,
        })
        .collect();
    paper_task("paper1989-6dof", arms)
}
