//! The moving-joint form of a chain (Pinocchio's reduced model). A locked joint is a
//! rigid connection, so each run of locked joints folds into one fixed transform and
//! the links it carries into the moving body they ride on. The planner's inner loop
//! (inverse kinematics, the path Newton–Euler passes) runs on this form: the 3-joint
//! PUMA 560 becomes three bodies instead of six links. The full chain
//! ([`super::kinematics`], [`super::dynamics`]) stays the reference it is tested against.
//!
//! Frames: joint frame J_k has joint k's axis as its z axis through its origin (the
//! model's joint frame turned so: the hot loop turns about z only); body frame
//! B_k = J_k·Rz(q_k + offset_k), or J_k·Tz(q_k + offset_k) for a prismatic joint;
//! J_{k+1} = B_k·X_{k+1}, J_0 = X_0 (base included).

use super::model::{ActiveJoints, JointKind, MassSum, Robot, Transform};
use crate::math::{JVec, Jacobian, MAX_JOINTS, Mat3, Vec3};

/// Mass properties of one body in its own frame B_k.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    /// Centre of mass [m] (zero for a massless body).
    com: Vec3,
    /// Inertia about the centre of mass [kg m²].
    inertia: Mat3,
}

/// The constant moving-joint description of a [`Robot`].
#[derive(Clone, Debug)]
pub struct Chain {
    /// Chain index (0-based) of every moving joint, in order.
    pub joints: ActiveJoints,
    /// X_k: body k−1's frame (the world for k = 0) to joint frame J_k.
    fixed: [Transform; MAX_JOINTS],
    offset: [f64; MAX_JOINTS],
    /// Whether moving joint k slides along its axis (prismatic).
    sliding: [bool; MAX_JOINTS],
    bodies: [Body; MAX_JOINTS],
    /// Reflected motor inertia Jm·G² of every moving joint [kg m²].
    armature: [f64; MAX_JOINTS],
    /// Last body's frame to the tool frame.
    tool: Transform,
    /// Position limits (min, max) of every moving joint \[rad or m].
    pub limits: [(f64, f64); MAX_JOINTS],
    /// A redundant arm's rule rows, which its inverse kinematics meets with the task
    /// ([`Chain::with_extra`]; none by default).
    pub extra: super::ik::Extra,
}

/// The chain's poses at one configuration (world frame); index k is moving joint k.
#[derive(Clone, Debug)]
pub struct ChainFrames {
    /// Axis of joint k (unit).
    pub axis: [Vec3; MAX_JOINTS],
    /// The origin o_k of body frame B_k (on the axis, for a revolute joint).
    pub org: [Vec3; MAX_JOINTS],
    /// Rotation of body frame B_k.
    pub rot: [Mat3; MAX_JOINTS],
    /// Rotation of the tool frame.
    pub tool_rot: Mat3,
    /// The tool point.
    pub tool_pos: Vec3,
}

impl Default for ChainFrames {
    fn default() -> Self {
        Self {
            axis: [Vec3::zeros(); MAX_JOINTS],
            org: [Vec3::zeros(); MAX_JOINTS],
            rot: [Mat3::identity(); MAX_JOINTS],
            tool_rot: Mat3::identity(),
            tool_pos: Vec3::zeros(),
        }
    }
}

/// Every body's mass geometry at one configuration (world frame).
#[derive(Clone, Debug, Default)]
pub struct BodyGeometry {
    /// Centre of mass \[m].
    pub com: [Vec3; MAX_JOINTS],
    /// Inertia about the centre of mass, world axes [kg m²].
    pub inertia: [Mat3; MAX_JOINTS],
}

