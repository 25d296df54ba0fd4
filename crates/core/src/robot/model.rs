//! The constant description of a serial arm: joint frames, inertia, actuators, limits.
//! Nothing here changes while planning (Pinocchio's "model"); buffers live in the algorithms.
//!
//! One general form, whatever the robot came from (DH rows, [`super::dh`]; a URDF
//! chain, [`super::urdf`]): link i's joint frame J_i sits at a fixed pose in link
//! i−1's frame (the robot's base frame for i = 1), and the joint moves link i's frame
//! L_i = J_i·R(axis, q_i + offset) (revolute) or J_i·T(axis·(q_i + offset))
//! (prismatic). The last link's frame carries the flange, and the flange the tool.

use crate::math::{JVec, MAX_JOINTS, Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// A rigid transform (rotation, then translation): x ↦ R·x + p.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Transform {
    pub rot: Mat3,
    pub pos: Vec3,
}

impl Transform {
    pub const IDENTITY: Self =
        Self { rot: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), pos: Vec3::new(0.0, 0.0, 0.0) };

    /// `self`, then `next` (given in this transform's frame).
    pub fn then(&self, next: &Transform) -> Transform {
        Transform { rot: self.rot * next.rot, pos: self.pos + self.rot * next.pos }
    }
}

/// How a joint moves its link.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
pub enum JointKind {
    /// About its axis (q in rad).
    #[default]
    Revolute,
    /// Along its axis (q in m).
    Prismatic,
}

/// One joint and the link it moves.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Link {
    /// Its joint frame J's origin in the previous link's frame (the base frame for the
    /// first link) \[m].
    pub origin_position: Vec3,
    /// …and J's rotation in it.
    pub origin_rotation: Mat3,
    /// The joint's axis in J (a unit vector): the link turns about it through J's
    /// origin, or slides along it.
    pub axis: Vec3,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Added to q before moving the link \[rad or m].
    pub offset: f64,
    /// Joint position limits \[rad or m].
    pub q_min: f64,
    /// …and upper limit.
    pub q_max: f64,
    /// Link mass \[kg].
    pub mass: f64,
    /// Centre of mass in this link's frame L \[m].
    pub com: Vec3,
    /// Inertia about the centre of mass, axes of this link's frame L [kg m²].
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
    /// Symmetric joint torque (force, prismatic) limit [N m or N]; `f64::INFINITY` for none.
    pub torque_limit: f64,
    /// Joint speed limit |q̇| ≤ v \[rad/s or m/s]; `f64::INFINITY` for none.
    pub velocity_limit: f64,
    /// Joint acceleration limit |q̈| ≤ a [rad/s² or m/s²]; `f64::INFINITY` for none.
    pub acceleration_limit: f64,
    /// `Some(q)`: the joint is locked at q and its link rides on the previous one.
    pub locked: Option<f64>,
}

impl Default for Link {
    /// A massless revolute joint about z at the previous link's frame, without
    /// friction or limits (a template to set fields on).
    fn default() -> Self {
        Self {
            origin_position: Vec3::zeros(),
            origin_rotation: Mat3::identity(),
            axis: Vec3::z(),
            kind: JointKind::Revolute,
            offset: 0.0,
            q_min: f64::NEG_INFINITY,
            q_max: f64::INFINITY,
            mass: 0.0,
            com: Vec3::zeros(),
            inertia: Mat3::zeros(),
            jm: 0.0,
            gear: 1.0,
            viscous: 0.0,
            coulomb_pos: 0.0,
            coulomb_neg: 0.0,
            torque_limit: f64::INFINITY,
            velocity_limit: f64::INFINITY,
            acceleration_limit: f64::INFINITY,
            locked: None,
        }
    }
}

impl Link {
    /// The joint's motion at joint value `q` (offset added): link frame L in joint
    /// frame J. Exact for q + offset = 0.
    pub(crate) fn motion(&self, q: f64) -> Transform {
        let th = q + self.offset;
        let (rot, pos) = match self.kind {
            // About z (every DH joint): Rz directly, exact in its z row and column.
            JointKind::Revolute if self.axis == Vec3::z() => (crate::math::rot_z(th), Vec3::zeros()),
            JointKind::Revolute => (crate::math::axis_rotation(&self.axis, th), Vec3::zeros()),
            JointKind::Prismatic => (Mat3::identity(), self.axis * th),
        };
        Transform { rot, pos }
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

/// Mass properties of rigidly joined parts, summed in one frame: Σm, Σm·c and the
/// inertia about the frame's origin; [`MassSum::total`] gives them back about the
/// common centre of mass.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct MassSum {
    mass: f64,
    moment: Vec3,
    about_origin: Mat3,
}

impl MassSum {
    /// Adds a part of mass `m` centred at `c` with inertia `inertia` about `c` (all in
    /// the frame's axes).
    pub fn add(&mut self, m: f64, c: Vec3, inertia: Mat3) {
        self.mass += m;
        self.moment += c * m;
        self.about_origin += inertia + (Mat3::identity() * c.norm_squared() - c * c.transpose()) * m;
    }

