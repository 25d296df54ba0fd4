//! Inverse dynamics by recursive Newton–Euler (world frame), plus the mass matrix
//! built column by column from it (used to check it).
//!
//! τ = M(q)·q̈ + C(q, q̇)·q̇ + g(q) + Jm·G²·q̈, the last term for moving joints only.
//! Friction is separate ([`friction`]), since the planner treats it as its own term.

use super::kinematics::{Frames, motion};
use super::model::Robot;
use crate::math::{JVec, MAX_JOINTS, Mat3, Vec3};

/// Mass geometry of every link at one configuration (computed once, reused by passes).
pub struct MassGeometry {
    /// Centre of mass of link i+1 in the world \[m].
    pub com: [Vec3; MAX_JOINTS],
    /// Inertia of link i+1 about its centre of mass, world axes [kg m²].
    pub inertia: [Mat3; MAX_JOINTS],
}

/// Centres of mass and inertias of every link in world axes, at the frames `f`.
pub fn mass_geometry(robot: &Robot, f: &Frames) -> MassGeometry {
    let mut g = MassGeometry { com: [Vec3::zeros(); MAX_JOINTS], inertia: [Mat3::zeros(); MAX_JOINTS] };
    for (j, l) in robot.links.iter().enumerate() {
        let r = &f.rot[j + 1];
        g.com[j] = f.org[j + 1] + r * l.com;
        g.inertia[j] = r * l.inertia * r.transpose();
    }
    g
}

/// Joint torques for motion (q̇, q̈) at the configuration of `f`. `gravity` is the
/// world gravity vector (pass zero to leave gravity out). Locked joints get the
/// torque their lock must hold; moving joints include the armature Jm·G²·q̈.
pub fn rnea(robot: &Robot, f: &Frames, geo: &MassGeometry, qd: &JVec, qdd: &JVec, gravity: &Vec3) -> JVec {
    let m = motion(f, qd, qdd, &(-gravity));
    let mut tau = JVec::zeros();
    // Force and moment (about its origin o_{j+2}) that link j+2 exerts on link j+1.
    let mut f_next = Vec3::zeros();
    let mut n_next = Vec3::zeros();
    for j in (0..f.n).rev() {
        let l = &robot.links[j];
        let (w, wd) = (&m.w[j + 1], &m.wd[j + 1]);
        let o = f.org[j + 1];
        let rc = geo.com[j] - o;
        let a_c = m.acc[j + 1] + wd.cross(&rc) + w.cross(&w.cross(&rc));
        let fm = a_c * l.mass;
        let i = &geo.inertia[j];
        let r_next = if j + 1 < f.n { f.org[j + 2] - o } else { Vec3::zeros() };
        // Moment balance about o, on joint j's axis for a revolute joint.
        let n = i * wd + w.cross(&(i * w)) + rc.cross(&fm) + n_next + r_next.cross(&f_next);
        let fo = fm + f_next;
        // A prismatic joint carries the force along its axis, a revolute one the moment.
        tau[j] = f.axis(j).dot(if f.sliding[j] { &fo } else { &n });
        if l.locked.is_none() {
            tau[j] += l.armature() * qdd[j];
        }
        f_next = fo;
        n_next = n;
    }
    tau
}

/// Joint-side friction torques at joint velocity `qd` (zero for locked joints).
pub fn friction(robot: &Robot, qd: &JVec) -> JVec {
    let mut t = JVec::zeros();
    for (j, l) in robot.links.iter().enumerate() {
        if l.locked.is_none() {
            t[j] = l.friction(qd[j]);
        }
    }
    t
}

/// Joint-space mass matrix (armature included) of the moving joints, from unit accelerations.
pub fn mass_matrix(robot: &Robot, f: &Frames) -> nalgebra::DMatrix<f64> {
    let geo = mass_geometry(robot, f);
    let act = robot.active_joints();
    let mut m = nalgebra::DMatrix::zeros(act.len(), act.len());
    for (c, &j) in act.iter().enumerate() {
        let mut e = JVec::zeros();
        e[j] = 1.0;
        let col = rnea(robot, f, &geo, &JVec::zeros(), &e, &Vec3::zeros());
        for (r, &i) in act.iter().enumerate() {
            m[(r, c)] = col[i];
        }
    }
    m
}
