//! Robots from URDF: the PUMA 560 written as a URDF is the DH robot (kinematics,
//! dynamics and plans), links hanging off the chain add their mass, and every kind
//! of bad description is refused naming the file, link or joint.

use cotopp::math::{JVec, Mat3, Vec3};
use cotopp::plan::{PlanOptions, plan};
use cotopp::robot::dynamics::{mass_geometry, rnea};
use cotopp::robot::kinematics::{forward, jacobian};
use cotopp::robot::urdf::{UrdfChain, from_str};
use cotopp::robot::{JointKind, Robot, puma560};
use cotopp::task::reference::paper1989;

/// URDF rpy (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a rotation.
fn rpy(r: &Mat3) -> [f64; 3] {
    [r[(2, 1)].atan2(r[(2, 2)]), -r[(2, 0)].clamp(-1.0, 1.0).asin(), r[(1, 0)].atan2(r[(0, 0)])]
}

fn origin(p: &Vec3, r: &Mat3) -> String {
    let [a, b, c] = rpy(r);
    format!("<origin xyz=\"{:e} {:e} {:e}\" rpy=\"{a:e} {b:e} {c:e}\"/>", p.x, p.y, p.z)
}

fn inertial(m: f64, c: &Vec3, i: &Mat3) -> String {
    format!(
        "<inertial>{}<mass value=\"{m:e}\"/><inertia ixx=\"{:e}\" ixy=\"{:e}\" ixz=\"{:e}\" iyy=\"{:e}\" iyz=\"{:e}\" izz=\"{:e}\"/></inertial>",
        origin(c, &Mat3::identity()),
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)]
    )
}

/// `robot` written as URDF: links `base`, `l1`…`ln`, `flange` (a fixed joint), and
/// `extra` (more XML inside <robot>).
fn to_urdf(robot: &Robot, extra: &str) -> String {
    let mut x = String::from("<robot name=\"written\"><link name=\"base\"/>");
    for (j, l) in robot.links.iter().enumerate() {
        let kind = if l.kind == JointKind::Prismatic { "prismatic" } else { "revolute" };
        let parent = if j == 0 { "base".to_string() } else { format!("l{j}") };
        x += &format!(
            "<link name=\"l{}\">{}</link><joint name=\"j{}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"l{}\"/>{}<axis xyz=\"{:e} {:e} {:e}\"/><limit lower=\"{:e}\" upper=\"{:e}\" effort=\"{:e}\" velocity=\"3.0\"/></joint>",
            j + 1,
            inertial(l.mass, &l.com, &l.inertia),
            j + 1,
            j + 1,
            origin(&l.origin_position, &l.origin_rotation),
            l.axis.x,
            l.axis.y,
            l.axis.z,
            l.q_min,
            l.q_max,
            l.torque_limit
        );
    }
    let n = robot.links.len();
    x += &format!(
        "<link name=\"flange\"/><joint name=\"to-flange\" type=\"fixed\"><parent link=\"l{n}\"/><child link=\"flange\"/>{}</joint>",
        origin(&robot.flange_position, &robot.flange_rotation)
    );
    x + extra + "</robot>"
}

fn chain(base: &str, tip: &str) -> UrdfChain {
    UrdfChain { base: base.into(), tip: tip.into(), torque_limits: true }
}

fn q6(v: [f64; 6]) -> JVec {
    let mut q = JVec::zeros();
    q.fixed_rows_mut::<6>(0).copy_from_slice(&v);
    q
}

