//! The constant description of a serial arm: DH chain, inertia, actuators, limits.
//! Nothing here changes while planning (Pinocchio's "model"); buffers live in the algorithms.

use crate::math::{JVec, MAX_JOINTS, Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// One revolute joint and the link it moves, in standard Denavit–Hartenberg form:
/// frame i = frame i−1 · Rz(q_i + offset) · Tz(d) · Tx(a) · Rx(alpha).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Link {
    /// DH offset along the previous z axis \[m].
    pub d: f64,
    /// DH length along the new x axis \[m].
    pub a: f64,
    /// DH twist about the new x axis \[rad].
    pub alpha: f64,
    /// Added to q before building the frame \[rad] (0 for the PUMA 560 table).
    pub offset: f64,
    /// Joint position limits \[rad].
    pub q_min: f64,
    /// …and upper limit.
    pub q_max: f64,
    /// Link mass \[kg].
    pub mass: f64,
    /// Centre of mass in this link's frame \[m].
    pub com: Vec3,
    /// Inertia about the centre of mass, axes of this link's frame [kg m²].
    pub inertia: Mat3,
    /// Motor rotor inertia [kg m²], reflected to the joint as `jm·gear²`.
    pub jm: f64,
    /// Gear ratio (motor turns per joint turn; the sign only encodes direction).
    pub gear: f64,
    /// Viscous friction at the motor [N m s/rad]; joint side `viscous·gear²·q̇`.
    pub viscous: f64,
    /// Coulomb friction at the motor for positive / negative motor speed [N m]
    /// (`coulomb_pos > 0 > coulomb_neg`); joint side `|gear|·coulomb`.
    pub coulomb_pos: f64,
    /// …for negative motor speed (≤ 0).
    pub coulomb_neg: f64,
    /// Symmetric joint torque limit [N m]; `f64::INFINITY` for none.
    pub torque_limit: f64,
    /// Joint speed limit |q̇| ≤ v \[rad/s]; `f64::INFINITY` for none.
    pub velocity_limit: f64,
    /// Joint acceleration limit |q̈| ≤ a [rad/s²]; `f64::INFINITY` for none.
    pub acceleration_limit: f64,
    /// `Some(q)`: the joint is locked at q and its link rides on the previous one.
    pub locked: Option<f64>,
}

impl Link {
    /// (sin α, cos α), exact for the usual twists 0 and ±π/2.
    #[inline]
    pub fn twist_sin_cos(&self) -> (f64, f64) {
        use std::f64::consts::FRAC_PI_2;
        if self.alpha == 0.0 {
            (0.0, 1.0)
        } else if self.alpha == FRAC_PI_2 {
            (1.0, 0.0)
        } else if self.alpha == -FRAC_PI_2 {
            (-1.0, 0.0)
        } else {
            self.alpha.sin_cos()
        }
    }

    /// Reflected motor inertia Jm·G² [kg m²].
    pub fn armature(&self) -> f64 {
        self.jm * self.gear * self.gear
    }

    /// Joint-side friction torque at joint velocity `qd` (opposes the motion).
    pub fn friction(&self, qd: f64) -> f64 {
        self.viscous_torque(qd) + self.coulomb(qd)
    }

    /// Joint-side viscous friction torque B·G²·q̇ (B on the motor side).
    pub fn viscous_torque(&self, qd: f64) -> f64 {
        self.viscous * self.gear * self.gear * qd
    }

    /// Joint-side Coulomb torque for the sign of `qd`; zero at rest.
    pub fn coulomb(&self, qd: f64) -> f64 {
        if qd > 0.0 {
            self.gear.abs() * self.coulomb_pos
        } else if qd < 0.0 {
            self.gear.abs() * self.coulomb_neg
        } else {
            0.0
        }
    }
}

/// The moving joints of a chain, as a slice of 0-based indices.
#[derive(Clone, Copy, Debug)]
pub struct ActiveJoints {
    idx: [usize; MAX_JOINTS],
    n: usize,
}

impl std::ops::Deref for ActiveJoints {
    type Target = [usize];
    fn deref(&self) -> &[usize] {
        &self.idx[..self.n]
    }
}

impl IntoIterator for ActiveJoints {
    type Item = usize;
    type IntoIter = std::iter::Take<std::array::IntoIter<usize, MAX_JOINTS>>;
    fn into_iter(self) -> Self::IntoIter {
        self.idx.into_iter().take(self.n)
    }
}

/// A serial chain of revolute joints placed in the world.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Robot {
    /// Its name, in messages.
    pub name: String,
    /// Its links, base to tool.
    pub links: Vec<Link>,
    /// Base frame in the world: position \[m] and rotation.
    pub base_position: Vec3,
    /// Base rotation in the world.
    pub base_rotation: Mat3,
    /// Tool frame relative to the last link frame.
    pub tool_position: Vec3,
    /// Tool rotation relative to the last link frame.
    pub tool_rotation: Mat3,
}

