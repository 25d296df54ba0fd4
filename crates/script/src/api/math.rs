//! Units, jets (functions of s with exact derivatives) and rotations.

use crate::values::{Res, Rotation, as_jet, check_rotation, err, mat3, numbers, vec3};
use cotopp::math::{Mat3, rot_x, rot_y, rot_z};
use cotopp::task::jet::{Jet, JetRot};
use rhai::{Array, Dynamic, Engine};

/// Registers the unit conversions.
pub(super) fn register_units(e: &mut Engine) {
    e.register_fn("deg", |x: f64| x.to_radians());
    e.register_fn("deg", |x: i64| (x as f64).to_radians());
    e.register_fn("deg", |a: Array| -> Res<Array> {
        Ok(numbers(&Dynamic::from(a), "deg(...)")?.into_iter().map(|v| Dynamic::from(v.to_radians())).collect())
    });
}

pub(super) fn register_jets(e: &mut Engine) {
    e.register_fn("+", |a: Jet, b: Jet| a + b)
        .register_fn("-", |a: Jet, b: Jet| a - b)
        .register_fn("*", |a: Jet, b: Jet| a * b)
        .register_fn("/", |a: Jet, b: Jet| a / b)
        .register_fn("-", |a: Jet| -a)
        .register_fn("+", |a: Jet| a)
        .register_fn("**", |a: Jet, b: Jet| a.pow(b));
    macro_rules! mixed {
        ($t:ty) => {
            e.register_fn("+", |a: Jet, b: $t| a + Jet::constant(b as f64))
                .register_fn("+", |a: $t, b: Jet| Jet::constant(a as f64) + b)
                .register_fn("-", |a: Jet, b: $t| a - Jet::constant(b as f64))
                .register_fn("-", |a: $t, b: Jet| Jet::constant(a as f64) - b)
                .register_fn("*", |a: Jet, b: $t| a * (b as f64))
                .register_fn("*", |a: $t, b: Jet| b * (a as f64))
                .register_fn("/", |a: Jet, b: $t| a * (1.0 / b as f64))
                .register_fn("/", |a: $t, b: Jet| Jet::constant(a as f64) / b)
                .register_fn("**", |a: Jet, b: $t| a.powf(b as f64))
                .register_fn("**", |a: $t, b: Jet| Jet::constant(a as f64).pow(b))
                .register_fn("<", |a: Jet, b: $t| a.v < b as f64)
                .register_fn(">", |a: Jet, b: $t| a.v > b as f64)
                .register_fn("<=", |a: Jet, b: $t| a.v <= b as f64)
                .register_fn(">=", |a: Jet, b: $t| a.v >= b as f64)
                .register_fn("pow", |a: Jet, b: $t| a.powf(b as f64))
                .register_fn("atan", |y: Jet, x: $t| y.atan2(Jet::constant(x as f64)))
                .register_fn("atan", |y: $t, x: Jet| Jet::constant(y as f64).atan2(x));
        };
    }
    mixed!(f64);
    mixed!(i64);
    e.register_fn("<", |a: Jet, b: Jet| a.v < b.v).register_fn(">", |a: Jet, b: Jet| a.v > b.v);
    e.register_fn("pow", |a: Jet, b: Jet| a.pow(b)).register_fn("atan", |y: Jet, x: Jet| y.atan2(x));
    for (name, f) in [
        ("sin", Jet::sin as fn(Jet) -> Jet),
        ("cos", Jet::cos),
        ("tan", Jet::tan),
        ("sqrt", Jet::sqrt),
        ("exp", Jet::exp),
        ("ln", Jet::ln),
        ("asin", Jet::asin),
        ("acos", Jet::acos),
        ("atan", Jet::atan),
        ("sinh", Jet::sinh),
        ("cosh", Jet::cosh),
        ("tanh", Jet::tanh),
        ("abs", Jet::abs),
    ] {
        e.register_fn(name, f);
    }
    e.register_get("value", |j: &mut Jet| j.v);
    e.register_fn("to_string", |j: &mut Jet| format!("Jet({}, {}, {})", j.v, j.d, j.dd));
    e.register_fn("to_debug", |j: &mut Jet| format!("Jet({}, {}, {})", j.v, j.d, j.dd));
}

pub(super) fn register_rotations(e: &mut Engine) {
    for (name, f, jf) in [
        ("rot_x", rot_x as fn(f64) -> Mat3, JetRot::rot_x as fn(Jet) -> JetRot),
        ("rot_y", rot_y, JetRot::rot_y),
        ("rot_z", rot_z, JetRot::rot_z),
    ] {
        e.register_fn(name, move |a: f64| -> Res<Rotation> {
            if !a.is_finite() {
                return err(format!("{name}: the angle must be a finite number, got {}", cotopp::math::human(a)));
            }
            Ok(Rotation(f(a)))
        });
        e.register_fn(name, move |a: i64| Rotation(f(a as f64)));
        e.register_fn(name, move |a: Jet| jf(a));
    }
    e.register_fn("identity", || Rotation(Mat3::identity()));
    // Roll about x, then pitch about y, then yaw about z (fixed axes): Rz·Ry·Rx.
    e.register_fn("rpy", |r: Dynamic, p: Dynamic, y: Dynamic| -> Res<Dynamic> {
        let (jr, jp, jy) = (as_jet(&r), as_jet(&p), as_jet(&y));
        let (Some(jr), Some(jp), Some(jy)) = (jr, jp, jy) else {
            return err("rpy(roll, pitch, yaw) takes numbers or functions of s");
        };
        let any_jet = [&r, &p, &y].iter().any(|d| d.is::<Jet>());
        let m = JetRot::rot_z(jy) * JetRot::rot_y(jp) * JetRot::rot_x(jr);
        if any_jet {
            return Ok(Dynamic::from(m));
        }
        check_rotation(m.split().0, "rpy(roll, pitch, yaw) with these angles").map(Dynamic::from)
    });
    e.register_fn("axis_angle", |axis: Array, angle: Dynamic| -> Res<Dynamic> {
        let ax = vec3(&Dynamic::from(axis), "axis")?;
        if ax.norm() == 0.0 {
            return err("the rotation axis must not be zero");
        }
        let ax = ax.normalize();
        let Some(a) = as_jet(&angle) else { return err("the angle must be a number or a function of s") };
        let m = JetRot::exp(&[a * ax.x, a * ax.y, a * ax.z]);
        if angle.is::<Jet>() {
            return Ok(Dynamic::from(m));
        }
        check_rotation(m.split().0, "axis_angle(axis, angle) with these numbers").map(Dynamic::from)
    });
    e.register_fn("matrix", |rows: Array| -> Res<Rotation> {
        check_rotation(mat3(&Dynamic::from(rows), "rotation matrix")?, "the matrix")
    });
    e.register_fn("*", |a: Rotation, b: Rotation| Rotation(a.0 * b.0))
        .register_fn("*", |a: JetRot, b: JetRot| a * b)
        .register_fn("*", |a: JetRot, b: Rotation| a * JetRot::constant(&b.0))
        .register_fn("*", |a: Rotation, b: JetRot| JetRot::constant(&a.0) * b);
    e.register_fn("*", |a: Rotation, v: Array| -> Res<Array> {
        let r = a.0 * vec3(&Dynamic::from(v), "vector")?;
        Ok(vec![Dynamic::from(r.x), Dynamic::from(r.y), Dynamic::from(r.z)])
    });
    e.register_fn("transpose", |a: Rotation| Rotation(a.0.transpose()));
}
