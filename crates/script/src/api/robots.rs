//! Robots: DH links, the presets, locked joints and tool frames.

use crate::values::{Res, Rotation, err, keys, mat3, num, numbers, vec3};
use cotopp::math::{Mat3, Vec3};
use cotopp::robot::dh::{self, Dh};
use cotopp::robot::{Link, Robot, puma560, puma560_3dof};
use rhai::{Array, Dynamic, Engine, Map};

const LINK_KEYS: [&str; 18] = [
    "d",
    "a",
    "alpha",
    "offset",
    "q_min",
    "q_max",
    "mass",
    "com",
    "inertia",
    "jm",
    "gear",
    "viscous",
    "coulomb",
    "torque_limit",
    "velocity_limit",
    "acceleration_limit",
    "locked",
    "name",
];

/// One DH row of `robot(name, [..])`, its mass properties in its DH frame.
fn link(m: Map) -> Res<(Dh, Link)> {
    let get = keys(&m, &LINK_KEYS, "link")?;
    let f = |k: &str, default: Option<f64>| -> Res<f64> {
        match (get(k), default) {
            (Some(v), _) => num(v, k),
            (None, Some(d)) => Ok(d),
            (None, None) => err(format!("a link needs '{k}'")),
        }
    };
    let coulomb = match get("coulomb") {
        Some(v) => {
            let c = numbers(v, "coulomb")?;
            if c.len() != 2 {
                return err("coulomb needs [positive-direction, negative-direction] torques");
            }
            (c[0], c[1])
        }
        None => (0.0, 0.0),
    };
    let dh = Dh { d: f("d", None)?, a: f("a", None)?, alpha: f("alpha", None)? };
    if ![dh.d, dh.a, dh.alpha].iter().all(|v| v.is_finite()) {
        return err("d, a and alpha must be finite numbers");
    }
    let link = Link {
        offset: f("offset", Some(0.0))?,
        q_min: f("q_min", Some(f64::NEG_INFINITY)).or_else(|_| err("q_min must be a number"))?,
        q_max: f("q_max", Some(f64::INFINITY))?,
        mass: f("mass", Some(0.0))?,
        com: get("com").map_or(Ok(Vec3::zeros()), |v| vec3(v, "com"))?,
        inertia: get("inertia").map_or(Ok(Mat3::zeros()), |v| mat3(v, "inertia"))?,
        jm: f("jm", Some(0.0))?,
        gear: f("gear", Some(1.0))?,
        viscous: f("viscous", Some(0.0))?,
        coulomb_pos: coulomb.0,
        coulomb_neg: coulomb.1,
        torque_limit: f("torque_limit", Some(f64::INFINITY))?,
        velocity_limit: f("velocity_limit", Some(f64::INFINITY))?,
        acceleration_limit: f("acceleration_limit", Some(f64::INFINITY))?,
        locked: get("locked").map(|v| num(v, "locked")).transpose()?,
        ..Link::default()
    };
    Ok((dh, link))
}

pub(super) fn preset(name: &str) -> Res<Robot> {
    cotopp::robot::preset(name).map_or_else(
        || err(format!("unknown robot preset '{name}' (known: {})", cotopp::robot::PRESETS.join(", "))),
        Ok,
    )
}