/// Why a robot description is unusable.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    #[error("robot '{0}' has no joints")]
    /// A robot with no links.
    Empty(String),
    #[error("robot '{name}' has {n} joints; at most {MAX_JOINTS} are supported")]
    /// More links than the planner supports.
    TooManyJoints {
        /// The robot.
        name: String,
        /// Its links.
        n: usize,
    },
    #[error("robot '{name}', joint {joint}: {what}")]
    /// A link's parameter is out of range.
    BadJoint {
        /// The robot.
        name: String,
        /// 1-based joint (0: the robot as a whole).
        joint: usize,
        /// What is wrong.
        what: String,
    },
    #[error("robot '{name}': its {frame} is not finite or not a rotation (RᵀR ≠ I or det R < 0)")]
    /// The base or tool frame is not a finite rotation.
    BadFrame {
        /// The robot.
        name: String,
        /// Which frame.
        frame: &'static str,
    },
}

/// A finite position and a finite proper rotation.
fn is_frame(p: &Vec3, r: &Mat3) -> bool {
    p.iter().all(|v| v.is_finite()) && crate::math::is_rotation(r)
}

impl Robot {
    /// Checks sizes, signs and finiteness; a robot that passes can be planned with.
    pub fn validate(&self) -> Result<(), ModelError> {
        let n = self.links.len();
        if n == 0 {
            return Err(ModelError::Empty(self.name.clone()));
        }
        if n > MAX_JOINTS {
            return Err(ModelError::TooManyJoints { name: self.name.clone(), n });
        }
        for (j, l) in self.links.iter().enumerate() {
            let bad = |what: &str| ModelError::BadJoint { name: self.name.clone(), joint: j + 1, what: what.into() };
            let finite = [l.d, l.a, l.alpha, l.offset, l.mass, l.jm, l.gear, l.viscous, l.coulomb_pos, l.coulomb_neg]
                .iter()
                .all(|v| v.is_finite())
                && l.com.iter().all(|v| v.is_finite())
                && l.inertia.iter().all(|v| v.is_finite());
            if !finite {
                return Err(bad("a parameter is NaN or infinite"));
            }
            if l.mass < 0.0 || l.jm < 0.0 || l.viscous < 0.0 {
                return Err(bad("mass, rotor inertia and viscous friction must be ≥ 0"));
            }
            if l.coulomb_pos < 0.0 || l.coulomb_neg > 0.0 {
                return Err(bad("Coulomb friction needs coulomb_pos ≥ 0 ≥ coulomb_neg"));
            }
            if !(l.q_min <= l.q_max) {
                return Err(bad("q_min must not exceed q_max"));
            }
            for (name, v) in
                [("torque", l.torque_limit), ("velocity", l.velocity_limit), ("acceleration", l.acceleration_limit)]
            {
                if !(v > 0.0) {
                    return Err(bad(&format!("{name} limit must be > 0 (infinite for none), got {v}")));
                }
            }
            if (l.inertia - l.inertia.transpose()).abs().max() > 1e-12
                || l.inertia.symmetric_eigenvalues().min() < -1e-12
            {
                return Err(bad("inertia must be symmetric positive semi-definite"));
            }
            if let Some(q) = l.locked
                && !q.is_finite()
            {
                return Err(bad("locked position is not finite"));
            }
        }
        if self.active_joints().is_empty() {
            return Err(bad_all(&self.name));
        }
        for (frame, p, r) in [
            ("base", &self.base_position, &self.base_rotation),
            ("tool frame", &self.tool_position, &self.tool_rotation),
        ] {
            if !is_frame(p, r) {
                return Err(ModelError::BadFrame { name: self.name.clone(), frame });
            }
        }
        Ok(())
    }

    /// Number of links (moving and locked).
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Indices (0-based) of the joints that move (no allocation).
    pub fn active_joints(&self) -> ActiveJoints {
        let mut a = ActiveJoints { idx: [0; MAX_JOINTS], n: 0 };
        for (j, l) in self.links.iter().enumerate().take(MAX_JOINTS) {
            if l.locked.is_none() {
                a.idx[a.n] = j;
                a.n += 1;
            }
        }
        a
    }

    /// Full chain configuration from the active joints' values (locked ones filled in).
    pub fn expand(&self, active: &[f64]) -> JVec {
        let mut q = JVec::zeros();
        let mut k = 0;
        for (j, l) in self.links.iter().enumerate() {
            q[j] = match l.locked {
                Some(v) => v,
                None => {
                    let v = active[k];
                    k += 1;
                    v
                }
            };
        }
        q
    }

    /// Place the base in the world.
    pub fn with_base(mut self, position: Vec3, rotation: Mat3) -> Self {
        self.base_position = position;
        self.base_rotation = rotation;
        self
    }
}

fn bad_all(name: &str) -> ModelError {
    ModelError::BadJoint { name: name.into(), joint: 0, what: "every joint is locked".into() }
}
