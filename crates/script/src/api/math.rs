//! Units, jets (functions of s with exact derivatives) and rotations.

use crate::values::{Res, Rotation, as_jet, check_rotation, err, mat3, numbers, vec3};
use cotopp::math::{Mat3, Vec3, rot_x, rot_y, rot_z};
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

/// The binary arithmetic a script does on jets. The registered operators and
/// compiled paths (`crate::path::native`) both call these, so both give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Arith {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
}

impl Arith {
    pub(crate) fn jets(self, a: Jet, b: Jet) -> Jet {
        match self {
            Arith::Add => a + b,
            Arith::Sub => a - b,
            Arith::Mul => a * b,
            Arith::Div => a / b,
            Arith::Pow => a.pow(b),
            Arith::Atan2 => a.atan2(b),
        }
    }

    /// Jet ⊗ number (an integer converts to f64 first).
    pub(crate) fn jet_num(self, a: Jet, b: f64) -> Jet {
        match self {
            Arith::Add => a + Jet::constant(b),
            Arith::Sub => a - Jet::constant(b),
            Arith::Mul => a * b,
            Arith::Div => a * (1.0 / b),
            Arith::Pow => a.powf(b),
            Arith::Atan2 => a.atan2(Jet::constant(b)),
        }
    }

    /// Number ⊗ jet.
    pub(crate) fn num_jet(self, a: f64, b: Jet) -> Jet {
        match self {
            Arith::Mul => b * a,
            _ => self.jets(Jet::constant(a), b),
        }
    }
}

/// The operators and two-argument functions on jets: (name, operation, whether
/// number ⊗ jet exists too — `pow(2, s)` does not, `2 ** s` does).
pub(crate) const JET_ARITH: [(&str, Arith, bool); 7] = [
    ("+", Arith::Add, true),
    ("-", Arith::Sub, true),
    ("*", Arith::Mul, true),
    ("/", Arith::Div, true),
    ("**", Arith::Pow, true),
    ("pow", Arith::Pow, false),
    ("atan", Arith::Atan2, true),
];