/// Registers the robot functions.
pub(super) fn register(e: &mut Engine) {
    e.register_fn("puma560", puma560);
    e.register_fn("puma560_3dof", puma560_3dof);
    e.register_fn("ur5e", cotopp::robot::ur5e);
    e.register_fn("panda", cotopp::robot::panda);
    e.register_fn("preset", |name: &str| preset(name));
    e.register_fn("robot", |name: &str, links: Array| -> Res<Robot> {
        let mut ls = Vec::new();
        for (k, l) in links.into_iter().enumerate() {
            let Some(m) = l.try_cast::<Map>() else {
                return err(format!("link {} must be a map #{{ d: .., a: .., alpha: .., … }}", k + 1));
            };
            ls.push(link(m).map_err(|e| format!("link {}: {}", k + 1, crate::describe_plain(&e)))?);
        }
        let r = dh::robot(name, &ls);
        r.validate().map_err(|e| e.to_string())?;
        Ok(r)
    });
    e.register_fn("lock", |r: Robot, joint: i64, value: f64| -> Res<Robot> {
        let mut r = r;
        let n = r.dof() as i64;
        if joint < 1 || joint > n {
            return err(format!("joint {joint} does not exist: '{}' has joints 1..{n}", r.name));
        }
        r.links[(joint - 1) as usize].locked = Some(value);
        r.validate().map_err(|e| e.to_string())?;
        Ok(r)
    });
    e.register_fn("tool", |r: Robot, p: Array| -> Res<Robot> {
        let mut r = r;
        r.tool_position = vec3(&Dynamic::from(p), "tool position")?;
        Ok(r)
    });
    e.register_fn("tool", |r: Robot, p: Array, rot: Rotation| -> Res<Robot> {
        let mut r = r;
        r.tool_position = vec3(&Dynamic::from(p), "tool position")?;
        r.tool_rotation = rot.0;
        Ok(r)
    });
    e.register_get("joints", |r: &mut Robot| r.dof() as i64);
    // Per-joint values on a robot already built (a preset, a URDF): one number for
    // every joint, or one per joint of the chain.
    for field in JointField::ALL {
        e.register_fn(field.name(), move |r: Robot, v: Dynamic| per_joint(r, field, &v));
    }
    // A kinematic-only robot: speed and acceleration limits alone.
    e.register_fn("no_torque_limit", |r: Robot| {
        let mut r = r;
        r.links.iter_mut().for_each(|l| l.torque_limit = f64::INFINITY);
        r
    });
}

/// A per-joint value a script may set on a built robot.
#[derive(Clone, Copy)]
enum JointField {
    Torque,
    Velocity,
    Acceleration,
    MotorInertia,
    Gear,
    Viscous,
    Coulomb,
}

impl JointField {
    const ALL: [JointField; 7] = [
        Self::Torque,
        Self::Velocity,
        Self::Acceleration,
        Self::MotorInertia,
        Self::Gear,
        Self::Viscous,
        Self::Coulomb,
    ];

    /// The script function that sets it.
    fn name(self) -> &'static str {
        match self {
            Self::Torque => "torque_limit",
            Self::Velocity => "velocity_limit",
            Self::Acceleration => "acceleration_limit",
            Self::MotorInertia => "motor_inertia",
            Self::Gear => "gear",
            Self::Viscous => "viscous",
            Self::Coulomb => "coulomb",
        }
    }

    fn set(self, l: &mut Link, v: f64) {
        match self {
            Self::Torque => l.torque_limit = v,
            Self::Velocity => l.velocity_limit = v,
            Self::Acceleration => l.acceleration_limit = v,
            Self::MotorInertia => l.jm = v,
            Self::Gear => l.gear = v,
            Self::Viscous => l.viscous = v,
            // Symmetric: ±v for motion either way.
            Self::Coulomb => (l.coulomb_pos, l.coulomb_neg) = (v, -v),
        }
    }
}

/// `robot.velocity_limit(v)` and its kin: `v` a number for every joint or an array
/// with one per joint of the chain (locked ones included, as `robot(..)` lists them).
fn per_joint(mut r: Robot, field: JointField, v: &Dynamic) -> Res<Robot> {
    let (n, name) = (r.dof(), field.name());
    let values = if v.is_array() { numbers(v, name)? } else { vec![num(v, name)?; n] };
    if values.len() != n {
        return err(format!("{name} needs one number or {n} (one per joint of '{}'), got {}", r.name, values.len()));
    }
    for (l, v) in r.links.iter_mut().zip(values) {
        field.set(l, v);
    }
    r.validate().map_err(|e| e.to_string())?;
    Ok(r)
}