/// Forward kinematics, Jacobian and inverse dynamics of `a` and `b` agree at a few states.
fn same_robot(a: &Robot, b: &Robot, tol: f64) {
    let g = Vec3::new(0.1, -0.2, -9.81);
    for c in [[0.3, -0.4, 0.9, 0.2, -0.7, 1.1], [1.2, -0.16, -3.4, 0.9, 1.0, -2.6]] {
        let (q, qd, qdd) = (q6(c), q6([0.7, -1.1, 0.4, 2.0, -0.9, 1.3]), q6([-0.3, 0.8, 1.4, -2.0, 0.5, 0.9]));
        let (fa, fb) = (forward(a, &q), forward(b, &q));
        assert!((fa.tool_pos - fb.tool_pos).norm() < tol && (fa.tool_rot - fb.tool_rot).amax() < tol);
        assert!((jacobian(a, &fa) - jacobian(b, &fb)).amax() < tol);
        let ta = rnea(a, &fa, &mass_geometry(a, &fa), &qd, &qdd, &g);
        let tb = rnea(b, &fb, &mass_geometry(b, &fb), &qd, &qdd, &g);
        assert!((ta - tb).amax() < tol * (1.0 + ta.amax()), "{ta} vs {tb}");
    }
}

#[test]
fn the_puma_written_as_urdf_is_the_dh_robot_and_plans_alike() {
    let dh = puma560();
    let from_urdf = from_str(&to_urdf(&dh, ""), "puma.urdf", &chain("base", "flange")).unwrap();
    assert_eq!(from_urdf.links.len(), 6);
    assert!(
        from_urdf.links.iter().zip(&dh.links).all(|(u, d)| u.torque_limit == d.torque_limit && u.velocity_limit == 3.0)
    );
    let no_armature = |mut r: Robot| {
        r.links.iter_mut().for_each(|l| l.jm = 0.0);
        r
    };
    same_robot(&no_armature(dh.clone()), &from_urdf, 1e-12);
    // The reference task on URDF arms (armature, gears and friction as the preset's:
    // URDF has none of them): the same plan.
    let mut task = paper1989();
    for arm in &mut task.arms {
        let mut r = from_urdf.clone();
        for (l, d) in r.links.iter_mut().zip(&arm.robot.links) {
            (l.jm, l.gear, l.viscous, l.coulomb_pos, l.coulomb_neg, l.locked) =
                (d.jm, d.gear, d.viscous, d.coulomb_pos, d.coulomb_neg, d.locked);
            l.velocity_limit = f64::INFINITY;
        }
        arm.robot = r.with_base(arm.robot.base_position, arm.robot.base_rotation);
    }
    let (a, b) = (plan(&paper1989(), &PlanOptions::default()).unwrap(), plan(&task, &PlanOptions::default()).unwrap());
    assert!((a.duration() - b.duration()).abs() < 1e-10, "{} vs {}", a.duration(), b.duration());
}

#[test]
fn links_hanging_off_the_chain_and_past_the_tip_ride_on_their_link() {
    let dh = puma560();
    // A finger on a prismatic joint off link 6 (held at 0) and a camera past the tip.
    let (mf, cf, i_f) = (0.4, Vec3::new(0.01, 0.02, 0.03), Mat3::from_diagonal(&Vec3::new(1e-3, 2e-3, 3e-3)));
    let at = Vec3::new(0.0, 0.05, 0.02);
    let (mc, cc) = (0.2, Vec3::new(-0.02, 0.0, 0.01));
    let extra = format!(
        "<link name=\"finger\">{}</link><joint name=\"slide\" type=\"prismatic\"><parent link=\"l6\"/><child link=\"finger\"/>{}<axis xyz=\"0 1 0\"/><limit lower=\"0\" upper=\"0.04\" effort=\"20\" velocity=\"0.2\"/></joint>\
         <link name=\"camera\">{}</link><joint name=\"mount\" type=\"fixed\"><parent link=\"flange\"/><child link=\"camera\"/>{}</joint>",
        inertial(mf, &cf, &i_f),
        origin(&at, &Mat3::identity()),
        inertial(mc, &cc, &Mat3::zeros()),
        origin(&Vec3::zeros(), &Mat3::identity()),
    );
    let loaded = from_str(&to_urdf(&dh, &extra), "gripper.urdf", &chain("base", "flange")).unwrap();
    // By hand: the two parts moved into link 6's frame, summed about its origin.
    let mut expect = dh.clone();
    let l6 = &mut expect.links[5];
    let flange = dh.flange_position;
    let parts =
        [(l6.mass, l6.com, l6.inertia), (mf, at + cf, i_f), (mc, flange + dh.flange_rotation * cc, Mat3::zeros())];
    let m: f64 = parts.iter().map(|p| p.0).sum();
    let c = parts.iter().map(|p| p.1 * p.0).sum::<Vec3>() / m;
    let shift = |m: f64, r: Vec3| (Mat3::identity() * r.norm_squared() - r * r.transpose()) * m;
    let inertia = parts.iter().map(|p| p.2 + shift(p.0, p.1 - c)).sum::<Mat3>();
    (l6.mass, l6.com, l6.inertia) = (m, c, inertia);
    expect.links.iter_mut().for_each(|l| l.jm = 0.0);
    same_robot(&expect, &loaded, 1e-12);
}

