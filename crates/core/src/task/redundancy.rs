//! The redundancy rule of an arm with more moving joints (n) than its grasp has task
//! coordinates (m: 3 for a point grasp, 6 for a rigid one): of the configurations
//! that hold the grasp, the joint path takes the one whose offset from a posture q_p
//! lies in the directions the task moves at the posture,
//!
//! ```text
//!   Zᵀ·(q − q_p) = 0,   Z: an orthonormal basis of the null space of J(q_p) (n − m columns)
//! ```
//!
//! i.e. the minimum-norm resolution of the task about the posture (q − q_p ∈ range
//! J(q_p)ᵀ), held along the path. The rule is linear in q with constant coefficients,
//! so with the task it makes a square system whose solution q(s) is smooth, its
//! derivatives exact — [J; Zᵀ]·q′ = [x′; 0] and [J; Zᵀ]·q″ = [x″ − J̇q′; 0] — and a
//! function of s alone: the audit's inverse kinematics re-evaluates it independently.
//! Where [J; Zᵀ] is singular (the task and the rule's directions meet), the inverse
//! kinematics says so, naming the arm and s. The other choice is to lock joints
//! (`Robot` links' `locked`) until n = m.

use super::grasp::Grasp;
use crate::math::JVec;
use crate::robot::Robot;
use crate::robot::ik::Extra;
use crate::robot::kinematics::{forward, jacobian};

/// The rule's rows for `robot` holding `grasp` about `posture` (full chain, locked
/// joints at their values); none for an arm that is not redundant. An error where
/// the posture is itself singular for the task (its null space is larger than n − m).
pub fn rule(robot: &Robot, grasp: &Grasp, posture: &JVec) -> Result<Extra, String> {
    let act = robot.active_joints();
    let (n, m) = (act.len(), grasp.dim());
    if n <= m {
        return Ok(Extra::default());
    }
    let r = n - m;
    let jac = jacobian(robot, &forward(robot, posture));
    // JᵀJ over the moving joints: its eigenvectors of the r smallest eigenvalues (zero
    // for a posture of full rank) span J's null space.
    let jtj = nalgebra::DMatrix::<f64>::from_fn(n, n, |a, b| {
        (0..m).map(|row| jac[(row, act[a])] * jac[(row, act[b])]).sum::<f64>()
    });
    let eig = jtj.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let largest = eig.eigenvalues[order[n - 1]];
    let smallest_kept = eig.eigenvalues[order[r]];
    if !(smallest_kept > 1e-10 * largest) {
        return Err(format!(
            "the posture is singular for the grasp (its Jacobian has rank below {m}): choose another posture"
        ));
    }
    let mut extra = Extra { n: r, ..Extra::default() };
    for (k, &e) in order[..r].iter().enumerate() {
        let v = eig.eigenvectors.column(e);
        // A deterministic sign: the largest entry positive.
        let big = v.iter().copied().fold(0.0f64, |b, x| if x.abs() > b.abs() { x } else { b });
        let sign = if big < 0.0 { -1.0 } else { 1.0 };
        let mut row = JVec::zeros();
        for (c, &j) in act.iter().enumerate() {
            row[j] = sign * v[c];
        }
        extra.values[k] = row.dot(posture);
        extra.rows[k] = row;
    }
    Ok(extra)
}