/// A one-argument function: its name, of a jet, and the f64 function Rhai's own
/// library has under that name (compiled paths fold constants with it).
pub(crate) type JetFunction = (&'static str, fn(Jet) -> Jet, fn(f64) -> f64);

/// The one-argument functions on jets.
pub(crate) const JET_FUNCTIONS: [JetFunction; 13] = [
    ("sin", Jet::sin, f64::sin),
    ("cos", Jet::cos, f64::cos),
    ("tan", Jet::tan, f64::tan),
    ("sqrt", Jet::sqrt, f64::sqrt),
    ("exp", Jet::exp, f64::exp),
    ("ln", Jet::ln, f64::ln),
    ("asin", Jet::asin, f64::asin),
    ("acos", Jet::acos, f64::acos),
    ("atan", Jet::atan, f64::atan),
    ("sinh", Jet::sinh, f64::sinh),
    ("cosh", Jet::cosh, f64::cosh),
    ("tanh", Jet::tanh, f64::tanh),
    ("abs", Jet::abs, f64::abs),
];

pub(super) fn register_jets(e: &mut Engine) {
    e.register_fn("-", |a: Jet| -a).register_fn("+", |a: Jet| a);
    for (name, op, num_first) in JET_ARITH {
        e.register_fn(name, move |a: Jet, b: Jet| op.jets(a, b))
            .register_fn(name, move |a: Jet, b: f64| op.jet_num(a, b))
            .register_fn(name, move |a: Jet, b: i64| op.jet_num(a, b as f64));
        if num_first {
            e.register_fn(name, move |a: f64, b: Jet| op.num_jet(a, b))
                .register_fn(name, move |a: i64, b: Jet| op.num_jet(a as f64, b));
        }
    }
    macro_rules! compare {
        ($t:ty) => {
            e.register_fn("<", |a: Jet, b: $t| a.v < b as f64)
                .register_fn(">", |a: Jet, b: $t| a.v > b as f64)
                .register_fn("<=", |a: Jet, b: $t| a.v <= b as f64)
                .register_fn(">=", |a: Jet, b: $t| a.v >= b as f64);
        };
    }
    compare!(f64);
    compare!(i64);
    e.register_fn("<", |a: Jet, b: Jet| a.v < b.v).register_fn(">", |a: Jet, b: Jet| a.v > b.v);
    for (name, f, _) in JET_FUNCTIONS {
        e.register_fn(name, f);
    }
    e.register_get("value", |j: &mut Jet| j.v);
    e.register_fn("to_string", |j: &mut Jet| format!("Jet({}, {}, {})", j.v, j.d, j.dd));
    e.register_fn("to_debug", |j: &mut Jet| format!("Jet({}, {}, {})", j.v, j.d, j.dd));
}

/// A rotation about a frame axis: its name, of a number, of a jet.
pub(crate) type AxisRotation = (&'static str, fn(f64) -> Mat3, fn(Jet) -> JetRot);

pub(crate) const AXIS_ROTATIONS: [AxisRotation; 3] =
    [("rot_x", rot_x, JetRot::rot_x), ("rot_y", rot_y, JetRot::rot_y), ("rot_z", rot_z, JetRot::rot_z)];

/// Roll about x, then pitch about y, then yaw about z (fixed axes): Rz·Ry·Rx; a
/// function of s if any angle is one.
pub(crate) fn rpy(r: Dynamic, p: Dynamic, y: Dynamic) -> Res<Dynamic> {
    let (jr, jp, jy) = (as_jet(&r), as_jet(&p), as_jet(&y));
    let (Some(jr), Some(jp), Some(jy)) = (jr, jp, jy) else {
        return err("rpy(roll, pitch, yaw) takes numbers or functions of s");
    };
    let any_jet = [&r, &p, &y].iter().any(|d| d.is::<Jet>());
    let m = rpy_jets(jr, jp, jy);
    if any_jet {
        return Ok(Dynamic::from(m));
    }
    check_rotation(m.split().0, "rpy(roll, pitch, yaw) with these angles").map(Dynamic::from)
}

/// The rotation by `angle` about `axis`; a function of s if the angle is one.
pub(crate) fn axis_angle(axis: Array, angle: Dynamic) -> Res<Dynamic> {
    let ax = unit_axis(axis)?;
    let Some(a) = as_jet(&angle) else { return err("the angle must be a number or a function of s") };
    let m = axis_angle_jets(ax, a);
    if angle.is::<Jet>() {
        return Ok(Dynamic::from(m));
    }
    check_rotation(m.split().0, "axis_angle(axis, angle) with these numbers").map(Dynamic::from)
}

/// Rz(yaw)·Ry(pitch)·Rx(roll) of jets.
pub(crate) fn rpy_jets(roll: Jet, pitch: Jet, yaw: Jet) -> JetRot {
    JetRot::rot_z(yaw) * JetRot::rot_y(pitch) * JetRot::rot_x(roll)
}

/// `axis_angle`'s axis: three finite numbers, not all zero, normalised.
pub(crate) fn unit_axis(axis: Array) -> Res<Vec3> {
    let ax = vec3(&Dynamic::from(axis), "axis")?;
    if ax.norm() == 0.0 {
        return err("the rotation axis must not be zero");
    }
    Ok(ax.normalize())
}

/// The rotation by angle `a` about the unit axis `ax`, of a jet.
pub(crate) fn axis_angle_jets(ax: Vec3, a: Jet) -> JetRot {
    JetRot::exp(&[a * ax.x, a * ax.y, a * ax.z])
}

/// `rot_x(a)` and its kin of a number: a finite angle, else an error naming it.
pub(crate) fn axis_rotation(name: &str, f: fn(f64) -> Mat3, a: f64) -> Res<Rotation> {
    if !a.is_finite() {
        return err(format!("{name}: the angle must be a finite number, got {}", cotopp::math::human(a)));
    }
    Ok(Rotation(f(a)))
}

pub(super) fn register_rotations(e: &mut Engine) {
    for (name, f, jf) in AXIS_ROTATIONS {
        e.register_fn(name, move |a: f64| axis_rotation(name, f, a));
        e.register_fn(name, move |a: i64| Rotation(f(a as f64)));
        e.register_fn(name, move |a: Jet| jf(a));
    }
    e.register_fn("identity", || Rotation(Mat3::identity()));
    e.register_fn("rpy", rpy);
    e.register_fn("axis_angle", axis_angle);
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