#[test]
fn bad_descriptions_are_refused_naming_the_file_link_or_joint() {
    let good = to_urdf(&puma560(), "");
    // `good` with the flange's fixed joint at `origin`.
    let flange_origin = |origin: &str| {
        let (head, tail) = good.split_once("<child link=\"flange\"/>").unwrap();
        let rest = tail.split_once("</joint>").unwrap().1;
        format!("{head}<child link=\"flange\"/>{origin}</joint>{rest}")
    };
    let cases: Vec<(String, UrdfChain, &str)> = vec![
        ("<robot name=\"x\"><link name=\"a\"/>".into(), chain("a", "a"), "bad.urdf: not a URDF robot description"),
        (good.clone(), chain("base", "hand"), "bad.urdf: there is no link 'hand' (links: base, flange, l1,"),
        (good.clone(), chain("flange", "base"), "link 'base' is not below link 'flange'"),
        (good.clone(), chain("l3", "l3"), "no joint moves between link 'l3' and link 'l3'"),
        (
            good.replace("name=\"j2\" type=\"revolute\"", "name=\"j2\" type=\"planar\""),
            chain("base", "flange"),
            "joint 'j2' is Planar: only revolute",
        ),
        (
            good.replace("name=\"j3\" type=\"revolute\"", "name=\"j3\" type=\"floating\""),
            chain("base", "flange"),
            "joint 'j3' is Floating",
        ),
        (
            good.replacen("effort=\"9.76e1\"", "effort=\"-5\"", 1),
            chain("base", "flange"),
            "joint 'j1': its effort limit is -5; it must be > 0",
        ),
        (
            good.replacen("velocity=\"3.0\"", "velocity=\"NaN\"", 1),
            chain("base", "flange"),
            "joint 'j1': its velocity limit is NaN",
        ),
        (
            good.replacen("upper=\"2.792526803190927e0\"", "upper=\"-3\"", 1),
            chain("base", "flange"),
            "joint 'j1': its position limits",
        ),
        (
            good.replacen("<axis xyz=\"0e0 0e0 1e0\"/>", "<axis xyz=\"0 0 0\"/>", 1),
            chain("base", "flange"),
            "joint 'j1': its axis [0.0, 0.0, 0.0] is not a direction",
        ),
        (
            good.replace("<child link=\"l2\"/>", "<child link=\"l2\"/><mimic joint=\"j1\"/>"),
            chain("base", "flange"),
            "joint 'j2' mimics another joint",
        ),
        (
            good.replace("parent link=\"l1\"", "parent link=\"nowhere\""),
            chain("base", "flange"),
            "joint 'j2' connects a link that does not exist",
        ),
        // A name twice: the second would stand for the first (its mass, its frames).
        (
            good.replace("</robot>", "<link name=\"l2\"/></robot>"),
            chain("base", "flange"),
            "bad.urdf: link 'l2' is defined twice: link names must be unique",
        ),
        (
            good.replace("</robot>", "<link name=\"x\"/><joint name=\"j4\" type=\"fixed\"><parent link=\"flange\"/><child link=\"x\"/></joint></robot>"),
            chain("base", "flange"),
            "bad.urdf: joint 'j4' is defined twice: joint names must be unique",
        ),
        // A NaN in a fixed joint's origin is that joint's, not the next moving one's.
        (
            flange_origin("<origin xyz=\"0 NaN 0\"/>"),
            chain("base", "flange"),
            "joint 'to-flange': its <origin> has a NaN",
        ),
        (
            flange_origin("<origin xyz=\"0 0 0\" rpy=\"0 inf 0\"/>"),
            chain("base", "flange"),
            "joint 'to-flange': its <origin>",
        ),
        // Each <inertial> on its own: a negative mass riding on a link (here the
        // flange, on l6) must not hide in the link's sum.
        (
            good.replace(
                "<link name=\"flange\"/>",
                &format!("<link name=\"flange\">{}</link>", inertial(-0.05, &Vec3::zeros(), &Mat3::zeros())),
            ),
            chain("base", "flange"),
            "link 'flange': its <inertial> mass is -0.05; it must be finite and ≥ 0",
        ),
        (
            good.replace(
                "<link name=\"flange\"/>",
                &format!(
                    "<link name=\"flange\">{}</link>",
                    inertial(0.1, &Vec3::zeros(), &Mat3::from_diagonal(&Vec3::new(1e-3, 1e-3, -1e-3)))
                ),
            ),
            chain("base", "flange"),
            "link 'flange': its <inertial> inertia is not positive semi-definite",
        ),
        (
            good.replace(
                "<link name=\"flange\"/>",
                &format!("<link name=\"flange\">{}</link>", inertial(f64::NAN, &Vec3::zeros(), &Mat3::zeros())),
            ),
            chain("base", "flange"),
            "link 'flange': its <inertial> mass is NaN",
        ),
    ];
    for (xml, ch, needle) in cases {
        let e = from_str(&xml, "bad.urdf", &ch).err().unwrap_or_else(|| panic!("accepted: {needle}")).to_string();
        assert!(e.contains(needle) && e.starts_with("bad.urdf: "), "{e}\n  wanted: {needle}");
    }
    // Hostile XML is refused before it is parsed: nesting that would overflow the
    // parser's stack (an abort no handler catches) or take it minutes, and tags left open.
    let deep = format!(
        "<robot name=\"x\"><link name=\"a\">{}{}</link></robot>",
        "<g>".repeat(200_000),
        "</g>".repeat(200_000)
    );
    let e = from_str(&deep, "deep.urdf", &chain("a", "a")).unwrap_err().to_string();
    assert!(e.contains("nests deeper than 64 levels"), "{e}");
    for open in ["<robot name=\"x\"><link name=\"a\"", "<robot name=\"x\"><!-- open"] {
        let e = from_str(open, "open.urdf", &chain("a", "a")).unwrap_err().to_string();
        assert!(e.contains("is not closed"), "{e}");
    }
    // Comments, CDATA and a '>' inside an attribute are XML, not nesting.
    let odd = good.replacen(
        "<link name=\"base\"/>",
        "<!-- <<< --><link name=\"base\" note=\"a>b\"><![CDATA[ <x> ]]></link>",
        1,
    );
    assert!(from_str(&odd, "odd.urdf", &chain("base", "flange")).is_ok());
    // No <inertial> anywhere: no torques to compute, unless the torque limits are dropped.
    let massless = to_urdf(&puma560(), "")
        .split("<inertial>")
        .map(|p| p.split_once("</inertial>").map_or(p, |x| x.1))
        .collect::<String>();
    let e = from_str(&massless, "bare.urdf", &chain("base", "flange")).err().unwrap().to_string();
    assert!(e.contains("no link between 'base' and 'flange' has an <inertial>"), "{e}");
    let kinematic =
        from_str(&massless, "bare.urdf", &UrdfChain { torque_limits: false, ..chain("base", "flange") }).unwrap();
    assert!(kinematic.links.iter().all(|l| l.torque_limit == f64::INFINITY && l.mass == 0.0));
}
