//! What task scripts can call. Every function checks its arguments and returns a
//! script error (with the caller's line) instead of panicking.

use cotopp::math::{JVec, Mat3, Vec3, rot_x, rot_y, rot_z};
use cotopp::robot::{Link, Robot, puma560, puma560_3dof};
use cotopp::task::jet::{Jet, JetRot};
use cotopp::task::segments::{NativePath, Orientation, Segment, Spline3};
use cotopp::task::{Arm, Grasp, Object};
use rhai::{Array, Dynamic, Engine, EvalAltResult, FnPtr, Map};

type Res<T> = Result<T, Box<EvalAltResult>>;

fn err<T>(msg: impl Into<String>) -> Res<T> {
    Err(msg.into().into())
}

/// A constant rotation matrix.
#[derive(Clone, Copy, Debug)]
pub struct Rotation(pub Mat3);

/// What a script assigns to `task.path`.
#[derive(Clone)]
pub enum PathSpec {
    Script(FnPtr),
    /// Boxed: a native path is large, a function pointer small.
    Native(Box<NativePath>),
}

/// The task a script builds; turned into a [`cotopp::task::Task`] after the run.
#[derive(Clone, Default)]
pub struct TaskBuilder {
    pub name: String,
    pub arms: Vec<Arm>,
    pub object: Option<Object>,
    pub path: Option<PathSpec>,
    pub s_start: Option<f64>,
    pub s_end: Option<f64>,
    pub sd_start: f64,
    pub sd_end: f64,
    pub friction: bool,
    pub gravity: Option<Vec3>,
}

pub fn num(d: &Dynamic, what: &str) -> Res<f64> {
    d.as_float()
        .ok()
        .or_else(|| d.as_int().ok().map(|i| i as f64))
        .filter(|v| v.is_finite())
        .map_or_else(|| err(format!("{what} must be a finite number, got {}", describe_value(d))), Ok)
}

fn describe_value(d: &Dynamic) -> String {
    if d.is_float() || d.is_int() { d.to_string() } else { format!("a {}", d.type_name()) }
}

pub fn numbers(d: &Dynamic, what: &str) -> Res<Vec<f64>> {
    let Some(arr) = d.clone().try_cast::<Array>() else {
        return err(format!("{what} must be an array of numbers, got {}", describe_value(d)));
    };
    arr.iter().enumerate().map(|(k, e)| num(e, &format!("{what}[{}]", k + 1))).collect()
}

pub fn vec3(d: &Dynamic, what: &str) -> Res<Vec3> {
    let v = numbers(d, what)?;
    if v.len() != 3 {
        return err(format!("{what} needs 3 numbers [x, y, z], got {}", v.len()));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// A 3×3 matrix from [[..],[..],[..]] or a diagonal from [a, b, c].
fn mat3(d: &Dynamic, what: &str) -> Res<Mat3> {
    let Some(arr) = d.clone().try_cast::<Array>() else {
        return err(format!("{what} must be [a, b, c] or [[..], [..], [..]]"));
    };
    if arr.len() == 3 && arr.iter().all(|e| e.is_array()) {
        let mut m = Mat3::zeros();
        for (r, row) in arr.iter().enumerate() {
            let v = numbers(row, &format!("{what} row {}", r + 1))?;
            if v.len() != 3 {
                return err(format!("{what} row {} needs 3 numbers", r + 1));
            }
            for c in 0..3 {
                m[(r, c)] = v[c];
            }
        }
        return Ok(m);
    }
    let v = vec3(d, what)?;
    Ok(Mat3::from_diagonal(&v))
}

fn check_rotation(m: Mat3, what: &str) -> Res<Rotation> {
    if !cotopp::math::is_rotation(&m) {
        return err(format!("{what} is not a finite rotation matrix (RᵀR ≠ I, det R ≤ 0, or NaN)"));
    }
    Ok(Rotation(m))
}

/// Takes the keys of a map, refusing any not in `allowed` (typos are errors).
fn keys<'a>(m: &'a Map, allowed: &[&str], what: &str) -> Res<impl Fn(&str) -> Option<&'a Dynamic>> {
    for k in m.keys() {
        if !allowed.contains(&k.as_str()) {
            return err(format!("unknown {what} key '{k}' (expected one of: {})", allowed.join(", ")));
        }
    }
    Ok(move |k: &str| m.get(k))
}

const LINK_KEYS: [&str; 16] = [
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
    "locked",
    "name",
];

fn link(m: Map) -> Res<Link> {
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
    Ok(Link {
        d: f("d", None)?,
        a: f("a", None)?,
        alpha: f("alpha", None)?,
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
        locked: get("locked").map(|v| num(v, "locked")).transpose()?,
    })
}

