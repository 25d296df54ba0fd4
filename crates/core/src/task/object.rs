//! The carried rigid object.

use crate::math::{Mat3, Vec3};

/// Mass and inertia of the object; its centre of mass is the object frame's origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// \[kg]
    pub mass: f64,
    /// Inertia about the centre of mass in the object frame [kg m²].
    pub inertia: Mat3,
}

impl Object {
    /// Uniform solid sphere of the given mass and diameter: I = 0.4·m·r².
    pub fn sphere(mass: f64, diameter: f64) -> Self {
        let r = 0.5 * diameter;
        Self { mass, inertia: Mat3::from_diagonal_element(0.4 * mass * r * r) }
    }

    /// Uniform solid box with side lengths (x, y, z).
    pub fn cuboid(mass: f64, size: Vec3) -> Self {
        let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
        Self { mass, inertia: Mat3::from_diagonal(&(Vec3::new(y2 + z2, x2 + z2, x2 + y2) * (mass / 12.0))) }
    }
}
