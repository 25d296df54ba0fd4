//! Forward kinematics, the world-frame Jacobian at the tool point, and the
//! velocity-product acceleration J̇·q̇ (all in the world frame), on the full chain
//! (locked joints included): the reference the moving-joint form
//! ([`super::chain`]) is tested against, and the audit's re-evaluation.

use super::model::{JointKind, Robot};
use crate::math::{JVec, Jacobian, MAX_JOINTS, Mat3, Vec3};

/// World poses of every link frame of a chain at one configuration, and its joints.
/// Index 0 of `rot`/`org` is the base frame, index i the frame L_i of link i (i = 1..=n).
#[derive(Clone, Debug)]
pub struct Frames {
    /// Number of links.
    pub n: usize,
    /// Rotation of frame i.
    pub rot: [Mat3; MAX_JOINTS + 1],
    /// Origin of frame i.
    pub org: [Vec3; MAX_JOINTS + 1],
    /// Axis of joint j (0-based), world frame, unit.
    pub axes: [Vec3; MAX_JOINTS],
    /// The origin of joint j's frame: on its axis.
    pub pivot: [Vec3; MAX_JOINTS],
    /// Whether joint j slides (prismatic) rather than turns.
    pub sliding: [bool; MAX_JOINTS],
    /// The flange's origin.
    pub flange_pos: Vec3,
    /// Tool frame orientation and point.
    pub tool_rot: Mat3,
    /// The tool point.
    pub tool_pos: Vec3,
}

impl Frames {
    /// Axis of joint j (0-based), world frame.
    #[inline]
    pub fn axis(&self, j: usize) -> Vec3 {
        self.axes[j]
    }
}

/// Forward kinematics at configuration `q` (full chain, locked joints at their values).
pub fn forward(robot: &Robot, q: &JVec) -> Frames {
    let n = robot.links.len();
    let mut f = Frames {
        n,
        rot: [Mat3::identity(); MAX_JOINTS + 1],
        org: [Vec3::zeros(); MAX_JOINTS + 1],
        axes: [Vec3::zeros(); MAX_JOINTS],
        pivot: [Vec3::zeros(); MAX_JOINTS],
        sliding: [false; MAX_JOINTS],
        flange_pos: Vec3::zeros(),
        tool_rot: Mat3::identity(),
        tool_pos: Vec3::zeros(),
    };
    f.rot[0] = robot.base_rotation;
    f.org[0] = robot.base_position;
    for (j, l) in robot.links.iter().enumerate() {
        // Joint frame J_j in the world, then the link frame L_j = J_j·motion(q).
        let rj = f.rot[j] * l.origin_rotation;
        let pj = f.org[j] + f.rot[j] * l.origin_position;
        let m = l.motion(q[j]);
        f.axes[j] = rj * l.axis;
        f.pivot[j] = pj;
        f.sliding[j] = l.kind == JointKind::Prismatic;
        f.rot[j + 1] = rj * m.rot;
        f.org[j + 1] = pj + rj * m.pos;
    }
    f.flange_pos = f.org[n] + f.rot[n] * robot.flange_position;
    let flange_rot = f.rot[n] * robot.flange_rotation;
    f.tool_rot = flange_rot * robot.tool_rotation;
    f.tool_pos = f.flange_pos + flange_rot * robot.tool_position;
    f
}

/// World-frame geometric Jacobian at the tool point: column j = [z_j × (p − o_j); z_j]
/// for a revolute joint through o_j, [z_j; 0] for a prismatic one. Columns of locked
/// joints are zero.
pub fn jacobian(robot: &Robot, f: &Frames) -> Jacobian {
    let mut jac = Jacobian::zeros();
    for j in 0..f.n {
        if robot.links[j].locked.is_some() {
            continue;
        }
        let z = f.axis(j);
        if f.sliding[j] {
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&z);
        } else {
            let lin = z.cross(&(f.tool_pos - f.pivot[j]));
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
        }
    }
    jac
}

/// Link velocities and accelerations from the base outwards (world frame).
/// `w[i]`, `wd[i]`: angular velocity and acceleration of link i (index 0 = base);
/// `acc[i]`: linear acceleration of the origin of frame i.
pub struct Motion {
    /// Angular velocities.
    pub w: [Vec3; MAX_JOINTS + 1],
    /// Angular accelerations.
    pub wd: [Vec3; MAX_JOINTS + 1],
    /// Linear accelerations of the frame origins.
    pub acc: [Vec3; MAX_JOINTS + 1],
}

/// Forward recursion of the Newton–Euler algorithm. `base_acc` is the base
/// origin's acceleration (−g to fold gravity in). Locked joints must have qd = qdd = 0.
/// Link j+1's origin is a point of link j (on the joint's axis, for a revolute joint),
/// or moves along the axis relative to it (prismatic: plus z·q̈ and the Coriolis term
/// 2ω×z·q̇).
pub fn motion(f: &Frames, qd: &JVec, qdd: &JVec, base_acc: &Vec3) -> Motion {
    let mut m = Motion {
        w: [Vec3::zeros(); MAX_JOINTS + 1],
        wd: [Vec3::zeros(); MAX_JOINTS + 1],
        acc: [Vec3::zeros(); MAX_JOINTS + 1],
    };
    m.acc[0] = *base_acc;
    for j in 0..f.n {
        let z = f.axis(j);
        let (w0, wd0) = (m.w[j], m.wd[j]);
        let r = f.org[j + 1] - f.org[j];
        let mut acc = m.acc[j] + wd0.cross(&r) + w0.cross(&w0.cross(&r));
        if f.sliding[j] {
            acc += z * qdd[j] + w0.cross(&z) * (2.0 * qd[j]);
            (m.w[j + 1], m.wd[j + 1]) = (w0, wd0);
        } else {
            (m.w[j + 1], m.wd[j + 1]) = (w0 + z * qd[j], wd0 + z * qdd[j] + w0.cross(&z) * qd[j]);
        }
        m.acc[j + 1] = acc;
    }
    m
}

/// J̇(q, q̇)·q̇ at the tool point: the tool's linear and angular acceleration when q̈ = 0.
pub fn velocity_product(f: &Frames, qd: &JVec) -> (Vec3, Vec3) {
    let m = motion(f, qd, &JVec::zeros(), &Vec3::zeros());
    let n = f.n;
    let r = f.tool_pos - f.org[n];
    let lin = m.acc[n] + m.wd[n].cross(&r) + m.w[n].cross(&m.w[n].cross(&r));
    (lin, m.wd[n])
}
