//! A serial chain from a URDF robot description, between a base link and a tip link,
//! in the general joint-frame form of [`Robot`]. The XML is read by urdf-rs.
//!
//! URDF's conventions are the model's: a joint's origin places its frame in the
//! parent link's frame, and the child link's frame is that frame turned about (or
//! moved along) the joint's axis. So each moving joint of the chain becomes one
//! [`Link`]; fixed joints fold into the transforms around them; and every link
//! rigidly attached to a moving link — by a fixed joint, or hanging off the chain by
//! any joint (a gripper's fingers, held at their zero position) — adds its mass to
//! that link. What the chain cannot carry is an error naming the file, the link or
//! the joint.

use super::model::{JointKind, Link, MassSum, Robot, Transform};
use crate::math::{Mat3, Vec3};
use std::collections::HashMap;

/// Why a URDF chain cannot be loaded.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{file}: {what}")]
pub struct UrdfError {
    /// The file (as the caller named it).
    pub file: String,
    /// What is wrong, naming the link or joint.
    pub what: String,
}

/// Which chain to take from a URDF, and what to take from it.
#[derive(Clone, Debug)]
pub struct UrdfChain {
    /// The link the chain starts from: the robot's base frame.
    pub base: String,
    /// The link it ends at: its frame is the flange (the tool is set relative to it).
    pub tip: String,
    /// Take `<limit effort>` as torque (force) limits. Off: a kinematic robot
    /// (no `<inertial>` needed).
    pub torque_limits: bool,
}

/// The chain `chain` of the URDF text `xml`; `file` names it in errors.
pub fn from_str(xml: &str, file: &str, chain: &UrdfChain) -> Result<Robot, UrdfError> {
    let bad = |what: String| UrdfError { file: file.into(), what };
    check_shape(xml).map_err(&bad)?;
    let doc = urdf_rs::read_from_string(xml).map_err(|e| bad(format!("not a URDF robot description: {e}")))?;
    // Names are how joints find their links: one defined twice would silently stand
    // for the other (its mass, its frames).
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &doc.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(bad(format!("link '{}' is defined twice: link names must be unique", l.name)));
        }
    }
    let mut joint_names = std::collections::HashSet::new();
    for j in &doc.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(bad(format!("joint '{}' is defined twice: joint names must be unique", j.name)));
        }
    }
    for name in [&chain.base, &chain.tip] {
        if !links.contains_key(name.as_str()) {
            let mut known: Vec<&str> = links.keys().copied().collect();
            known.sort_unstable();
            let more = known.len().saturating_sub(24);
            known.truncate(24);
            let tail = if more > 0 { format!(", … and {more} more") } else { String::new() };
            return Err(bad(format!("there is no link '{name}' (links: {}{tail})", known.join(", "))));
        }
    }
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &doc.joints {
        if !links.contains_key(j.parent.link.as_str()) || !links.contains_key(j.child.link.as_str()) {
            return Err(bad(format!("joint '{}' connects a link that does not exist", j.name)));
        }
        if parent_joint.insert(j.child.link.as_str(), j).is_some() {
            return Err(bad(format!("link '{}' has two parent joints: not a tree", j.child.link)));
        }
    }
    // The joints from the base down to the tip.
    let mut path = Vec::new();
    let mut at = chain.tip.as_str();
    while at != chain.base {
        let Some(j) = parent_joint.get(at) else {
            return Err(bad(format!("link '{}' is not below link '{}': no chain joins them", chain.tip, chain.base)));
        };
        if path.len() > doc.joints.len() {
            return Err(bad(format!("the joints above link '{}' form a cycle", chain.tip)));
        }
        path.push(*j);
        at = j.parent.link.as_str();
    }
    path.reverse();
    let on_chain: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in doc.joints.iter().filter(|j| !on_chain.contains(&j.name.as_str())) {
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }

    // Walk the chain: `t` is the latest link frame in the current reference (the base
    // frame, then the last moving link's frame).
    let mut out: Vec<Link> = Vec::new();
    let mut t = Transform::IDENTITY;
    // Mass of the current moving link, in its frame.
    let mut body = MassSum::default();
    for j in &path {
        finite_origin(j).map_err(&bad)?;
        let joint = t.then(&pose(&j.origin));
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            ref other => {
                return Err(bad(format!(
                    "joint '{}' is {other:?}: only revolute, continuous, prismatic and fixed joints make a serial chain",
                    j.name
                )));
            }
        };
        if j.mimic.is_some() && kind.is_some() {
            return Err(bad(format!("joint '{}' mimics another joint: not supported in a chain", j.name)));
        }
        t = match kind {
            None => joint,
            Some(kind) => {
                finish(&mut out, &mut body);
                out.push(moving_link(j, kind, joint, chain, &bad)?);
                Transform::IDENTITY
            }
        };
        // The child link and everything hanging off it (but the chain) rides on the
        // current moving link, at `t` in its frame.
        if !out.is_empty() {
            let mut stack = vec![(j.child.link.as_str(), t)];
            while let Some((name, frame)) = stack.pop() {
                add_inertial(&mut body, &links[name].inertial, &frame)
                    .map_err(|what| bad(format!("link '{name}': its <inertial> {what}")))?;
                // An off-chain joint at zero: its child's frame is the joint's frame.
                for c in children.get(name).into_iter().flatten() {
                    finite_origin(c).map_err(&bad)?;
                    stack.push((c.child.link.as_str(), frame.then(&pose(&c.origin))));
                }
            }
        }
    }
    finish(&mut out, &mut body);
    if out.is_empty() {
        return Err(bad(format!("no joint moves between link '{}' and link '{}'", chain.base, chain.tip)));
    }
    let robot = Robot {
        name: if doc.name.is_empty() { chain.tip.clone() } else { doc.name.clone() },
        links: out,
        base_position: Vec3::zeros(),
        base_rotation: Mat3::identity(),
        flange_position: t.pos,
        flange_rotation: t.rot,
        tool_position: Vec3::zeros(),
        tool_rotation: Mat3::identity(),
    };
    if chain.torque_limits
        && robot.links.iter().all(|l| l.mass == 0.0 && l.inertia == Mat3::zeros())
        && robot.links.iter().any(|l| l.torque_limit.is_finite())
    {
        return Err(bad(format!(
            "no link between '{}' and '{}' has an <inertial>: the torques cannot be computed (load it with torque_limits: false to plan its kinematic limits alone)",
            chain.base, chain.tip
        )));
    }
    robot.validate().map_err(|e| bad(e.to_string()))?;
    Ok(robot)
}

