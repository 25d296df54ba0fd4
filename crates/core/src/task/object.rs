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

/// Limits on the object's motion (for fragile or liquid loads): the speed |ṗ| and the
/// acceleration |p̈| of its centre, and its angular speed |ω|; `None`: no limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectLimits {
    /// |ṗ| \[m/s].
    pub speed: Option<f64>,
    /// |p̈| [m/s²] (met within an inscribed polygon: [`ACCELERATION_SIDES`]).
    pub acceleration: Option<f64>,
    /// |ω| \[rad/s].
    pub angular_speed: Option<f64>,
}

/// The acceleration limit |p̈| ≤ a is a disc in the plane of the path's tangent and
/// normal, p̈ = a_t·t + a_n·n with a_t = |P′|·s̈ + (P″·t)·ṡ² and a_n = |P″ − (P″·t)t|·ṡ²
/// ≥ 0; the canonical form takes it as this many rows |cos φ_k·a_t + sin φ_k·a_n| ≤
/// a·cos(π/(2·sides)), φ_k = (k + ½)·π/sides: a regular 2·sides-gon inscribed in the
/// disc, exact along the tangent, at most 1 − cos(π/32) = 0.48 % inside it elsewhere.
pub const ACCELERATION_SIDES: usize = 16;

/// The polygon's inradius over the disc's radius, cos(π/(2·sides)): each row's bound
/// is the acceleration limit times this.
pub fn acceleration_inscribed() -> f64 {
    (std::f64::consts::PI / (2 * ACCELERATION_SIDES) as f64).cos()
}

impl ObjectLimits {
    /// Whether any limit is set.
    pub fn any(&self) -> bool {
        self.speed.is_some() || self.acceleration.is_some() || self.angular_speed.is_some()
    }
}