impl Chain {
    /// Folds the locked joints of `robot` (at their locked values) into fixed
    /// transforms, and their links' mass into the moving body before them (links
    /// before the first moving joint belong to the fixed base and drop out).
    pub fn new(robot: &Robot) -> Self {
        let joints = robot.active_joints();
        let mut fixed = [Transform::IDENTITY; MAX_JOINTS];
        let mut offset = [0.0; MAX_JOINTS];
        let mut sliding = [false; MAX_JOINTS];
        let mut armature = [0.0; MAX_JOINTS];
        let mut limits = [(0.0, 0.0); MAX_JOINTS];
        // Per body, about its origin.
        let mut acc = [MassSum::default(); MAX_JOINTS];
        // The latest link frame relative to the current reference (the world, then body k).
        let mut t = Transform { rot: robot.base_rotation, pos: robot.base_position };
        let mut body: Option<usize> = None;
        for l in &robot.links {
            let joint = t.then(&Transform { rot: l.origin_rotation, pos: l.origin_position });
            match l.locked {
                Some(v) => t = joint.then(&l.motion(v)),
                None => {
                    let k = body.map_or(0, |k| k + 1);
                    // J_k turned so that its z axis is the joint's; the link frame is
                    // then L = B_k·alignᵀ (R(axis, θ) = align·Rz(θ)·alignᵀ).
                    let align = crate::math::align_z(&l.axis);
                    fixed[k] = joint.then(&Transform { rot: align, pos: Vec3::zeros() });
                    offset[k] = l.offset;
                    sliding[k] = l.kind == JointKind::Prismatic;
                    armature[k] = l.armature();
                    limits[k] = (l.q_min, l.q_max);
                    body = Some(k);
                    t = Transform { rot: align.transpose(), pos: Vec3::zeros() };
                }
            }
            if let Some(k) = body {
                // This link's frame is t in body k's frame.
                acc[k].add(l.mass, t.pos + t.rot * l.com, t.rot * l.inertia * t.rot.transpose());
            }
        }
        let bodies = acc.map(|sum| {
            let (mass, com, inertia) = sum.total();
            Body { mass, com, inertia }
        });
        let tool = t
            .then(&Transform { rot: robot.flange_rotation, pos: robot.flange_position })
            .then(&Transform { rot: robot.tool_rotation, pos: robot.tool_position });
        Self { joints, fixed, offset, sliding, bodies, armature, tool, limits, extra: Default::default() }
    }

    /// The chain whose inverse kinematics also meets the redundancy rule `extra`.
    pub fn with_extra(mut self, extra: super::ik::Extra) -> Self {
        self.extra = extra;
        self
    }

    /// Number of moving joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether moving joint k slides (prismatic) rather than turns.
    pub fn slides(&self, k: usize) -> bool {
        self.sliding[k]
    }

    /// Whether no joint moves.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Forward kinematics at `q` (full chain vector; locked entries are ignored).
    pub fn forward(&self, q: &JVec, out: &mut ChainFrames) {
        let mut r = Mat3::identity();
        let mut p = Vec3::zeros();
        for (k, &j) in self.joints.iter().enumerate() {
            let x = &self.fixed[k];
            p += r * x.pos;
            r *= x.rot;
            let z = r.column(2).into_owned();
            out.axis[k] = z;
            let th = q[j] + self.offset[k];
            if self.sliding[k] {
                // B_k = J_k·Tz(θ).
                p += z * th;
            } else {
                // B_k = J_k·Rz(θ): only the first two columns turn.
                let (s, c) = th.sin_cos();
                let (c0, c1) = (r.column(0).into_owned(), r.column(1).into_owned());
                r.set_column(0, &(c0 * c + c1 * s));
                r.set_column(1, &(c1 * c - c0 * s));
            }
            out.org[k] = p;
            out.rot[k] = r;
        }
        out.tool_pos = p + r * self.tool.pos;
        out.tool_rot = r * self.tool.rot;
    }

