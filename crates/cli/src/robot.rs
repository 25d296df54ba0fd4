//! `cotopp robot FILE.urdf --base L --tip L`: what the planner makes of a URDF chain —
//! its joints and limits, and at given states its forward kinematics, Jacobian and
//! inverse dynamics — for a user checking a robot before planning with it, and for
//! the Python suite's comparison with Pinocchio.

use cotopp::math::{JVec, MAX_JOINTS, Vec3};
use cotopp::robot::dynamics::{mass_geometry, rnea};
use cotopp::robot::kinematics::{forward, jacobian};
use cotopp::robot::{JointKind, Robot};
use std::fmt::Write as _;

/// One state of the moving joints, in chain order.
#[derive(serde::Deserialize)]
pub struct State {
    /// Joint positions \[rad or m].
    pub q: Vec<f64>,
    /// Joint velocities (zero if absent).
    #[serde(default)]
    pub qd: Vec<f64>,
    /// Joint accelerations (zero if absent).
    #[serde(default)]
    pub qdd: Vec<f64>,
    /// Gravity in the base frame [m/s²] (default (0, 0, −9.81)).
    pub gravity: Option<[f64; 3]>,
}

/// What the robot does at one state.
#[derive(serde::Serialize)]
pub struct Evaluated {
    /// The flange (tip link) origin in the base frame \[m].
    pub position: [f64; 3],
    /// Its rotation, rows.
    pub rotation: [[f64; 3]; 3],
    /// The geometric Jacobian at the flange origin, base axes: 6 rows (linear, then
    /// angular) of one entry per moving joint.
    pub jacobian: Vec<Vec<f64>>,
    /// Joint torques (forces) of rigid-body inverse dynamics, armature included.
    pub tau: Vec<f64>,
}

/// The chain as a table: joint, kind, range, limits, link mass.
pub fn describe(r: &Robot) -> String {
    let mut s = format!("robot '{}': {} joints\n", r.name, r.links.len());
    let total: f64 = r.links.iter().map(|l| l.mass).sum();
    for (j, l) in r.links.iter().enumerate() {
        let kind = match l.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let _ = writeln!(
            s,
            "  joint {}: {kind}, q ∈ [{}, {}], torque ≤ {}, speed ≤ {}, acceleration ≤ {}; link mass {} kg",
            j + 1,
            l.q_min,
            l.q_max,
            l.torque_limit,
            l.velocity_limit,
            l.acceleration_limit,
            l.mass
        );
    }
    let _ = writeln!(s, "  moving mass {total} kg");
    s
}

/// `states` evaluated on `r` (its base at the identity, its tool at the flange).
pub fn evaluate(r: &Robot, states: &[State]) -> Result<Vec<Evaluated>, String> {
    let n = r.links.len();
    let active = r.active_joints();
    let vector = |v: &[f64], what: &str, k: usize| -> Result<JVec, String> {
        if !v.is_empty() && v.len() != active.len() {
            return Err(format!(
                "state {k}: {what} has {} entries; the robot has {} moving joints",
                v.len(),
                active.len()
            ));
        }
        let mut full = JVec::zeros();
        for (&j, x) in active.iter().zip(v) {
            full[j] = *x;
        }
        Ok(full)
    };
    if n > MAX_JOINTS {
        return Err(format!("the robot has {n} joints, more than {MAX_JOINTS}"));
    }
    let mut out = Vec::with_capacity(states.len());
    for (k, st) in states.iter().enumerate() {
        if st.q.len() != active.len() {
            return Err(format!(
                "state {k}: q has {} entries; the robot has {} moving joints",
                st.q.len(),
                active.len()
            ));
        }
        let q = r.expand(&st.q);
        let (qd, qdd) = (vector(&st.qd, "qd", k)?, vector(&st.qdd, "qdd", k)?);
        let g = Vec3::from(st.gravity.unwrap_or([0.0, 0.0, -9.81]));
        let f = forward(r, &q);
        let jac = jacobian(r, &f);
        let tau = rnea(r, &f, &mass_geometry(r, &f), &qd, &qdd, &g);
        out.push(Evaluated {
            position: [f.tool_pos.x, f.tool_pos.y, f.tool_pos.z],
            rotation: std::array::from_fn(|i| std::array::from_fn(|c| f.tool_rot[(i, c)])),
            jacobian: (0..6).map(|row| active.iter().map(|&j| jac[(row, j)]).collect()).collect(),
            tau: active.iter().map(|&j| tau[j]).collect(),
        });
    }
    Ok(out)
}
