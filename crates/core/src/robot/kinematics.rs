//! Forward kinematics, the world-frame Jacobian at the tool point, and the
//! velocity-product acceleration J̇·q̇ (all in the world frame).

use super::model::Robot;
use crate::math::{JVec, Jacobian, MAX_JOINTS, Mat3, Vec3};

/// World poses of every DH frame of a chain at one configuration.
/// Index 0 is the base frame, index i the frame of link i (i = 1..=n).
#[derive(Clone, Debug)]
pub struct Frames {
    /// Number of links.
    pub n: usize,
    /// Rotation of frame i.
    pub rot: [Mat3; MAX_JOINTS + 1],
    /// Origin of frame i.
    pub org: [Vec3; MAX_JOINTS + 1],
    /// Tool frame orientation and point.
    pub tool_rot: Mat3,
    /// The tool point.
    pub tool_pos: Vec3,
}

impl Frames {
    /// Axis of joint j (0-based): the z axis of frame j.
    #[inline]
    pub fn axis(&self, j: usize) -> Vec3 {
        self.rot[j].column(2).into_owned()
    }
}

/// Forward kinematics at configuration `q` (full chain, locked joints at their values).
pub fn forward(robot: &Robot, q: &JVec) -> Frames {
    let n = robot.links.len();
    let mut rot = [Mat3::identity(); MAX_JOINTS + 1];
    let mut org = [Vec3::zeros(); MAX_JOINTS + 1];
    rot[0] = robot.base_rotation;
    org[0] = robot.base_position;
    for (j, l) in robot.links.iter().enumerate() {
        let th = q[j] + l.offset;
        // Exact, and common: locked joints (e.g. the 3-joint PUMA's wrist) sit at 0.
        let (st, ct) = if th == 0.0 { (0.0, 1.0) } else { th.sin_cos() };
        let (sa, ca) = l.twist_sin_cos();
        // Rz(θ)·Rx(α) and the frame origin offset Rz(θ)·(a, 0, 0) + (0, 0, d).
        let local = Mat3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
        org[j + 1] = org[j] + rot[j] * Vec3::new(l.a * ct, l.a * st, l.d);
        rot[j + 1] = rot[j] * local;
    }
    let tool_rot = rot[n] * robot.tool_rotation;
    let tool_pos = org[n] + rot[n] * robot.tool_position;
    Frames { n, rot, org, tool_rot, tool_pos }
}

/// World-frame geometric Jacobian at the tool point: column j = [z_j × (p − o_j); z_j].
/// Columns of locked joints are zero.
pub fn jacobian(robot: &Robot, f: &Frames) -> Jacobian {
    let mut jac = Jacobian::zeros();
    for j in 0..f.n {
        if robot.links[j].locked.is_some() {
            continue;
        }
        let z = f.axis(j);
        let lin = z.cross(&(f.tool_pos - f.org[j]));
        jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
        jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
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
pub fn motion(f: &Frames, qd: &JVec, qdd: &JVec, base_acc: &Vec3) -> Motion {
    let mut m = Motion {
        w: [Vec3::zeros(); MAX_JOINTS + 1],
        wd: [Vec3::zeros(); MAX_JOINTS + 1],
        acc: [Vec3::zeros(); MAX_JOINTS + 1],
    };
    m.acc[0] = *base_acc;
    for j in 0..f.n {
        let z = f.axis(j);
        let w = m.w[j] + z * qd[j];
        let wd = m.wd[j] + z * qdd[j] + m.w[j].cross(&z) * qd[j];
        // o_j lies on joint j's axis, so it moves with link j and with link j+1 alike.
        let r = f.org[j + 1] - f.org[j];
        m.acc[j + 1] = m.acc[j] + wd.cross(&r) + w.cross(&w.cross(&r));
        m.w[j + 1] = w;
        m.wd[j + 1] = wd;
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
