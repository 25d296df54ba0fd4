//! Standard Denavit–Hartenberg rows, in the general joint-frame form of
//! [`Robot`]: DH frame i = frame i−1 · Rz(q_i + offset) · Tz(d) · Tx(a) · Rx(α).
//! The part after the joint's turn, D_i = Tz(d)·Tx(a)·Rx(α), becomes the next joint's
//! frame (the last one, the flange), and each link's mass properties move from its
//! DH frame into its link frame L_i (= DH frame i · D_i⁻¹).

use super::model::{JointKind, Link, Robot};
use crate::math::{Mat3, Vec3};

/// One standard DH row's constant part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dh {
    /// Offset along the previous z axis \[m].
    pub d: f64,
    /// Length along the new x axis \[m].
    pub a: f64,
    /// Twist about the new x axis \[rad].
    pub alpha: f64,
}

impl Dh {
    /// D = Tz(d)·Tx(a)·Rx(α) as (rotation, translation); exact for the usual twists 0
    /// and ±π/2.
    pub fn transform(&self) -> (Mat3, Vec3) {
        use std::f64::consts::FRAC_PI_2;
        let (sa, ca) = match self.alpha {
            0.0 => (0.0, 1.0),
            a if a == FRAC_PI_2 => (1.0, 0.0),
            a if a == -FRAC_PI_2 => (-1.0, 0.0),
            a => a.sin_cos(),
        };
        (Mat3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca), Vec3::new(self.a, 0.0, self.d))
    }
}

/// The robot of DH `rows`, base and tool at the identity. Each row's link gives the
/// joint's offset, limits, actuator and friction, and its mass properties in its DH
/// frame i; its joint frame, axis and kind are set here (revolute about z).
pub fn robot(name: &str, rows: &[(Dh, Link)]) -> Robot {
    let mut before = (Mat3::identity(), Vec3::zeros());
    let links = rows
        .iter()
        .map(|(dh, l)| {
            let (rd, pd) = dh.transform();
            let link = Link {
                origin_rotation: before.0,
                origin_position: before.1,
                axis: Vec3::z(),
                kind: JointKind::Revolute,
                com: pd + rd * l.com,
                inertia: rd * l.inertia * rd.transpose(),
                ..l.clone()
            };
            before = (rd, pd);
            link
        })
        .collect();
    Robot {
        name: name.into(),
        links,
        base_position: Vec3::zeros(),
        base_rotation: Mat3::identity(),
        flange_position: before.1,
        flange_rotation: before.0,
        tool_position: Vec3::zeros(),
        tool_rotation: Mat3::identity(),
    }
}