fn preset(name: &str) -> Res<Robot> {
    match name {
        "puma560" => Ok(puma560()),
        "puma560-3dof" | "puma560_3dof" => Ok(puma560_3dof()),
        other => err(format!("unknown robot preset '{other}' (known: puma560, puma560-3dof)")),
    }
}

fn arm(m: Map) -> Res<Arm> {
    let get = keys(&m, &["robot", "base", "base_rotation", "seed", "grasp", "grasp_force_limit"], "arm")?;
    let robot: Robot = get("robot")
        .and_then(|v| v.clone().try_cast::<Robot>())
        .map_or_else(|| err("an arm needs 'robot' (e.g. puma560_3dof())"), Ok)?;
    let base = get("base").map_or(Ok(Vec3::zeros()), |v| vec3(v, "base"))?;
    let base_rot = match get("base_rotation") {
        None => Mat3::identity(),
        Some(v) => v
            .clone()
            .try_cast::<Rotation>()
            .map_or_else(|| err("base_rotation must be a rotation (rot_z(..), rpy(..), …)"), |r| Ok(r.0))?,
    };
    let grasp = get("grasp")
        .and_then(|v| v.clone().try_cast::<Grasp>())
        .map_or_else(|| err("an arm needs 'grasp' (point_grasp(..) or rigid_grasp(..))"), Ok)?;
    let seed_v = get("seed").map_or(Ok(vec![]), |v| numbers(v, "seed"))?;
    let n = robot.dof();
    let active = robot.active_joints();
    let seed: JVec = if seed_v.len() == n {
        let mut q = JVec::zeros();
        for (j, v) in seed_v.iter().enumerate() {
            q[j] = *v;
        }
        robot.expand(&active.iter().map(|&j| q[j]).collect::<Vec<_>>())
    } else if seed_v.len() == active.len() {
        robot.expand(&seed_v)
    } else if seed_v.is_empty() {
        robot.expand(&vec![0.0; active.len()])
    } else {
        return err(format!(
            "the seed has {} values; the robot has {} joints, {} of them moving",
            seed_v.len(),
            n,
            active.len()
        ));
    };
    let grasp_force_limit = match get("grasp_force_limit") {
        None => None,
        Some(v) => match v.as_float().ok().or_else(|| v.as_int().ok().map(|i| i as f64)) {
            Some(f) if f > 0.0 && f.is_finite() => Some(f),
            _ => return err(format!("grasp_force_limit must be a positive number of newtons, got {v}")),
        },
    };
    Ok(Arm { robot: robot.with_base(base, base_rot), seed, grasp, grasp_force_limit })
}

fn jet_or(d: &Dynamic) -> Option<Jet> {
    crate::path::as_jet(d)
}