/// Sets the last moving link's mass properties from `body`, and empties it for the next.
fn finish(out: &mut [Link], body: &mut MassSum) {
    if let Some(l) = out.last_mut() {
        (l.mass, l.com, l.inertia) = body.total();
    }
    *body = MassSum::default();
}

/// The model's link for moving joint `j` of `kind`, its joint frame `joint` in the
/// previous moving link's frame (mass added later).
fn moving_link(
    j: &urdf_rs::Joint,
    kind: JointKind,
    joint: Transform,
    chain: &UrdfChain,
    bad: &impl Fn(String) -> UrdfError,
) -> Result<Link, UrdfError> {
    let axis = Vec3::from(j.axis.xyz.0);
    if !(axis.iter().all(|v| v.is_finite()) && axis.norm() > 1e-9) {
        return Err(bad(format!("joint '{}': its axis {:?} is not a direction", j.name, j.axis.xyz.0)));
    }
    let lim = &j.limit;
    // A limit that is not given (0, or ∞ from URDF 1.2 on) is none; one that is
    // negative or NaN is an error.
    let limit = |what: &str, v: f64| -> Result<f64, UrdfError> {
        if v.is_nan() || v < 0.0 {
            Err(bad(format!("joint '{}': its {what} limit is {v}; it must be > 0", j.name)))
        } else if v == 0.0 {
            Ok(f64::INFINITY)
        } else {
            Ok(v)
        }
    };
    let (q_min, q_max) = match j.joint_type {
        urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => {
            if lim.lower.is_nan() || lim.upper.is_nan() || !(lim.lower < lim.upper) {
                return Err(bad(format!(
                    "joint '{}': its position limits [{}, {}] are not a range (lower < upper)",
                    j.name, lim.lower, lim.upper
                )));
            }
            (lim.lower, lim.upper)
        }
    };
    let (damping, friction) = j.dynamics.as_ref().map_or((0.0, 0.0), |d| (d.damping, d.friction));
    if !(damping >= 0.0 && friction >= 0.0) {
        return Err(bad(format!("joint '{}': its <dynamics> damping and friction must be ≥ 0", j.name)));
    }
    Ok(Link {
        origin_rotation: joint.rot,
        origin_position: joint.pos,
        axis: axis.normalize(),
        kind,
        q_min,
        q_max,
        viscous: damping,
        coulomb_pos: friction,
        coulomb_neg: -friction,
        torque_limit: if chain.torque_limits { limit("effort", lim.effort)? } else { f64::INFINITY },
        velocity_limit: limit("velocity", lim.velocity)?,
        acceleration_limit: limit("acceleration", lim.acceleration)?,
        ..Link::default()
    })
}

