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
    /// Centre of mass of link i+1 in the world [m].
    pub com: [Vec3; MAX_JOINTS],
    /// Inertia of link i+1 about its centre of mass, world axes [kg m²].
    pub inertia: [Mat3; MAX_JOINTS],
}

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
    // Force and moment (about o_{j+1}) that link j+2 exerts on link j+1.
    let mut f_next = Vec3::zeros();
    let mut n_next = Vec3::zeros();
    for j in (0..f.n).rev() {
        let l = &robot.links[j];
        let (w, wd) = (&m.w[j + 1], &m.wd[j + 1]);
        let rc = geo.com[j] - f.org[j];
        let a_c = m.acc[j] + wd.cross(&rc) + w.cross(&w.cross(&rc));
        let fm = a_c * l.mass;
        let i = &geo.inertia[j];
        let r_next = f.org[j + 1] - f.org[j];
        // Moment balance about o_j, the point on joint j's axis.
        let n = i * wd + w.cross(&(i * w)) + rc.cross(&fm) + n_next + r_next.cross(&f_next);
        let fo = fm + f_next;
        tau[j] = f.axis(j).dot(&n);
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

/// The three Newton–Euler passes of a parameterised path in one sweep (paper eq. 11):
/// with q̇ = q'·ṡ and q̈ = q'·s̈ + q''·ṡ², the joint torque is a·s̈ + b·ṡ² + c with
///   a = rnea(q, 0, q', 0),   b = rnea(q, q', q'', 0),   c = rnea(q, 0, 0, g)
/// (armature included). Same results as three [`rnea`] calls, in one pass over the chain.
pub fn rnea_path(robot: &Robot, f: &Frames, geo: &MassGeometry, dq: &JVec, ddq: &JVec, gravity: &Vec3) -> [JVec; 3] {
    #[derive(Clone, Copy, Default)]
    struct Kin {
        w_b: Vec3,
        wd_a: Vec3,
        wd_b: Vec3,
        ac_a: Vec3,
        ac_b: Vec3,
    }
    let n = f.n;
    let mut kin = [Kin::default(); MAX_JOINTS];
    // Forward: the a and c passes have ω = 0; c's only acceleration is −g at the base.
    let (mut w_b, mut wd_a, mut wd_b) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    let (mut o_a, mut o_b) = (Vec3::zeros(), Vec3::zeros());
    for j in 0..n {
        let z = f.axis(j);
        wd_b += z * ddq[j] + w_b.cross(&z) * dq[j];
        wd_a += z * dq[j];
        w_b += z * dq[j];
        let rc = geo.com[j] - f.org[j];
        let r_next = f.org[j + 1] - f.org[j];
        kin[j] = Kin {
            w_b,
            wd_a,
            wd_b,
            ac_a: o_a + wd_a.cross(&rc),
            ac_b: o_b + wd_b.cross(&rc) + w_b.cross(&w_b.cross(&rc)),
        };
        o_a += wd_a.cross(&r_next);
        o_b += wd_b.cross(&r_next) + w_b.cross(&w_b.cross(&r_next));
    }
    let ac_c = -gravity;
    let mut out = [JVec::zeros(), JVec::zeros(), JVec::zeros()];
    // Backward: force and moment (about o_{j+1}) from the outer links, per pass.
    let mut fo = [Vec3::zeros(); 3];
    let mut no = [Vec3::zeros(); 3];
    for j in (0..n).rev() {
        let l = &robot.links[j];
        let k = &kin[j];
        let i = &geo.inertia[j];
        let rc = geo.com[j] - f.org[j];
        let r_next = f.org[j + 1] - f.org[j];
        let fm = [k.ac_a * l.mass, k.ac_b * l.mass, ac_c * l.mass];
        let own = [i * k.wd_a, i * k.wd_b + k.w_b.cross(&(i * k.w_b)), Vec3::zeros()];
        let z = f.axis(j);
        for p in 0..3 {
            let nm = own[p] + rc.cross(&fm[p]) + no[p] + r_next.cross(&fo[p]);
            fo[p] += fm[p];
            no[p] = nm;
            out[p][j] = z.dot(&nm);
        }
        if l.locked.is_none() {
            out[0][j] += l.armature() * dq[j];
            out[1][j] += l.armature() * ddq[j];
        }
    }
    out
}
