//! Objects (mass and inertia) and grasps.

use crate::values::Rotation;
use crate::values::{Res, err, mat3, vec3};
use cotopp::math::{Mat3, Vec3};
use cotopp::task::{Grasp, Object};
use rhai::{Array, Dynamic, Engine};

/// Registers objects and grasps.
pub(super) fn register(e: &mut Engine) {
    let positive = |v: f64, what: &str| -> Res<f64> {
        if v > 0.0 && v.is_finite() { Ok(v) } else { err(format!("{what} must be > 0, got {v}")) }
    };
    e.register_fn("sphere", move |m: f64, d: f64| -> Res<Object> {
        Ok(Object::sphere(positive(m, "mass")?, positive(d, "diameter")?))
    });
    e.register_fn("cuboid", move |m: f64, size: Array| -> Res<Object> {
        let s = vec3(&Dynamic::from(size), "box size")?;
        if s.min() <= 0.0 {
            return err("box sides must be > 0");
        }
        Ok(Object::cuboid(positive(m, "mass")?, s))
    });
    e.register_fn("cylinder", move |m: f64, r: f64, h: f64| -> Res<Object> {
        let (m, r, h) = (positive(m, "mass")?, positive(r, "radius")?, positive(h, "height")?);
        let ix = m * (3.0 * r * r + h * h) / 12.0;
        Ok(Object { mass: m, inertia: Mat3::from_diagonal(&Vec3::new(ix, ix, 0.5 * m * r * r)) })
    });
    e.register_fn("object", move |m: f64, inertia: Dynamic| -> Res<Object> {
        let i = mat3(&inertia, "inertia")?;
        if !(m >= 0.0) {
            return err(format!("mass must be ≥ 0, got {m}"));
        }
        Ok(Object { mass: m, inertia: i })
    });
    e.register_get("mass", |o: &mut Object| o.mass);

    // Grasps.
    e.register_fn("point_grasp", |p: Array| -> Res<Grasp> {
        Ok(Grasp::Point(vec3(&Dynamic::from(p), "grasp point")?))
    });
    e.register_fn("rigid_grasp", |p: Array, r: Rotation| -> Res<Grasp> {
        Ok(Grasp::Rigid(vec3(&Dynamic::from(p), "grasp point")?, r.0))
    });
}