/// Deepest element nesting and most elements a description may have. A URDF nests
/// five deep (robot, link, visual, geometry, mesh); the XML readers urdf-rs uses
/// recurse per level (a stack overflow aborts the host, which no error handler
/// catches) and slow down with depth, so a file past these is refused before it is
/// parsed.
const MAX_DEPTH: usize = 64;
const MAX_ELEMENTS: usize = 200_000;

/// Element nesting and count of `xml`, by one pass over its tags (comments, CDATA,
/// declarations and quoted attribute values skipped).
fn check_shape(xml: &str) -> Result<(), String> {
    let b = xml.as_bytes();
    let find = |from: usize, pat: &[u8]| b[from..].windows(pat.len()).position(|w| w == pat).map(|p| from + p);
    let (mut i, mut depth, mut count) = (0, 0usize, 0usize);
    while let Some(lt) = b[i..].iter().position(|&c| c == b'<').map(|p| i + p) {
        let rest = &b[lt + 1..];
        let skip_to = |pat: &[u8]| find(lt + 1, pat).map(|e| e + pat.len());
        let next = if rest.starts_with(b"!--") {
            skip_to(b"-->")
        } else if rest.starts_with(b"![CDATA[") {
            skip_to(b"]]>")
        } else if rest.starts_with(b"?") || rest.starts_with(b"!") {
            skip_to(b">")
        } else {
            // The tag's end: the first '>' outside quotes.
            let mut quote = None;
            let end = rest.iter().position(|&c| match quote {
                Some(q) if c == q => {
                    quote = None;
                    false
                }
                Some(_) => false,
                None if c == b'"' || c == b'\'' => {
                    quote = Some(c);
                    false
                }
                None => c == b'>',
            });
            let Some(end) = end else { return Err("an XML tag is not closed".into()) };
            if rest.first() == Some(&b'/') {
                depth = depth.saturating_sub(1);
            } else {
                count += 1;
                if end == 0 || rest[end - 1] != b'/' {
                    depth += 1;
                }
                if depth > MAX_DEPTH {
                    return Err(format!("its XML nests deeper than {MAX_DEPTH} levels: not a robot description"));
                }
                if count > MAX_ELEMENTS {
                    return Err(format!("it has more than {MAX_ELEMENTS} XML elements: not a robot description"));
                }
            }
            Some(lt + 1 + end + 1)
        };
        match next {
            Some(n) => i = n,
            None => return Err("an XML comment, CDATA section or declaration is not closed".into()),
        }
    }
    Ok(())
}

/// A URDF pose: translation xyz, rotation Rz(yaw)·Ry(pitch)·Rx(roll).
fn pose(p: &urdf_rs::Pose) -> Transform {
    let [r, pi, y] = p.rpy.0;
    let rot = crate::math::axis_rotation(&Vec3::z(), y)
        * crate::math::axis_rotation(&Vec3::y(), pi)
        * crate::math::axis_rotation(&Vec3::x(), r);
    Transform { rot, pos: Vec3::from(p.xyz.0) }
}

/// A joint's `<origin>` as numbers (a NaN or infinite one, folded into the frames
/// around it, would be blamed on a moving joint further down).
fn finite_origin(j: &urdf_rs::Joint) -> Result<(), String> {
    if j.origin.xyz.iter().chain(j.origin.rpy.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(format!("joint '{}': its <origin> has a NaN or infinite number", j.name))
    }
}

/// Adds a link's `<inertial>` (mass, centre and inertia in its own inertial frame),
/// its link frame at `frame` in the body's frame, to `body`; what is unphysical about
/// it where it is (checked link by link: in a sum one link's negative mass or
/// inertia can hide behind another's).
fn add_inertial(body: &mut MassSum, inertial: &urdf_rs::Inertial, frame: &Transform) -> Result<(), String> {
    let (i, m) = (&inertial.inertia, inertial.mass.value);
    if !(m >= 0.0 && m.is_finite()) {
        return Err(format!("mass is {m}; it must be finite and ≥ 0"));
    }
    let local = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !local.iter().all(|v| v.is_finite())
        || !inertial.origin.xyz.iter().chain(inertial.origin.rpy.iter()).all(|v| v.is_finite())
    {
        return Err("has a NaN or infinite number".into());
    }
    let least = local.symmetric_eigenvalues().min();
    if least < -1e-12 * local.abs().max() {
        return Err(format!("inertia is not positive semi-definite (a principal moment is {least:e})"));
    }
    let Transform { rot, pos } = frame.then(&pose(&inertial.origin));
    body.add(m, pos, rot * local * rot.transpose());
    Ok(())
}