/// Registers the whole task API.
pub fn register(e: &mut Engine) {
    e.register_type_with_name::<Jet>("Jet")
        .register_type_with_name::<JetRot>("PathRotation")
        .register_type_with_name::<Rotation>("Rotation")
        .register_type_with_name::<Robot>("Robot")
        .register_type_with_name::<Object>("Object")
        .register_type_with_name::<Grasp>("Grasp")
        .register_type_with_name::<Segment>("Segment")
        .register_type_with_name::<NativePath>("Path")
        .register_type_with_name::<Orientation>("Orientation")
        .register_type_with_name::<TaskBuilder>("Task");
    register_jets(e);
    register_rotations(e);

    // Units.
    e.register_fn("deg", |x: f64| x.to_radians());
    e.register_fn("deg", |x: i64| (x as f64).to_radians());
    e.register_fn("deg", |a: Array| -> Res<Array> {
        Ok(numbers(&Dynamic::from(a), "deg(...)")?.into_iter().map(|v| Dynamic::from(v.to_radians())).collect())
    });

    // Robots.
    e.register_fn("puma560", puma560);
    e.register_fn("puma560_3dof", puma560_3dof);
    e.register_fn("preset", |name: &str| preset(name));
    e.register_fn("robot", |name: &str, links: Array| -> Res<Robot> {
        let mut ls = Vec::new();
        for (k, l) in links.into_iter().enumerate() {
            let Some(m) = l.try_cast::<Map>() else {
                return err(format!("link {} must be a map #{{ d: .., a: .., alpha: .., … }}", k + 1));
            };
            ls.push(link(m).map_err(|e| format!("link {}: {}", k + 1, super::describe_plain(&e)))?);
        }
        let r = Robot {
            name: name.into(),
            links: ls,
            base_position: Vec3::zeros(),
            base_rotation: Mat3::identity(),
            tool_position: Vec3::zeros(),
            tool_rotation: Mat3::identity(),
        };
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

    // Objects.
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

    // Native path blocks.
    e.register_fn("line", |a: Array, b: Array| -> Res<Segment> {
        Ok(Segment::line(vec3(&Dynamic::from(a), "line start")?, vec3(&Dynamic::from(b), "line end")?)?)
    });
    e.register_fn("arc", |c: Array, start: Array, axis: Array, angle: f64| -> Res<Segment> {
        Ok(Segment::arc(
            vec3(&Dynamic::from(c), "arc centre")?,
            vec3(&Dynamic::from(start), "arc start")?,
            vec3(&Dynamic::from(axis), "arc axis")?,
            angle,
        )?)
    });
    e.register_fn("spline", |pts: Array| -> Res<Segment> {
        let v: Res<Vec<Vec3>> = pts.iter().enumerate().map(|(k, p)| vec3(p, &format!("waypoint {}", k + 1))).collect();
        Ok(Segment::Spline(Spline3::new(&v?)?))
    });
    e.register_fn("compose", |parts: Array| -> Res<NativePath> {
        let mut segs = Vec::new();
        for (k, p) in parts.into_iter().enumerate() {
            let t = p.type_name();
            segs.push(p.try_cast::<Segment>().map_or_else(
                || err(format!("compose: item {} is a {t}, not a segment (line, arc or spline)", k + 1)),
                Ok,
            )?);
        }
        Ok(NativePath::compose(segs)?)
    });
    e.register_fn("slerp", |a: Rotation, b: Rotation| Orientation::slerp(a.0, b.0));
    e.register_fn("rotation_spline", |keys: Array| -> Res<Orientation> {
        let mut ks = Vec::new();
        for (k, r) in keys.into_iter().enumerate() {
            ks.push(
                r.try_cast::<Rotation>()
                    .map_or_else(|| err(format!("rotation_spline: key {} is not a rotation", k + 1)), |r| Ok(r.0))?,
            );
        }
        Ok(Orientation::spline(&ks)?)
    });
    e.register_fn("with_rotation", |p: NativePath, o: Orientation| {
        let mut p = p;
        p.orientation = o;
        p
    });
    e.register_fn("with_rotation", |p: NativePath, r: Rotation| {
        let mut p = p;
        p.orientation = Orientation::Constant(r.0);
        p
    });
    e.register_get("length", |p: &mut NativePath| p.length());

    // The task.
    e.register_fn("task", |name: &str| TaskBuilder { name: name.into(), ..Default::default() });
    e.register_fn("add_arm", |t: &mut TaskBuilder, m: Map| -> Res<()> {
        t.arms.push(arm(m).map_err(|e| format!("arm {}: {}", t.arms.len() + 1, super::describe_plain(&e)))?);
        Ok(())
    });
    e.register_set("object", |t: &mut TaskBuilder, o: Object| t.object = Some(o));
    e.register_set("path", |t: &mut TaskBuilder, p: Dynamic| -> Res<()> {
        let ty = p.type_name();
        t.path = Some(if let Some(f) = p.clone().try_cast::<FnPtr>() {
            PathSpec::Script(f)
        } else if let Some(n) = p.clone().try_cast::<NativePath>() {
            PathSpec::Native(Box::new(n))
        } else if let Some(s) = p.try_cast::<Segment>() {
            PathSpec::Native(Box::new(NativePath::compose(vec![s])?))
        } else {
            return err(format!(
                "task.path must be a function |s| {{ .. }} or a path (line, arc, spline, compose); got a {ty}"
            ));
        });
        Ok(())
    });
    e.register_set("name", |t: &mut TaskBuilder, n: &str| t.name = n.into());
    for (key, setter) in [("s_start", 0), ("s_end", 1), ("sd_start", 2), ("sd_end", 3)] {
        let f = move |t: &mut TaskBuilder, v: Dynamic| -> Res<()> {
            let v = num(&v, key)?;
            match setter {
                0 => t.s_start = Some(v),
                1 => t.s_end = Some(v),
                2 => t.sd_start = v,
                _ => t.sd_end = v,
            }
            Ok(())
        };
        e.register_set(key, f);
    }
    e.register_set("friction", |t: &mut TaskBuilder, on: bool| t.friction = on);
    e.register_set("gravity", |t: &mut TaskBuilder, g: Array| -> Res<()> {
        t.gravity = Some(vec3(&Dynamic::from(g), "gravity")?);
        Ok(())
    });
}

fn register_jets(e: &mut Engine) {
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

fn register_rotations(e: &mut Engine) {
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
        let (jr, jp, jy) = (jet_or(&r), jet_or(&p), jet_or(&y));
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
        let Some(a) = jet_or(&angle) else { return err("the angle must be a number or a function of s") };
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