    /// World-frame geometric Jacobian at the tool point, columns at chain indices
    /// (zero for locked joints): [z_k × (p − o_k); z_k], or [z_k; 0] for a prismatic joint.
    pub fn jacobian(&self, f: &ChainFrames, jac: &mut Jacobian) {
        jac.fill(0.0);
        for (k, &j) in self.joints.iter().enumerate() {
            let z = f.axis[k];
            if self.sliding[k] {
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&z);
                continue;
            }
            let lin = z.cross(&(f.tool_pos - f.org[k]));
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
        }
    }

    /// J̇(q, q̇)·q̇ at the tool point: its linear and angular acceleration when q̈ = 0.
    pub fn velocity_product(&self, f: &ChainFrames, qd: &JVec) -> (Vec3, Vec3) {
        // `acc`: the acceleration of o_k as a point of body k−1, then of o_k itself.
        let (mut w, mut wd, mut acc) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        let n = self.len();
        for (k, &j) in self.joints.iter().enumerate() {
            let z = f.axis[k];
            if self.sliding[k] {
                acc += w.cross(&z) * (2.0 * qd[j]);
            } else {
                wd += w.cross(&z) * qd[j];
                w += z * qd[j];
            }
            // o_{k+1} (or the tool point) rides on body k.
            let r = if k + 1 < n { f.org[k + 1] } else { f.tool_pos } - f.org[k];
            acc += wd.cross(&r) + w.cross(&w.cross(&r));
        }
        (acc, wd)
    }

    /// Every body's centre of mass and inertia in the world at the poses `f`, into `g`.
    pub fn geometry(&self, f: &ChainFrames, g: &mut BodyGeometry) {
        for k in 0..self.len() {
            let (r, b) = (&f.rot[k], &self.bodies[k]);
            g.com[k] = f.org[k] + r * b.com;
            g.inertia[k] = r * b.inertia * r.transpose();
        }
    }

    /// The three Newton–Euler passes of a parameterised path in one sweep (paper
    /// eq. 11): with q̇ = q'·ṡ and q̈ = q'·s̈ + q''·ṡ², each moving joint's torque is
    /// a·s̈ + b·ṡ² + c with
    ///   a = rnea(q, 0, q', 0),   b = rnea(q, q', q'', 0),   c = rnea(q, 0, 0, g)
    /// (armature included; `dq`, `ddq` full chain vectors, results at chain indices).
    pub fn rnea_path(&self, f: &ChainFrames, geo: &BodyGeometry, dq: &JVec, ddq: &JVec, gravity: &Vec3) -> [JVec; 3] {
        #[derive(Clone, Copy, Default)]
        struct Kin {
            w_b: Vec3,
            wd_a: Vec3,
            wd_b: Vec3,
            ac_a: Vec3,
            ac_b: Vec3,
        }
        let n = self.len();
        let next = |k: usize| if k + 1 < n { f.org[k + 1] - f.org[k] } else { Vec3::zeros() };
        let mut kin = [Kin::default(); MAX_JOINTS];
        // Forward: the a and c passes have ω = 0; c's only acceleration is −g at the base.
        let (mut w_b, mut wd_a, mut wd_b) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        let (mut o_a, mut o_b) = (Vec3::zeros(), Vec3::zeros());
        for (k, &j) in self.joints.iter().enumerate() {
            let z = f.axis[k];
            if self.sliding[k] {
                // o_k slides along z on body k−1: relative and Coriolis accelerations.
                o_a += z * dq[j];
                o_b += z * ddq[j] + w_b.cross(&z) * (2.0 * dq[j]);
            } else {
                wd_b += z * ddq[j] + w_b.cross(&z) * dq[j];
                wd_a += z * dq[j];
                w_b += z * dq[j];
            }
            let rc = geo.com[k] - f.org[k];
            kin[k] = Kin {
                w_b,
                wd_a,
                wd_b,
                ac_a: o_a + wd_a.cross(&rc),
                ac_b: o_b + wd_b.cross(&rc) + w_b.cross(&w_b.cross(&rc)),
            };
            let r_next = next(k);
            o_a += wd_a.cross(&r_next);
            o_b += wd_b.cross(&r_next) + w_b.cross(&w_b.cross(&r_next));
        }
        let mut out = [JVec::zeros(), JVec::zeros(), JVec::zeros()];
        // Backward: force and moment (about o_{k+1}) from the outer bodies, a and b
        // passes. The c pass is statics: every body weighs m·g at its centre of mass,
        // so its moment about o_k is (Σ m·com − M·o_k) × (−g) over the outer bodies.
        let mut fo = [Vec3::zeros(); 2];
        let mut no = [Vec3::zeros(); 2];
        let (mut mass_out, mut moment_out) = (0.0, Vec3::zeros());
        for k in (0..n).rev() {
            let (j, m) = (self.joints[k], self.bodies[k].mass);
            let kk = &kin[k];
            let i = &geo.inertia[k];
            let rc = geo.com[k] - f.org[k];
            let r_next = next(k);
            let fm = [kk.ac_a * m, kk.ac_b * m];
            let own = [i * kk.wd_a, i * kk.wd_b + kk.w_b.cross(&(i * kk.w_b))];
            let z = f.axis[k];
            let slides = self.sliding[k];
            for p in 0..2 {
                let nm = own[p] + rc.cross(&fm[p]) + no[p] + r_next.cross(&fo[p]);
                fo[p] += fm[p];
                no[p] = nm;
                // A prismatic joint carries the force along its axis, a revolute one the moment.
                out[p][j] = z.dot(if slides { &fo[p] } else { &nm });
            }
            mass_out += m;
            moment_out += geo.com[k] * m;
            out[2][j] = if slides {
                z.dot(&(-gravity * mass_out))
            } else {
                z.dot(&(moment_out - f.org[k] * mass_out).cross(&-gravity))
            };
            out[0][j] += self.armature[k] * dq[j];
            out[1][j] += self.armature[k] * ddq[j];
        }
        out
    }
}