    /// (mass, centre of mass, inertia about it). A massless sum may still have
    /// inertia (the PUMA's first link); its centre is the origin.
    pub fn total(&self) -> (f64, Vec3, Mat3) {
        let m = self.mass;
        let c = if m > 0.0 { self.moment / m } else { Vec3::zeros() };
        (m, c, self.about_origin - (Mat3::identity() * c.norm_squared() - c * c.transpose()) * m)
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

/// A serial chain of revolute and prismatic joints placed in the world.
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
    /// The flange (the chain's end frame: a DH chain's last DH frame, a URDF chain's
    /// tip link) in the last link's frame.
    pub flange_position: Vec3,
    /// …and its rotation.
    pub flange_rotation: Mat3,
    /// Tool frame relative to the flange.
    pub tool_position: Vec3,
    /// Tool rotation relative to the flange.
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
            let finite =
                [l.offset, l.mass, l.jm, l.gear, l.viscous, l.coulomb_pos, l.coulomb_neg].iter().all(|v| v.is_finite())
                    && l.com.iter().all(|v| v.is_finite())
                    && l.inertia.iter().all(|v| v.is_finite());
            if !finite {
                return Err(bad("a parameter is NaN or infinite"));
            }
            if !is_frame(&l.origin_position, &l.origin_rotation) {
                return Err(bad("its joint frame is not finite or not a rotation (RᵀR ≠ I or det R < 0)"));
            }
            if !((l.axis.norm() - 1.0).abs() < 1e-9) {
                return Err(bad("its axis must be a unit vector"));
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
            if let Some(q) = l.locked {
                if !q.is_finite() {
                    return Err(bad("locked position is not finite"));
                }
                // Locked is held there: the joint must be able to be there.
                if q < l.q_min || q > l.q_max {
                    return Err(bad(&format!(
                        "locked at {} rad, outside its range [{}, {}] rad",
                        crate::math::human(q),
                        crate::math::human(l.q_min),
                        crate::math::human(l.q_max)
                    )));
                }
            }
            if l.gear == 0.0 {
                return Err(bad(
                    "gear ratio must not be 0 (the motor's inertia and friction reach the joint times it)",
                ));
            }
        }
        if self.active_joints().is_empty() {
            return Err(bad_all(&self.name));
        }
        for (frame, p, r) in [
            ("base", &self.base_position, &self.base_rotation),
            ("flange", &self.flange_position, &self.flange_rotation),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Each unusable joint value of a preset named by its joint, the rest accepted.
    #[test]
    fn every_unusable_joint_value_is_named_by_its_joint() {
        let good = crate::robot::puma560::puma560();
        good.validate().unwrap();
        let with = |j: usize, f: &dyn Fn(&mut Link)| {
            let mut r = good.clone();
            f(&mut r.links[j]);
            r.validate().err().map(|e| e.to_string())
        };
        let (lo, hi) = (good.links[3].q_min, good.links[3].q_max);
        type Edit<'a> = &'a dyn Fn(&mut Link);
        let cases: [(usize, Edit, &str); 8] = [
            (3, &|l| l.locked = Some(hi + 1e-9), "joint 4: locked at"),
            (3, &|l| l.locked = Some(lo - 1.0), "outside its range"),
            (3, &|l| l.locked = Some(f64::NAN), "joint 4: locked position is not finite"),
            (1, &|l| l.gear = 0.0, "joint 2: gear ratio must not be 0"),
            (2, &|l| l.mass = -1.0, "joint 3: mass, rotor inertia and viscous friction must be ≥ 0"),
            (0, &|l| (l.q_min, l.q_max) = (1.0, -1.0), "joint 1: q_min must not exceed q_max"),
            (5, &|l| l.velocity_limit = 0.0, "joint 6: velocity limit must be > 0"),
            (4, &|l| l.coulomb_neg = 1.0, "joint 5: Coulomb friction needs"),
        ];
        for (j, f, what) in cases {
            let e = with(j, f).unwrap_or_else(|| panic!("accepted: {what}"));
            assert!(e.contains(what), "{e}");
        }
        // Locked at either end of its range, or a negative gear (the motor turning the
        // other way): usable.
        let oks: [Edit; 3] = [&|l| l.locked = Some(l.q_min), &|l| l.locked = Some(l.q_max), &|l| l.gear = -62.6];
        for ok in oks {
            assert_eq!(with(3, ok), None);
        }
    }
}
