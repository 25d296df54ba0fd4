//! The task a script builds: `task(..)`, its arms, object, path and range.

use crate::values::{Res, Rotation, err, keys, num, numbers, vec3};
use cotopp::math::{JVec, Mat3, Vec3};
use cotopp::robot::Robot;
use cotopp::task::segments::{NativePath, Segment};
use cotopp::task::{Arm, Grasp, Object, ObjectLimits};
use rhai::{Array, Dynamic, Engine, FnPtr, Map};

/// What a script assigns to `task.path`.
#[derive(Clone)]
pub(crate) enum PathSpec {
    Script(FnPtr),
    /// Boxed: a native path is large, a function pointer small.
    Native(Box<NativePath>),
}

/// The task a script builds; turned into a [`cotopp::task::Task`] after the run.
#[derive(Clone, Default)]
pub(crate) struct TaskBuilder {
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
    pub object_limits: ObjectLimits,
}

fn arm(m: Map) -> Res<Arm> {
    let get = keys(&m, &["robot", "base", "base_rotation", "seed", "posture", "grasp", "grasp_force_limit"], "arm")?;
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
    let seed = configuration(&robot, &get("seed").map_or(Ok(vec![]), |v| numbers(v, "seed"))?, "seed")?;
    let posture = match get("posture") {
        None => None,
        Some(v) => Some(configuration(&robot, &numbers(v, "posture")?, "posture")?),
    };
    let grasp_force_limit = match get("grasp_force_limit") {
        None => None,
        Some(v) => match v.as_float().ok().or_else(|| v.as_int().ok().map(|i| i as f64)) {
            Some(f) if f > 0.0 && f.is_finite() => Some(f),
            _ => return err(format!("grasp_force_limit must be a positive number of newtons, got {v}")),
        },
    };
    Ok(Arm { robot: robot.with_base(base, base_rot), seed, grasp, grasp_force_limit, posture })
}

/// A full-chain configuration from the moving joints' values or all joints' (the
/// locked ones then take their locked values); none given: all zero.
fn configuration(robot: &Robot, values: &[f64], what: &str) -> Res<JVec> {
    let (n, active) = (robot.dof(), robot.active_joints());
    if values.len() == n {
        Ok(robot.expand(&active.iter().map(|&j| values[j]).collect::<Vec<_>>()))
    } else if values.len() == active.len() {
        Ok(robot.expand(values))
    } else if values.is_empty() {
        Ok(robot.expand(&vec![0.0; active.len()]))
    } else {
        err(format!(
            "the {what} has {} values; the robot has {n} joints, {} of them moving",
            values.len(),
            active.len()
        ))
    }
}

/// Registers the task builder.
pub(super) fn register(e: &mut Engine) {
    e.register_fn("task", |name: &str| TaskBuilder { name: name.into(), ..Default::default() });
    e.register_fn("add_arm", |t: &mut TaskBuilder, m: Map| -> Res<()> {
        t.arms.push(arm(m).map_err(|e| format!("arm {}: {}", t.arms.len() + 1, crate::describe_plain(&e)))?);
        Ok(())
    });
    e.register_set("object", |t: &mut TaskBuilder, o: Object| t.object = Some(o));
    e.register_set("path", |t: &mut TaskBuilder, p: Dynamic| -> Res<()> {
        let ty = crate::values::kind(&p);
        t.path = Some(if let Some(f) = p.clone().try_cast::<FnPtr>() {
            PathSpec::Script(f)
        } else if let Some(n) = p.clone().try_cast::<NativePath>() {
            PathSpec::Native(Box::new(n))
        } else if let Some(s) = p.try_cast::<Segment>() {
            PathSpec::Native(Box::new(NativePath::compose(vec![s])?))
        } else {
            return err(format!(
                "task.path must be a function |s| {{ .. }} or a path (line, arc, spline, compose); got {ty}"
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
    e.register_set("object_limits", |t: &mut TaskBuilder, m: Map| -> Res<()> {
        let get = keys(&m, &["speed", "acceleration", "angular_speed"], "object_limits")?;
        let limit = |k: &str| -> Res<Option<f64>> {
            match get(k) {
                None => Ok(None),
                Some(v) => match num(v, k)? {
                    x if x > 0.0 && x.is_finite() => Ok(Some(x)),
                    x => err(format!("object_limits: {k} must be a number > 0, got {x}")),
                },
            }
        };
        t.object_limits = ObjectLimits {
            speed: limit("speed")?,
            acceleration: limit("acceleration")?,
            angular_speed: limit("angular_speed")?,
        };
        Ok(())
    });
    e.register_set("gravity", |t: &mut TaskBuilder, g: Array| -> Res<()> {
        t.gravity = Some(vec3(&Dynamic::from(g), "gravity")?);
        Ok(())
    });
}
