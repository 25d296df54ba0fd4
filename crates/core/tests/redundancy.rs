//! Redundant arms: two seven-joint Pandas holding a box rigidly. The joint path keeps
//! the redundancy rule exactly, its q′ and q″ are the derivatives of its q, the plan
//! converges and passes its audit, locking a joint is the other way, and a rule that
//! cannot be kept is an error naming the arm.

mod common;

use cotopp::math::{JVec, Mat3, Vec3, rot_x};
use cotopp::plan::{PlanOptions, plan};
use cotopp::robot::kinematics::{forward, jacobian};
use cotopp::robot::panda;
use cotopp::task::path::line;
use cotopp::task::redundancy::rule;
use cotopp::task::reference::paper1989;
use cotopp::task::{Arm, Grasp, Object, Task, TaskError};
use std::f64::consts::PI;
use std::sync::Arc;

/// Panda's "ready" pose, flange pointing down.
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn q7(v: [f64; 7]) -> JVec {
    JVec::from_column_slice(&v)
}

/// Two Pandas 0.9 m apart lift a 2 kg box by 0.15 m while moving it 0.1 m, holding
/// its top at both ends, flanges pointing down.
fn two_pandas() -> Task {
    let arm = |y: f64, gy: f64| Arm {
        robot: panda().with_base(Vec3::new(0.0, y, 0.0), Mat3::identity()),
        seed: q7(READY),
        grasp: Grasp::Rigid(Vec3::new(0.0, gy, 0.05), rot_x(PI)),
        grasp_force_limit: None,
        posture: None,
    };
    Task {
        name: "two-pandas".into(),
        arms: vec![arm(0.0, -0.15), arm(0.9, 0.15)],
        object: Object::cuboid(2.0, Vec3::new(0.1, 0.3, 0.1)),
        path: Arc::new(line(Vec3::new(0.45, 0.45, 0.30), Vec3::new(0.55, 0.45, 0.45), Mat3::identity())),
        // s from 0 to 1, rest to rest, no friction, gravity, no object limits.
        ..paper1989()
    }
}

#[test]
fn the_joint_path_keeps_the_rule_and_its_derivatives_are_exact() {
    let task = two_pandas();
    let d = task.sample(400, 1.0).unwrap();
    let h = d.s[1] - d.s[0];
    for (a, arm) in task.arms.iter().enumerate() {
        let extra = arm.rule().unwrap();
        assert_eq!(extra.n, 1, "seven joints, six task coordinates: one rule row");
        let jp = &d.joints[a];
        for i in 0..d.s.len() {
            // The rule: Zᵀ(q − q_p) = 0, and along it Zᵀq′ = Zᵀq″ = 0.
            let off = extra.residual(&jp.q[i])[0];
            assert!(off.abs() < 1e-12, "arm {a} node {i}: off the rule by {off}");
            assert!(extra.rows[0].dot(&jp.dq[i]).abs() < 1e-12 && extra.rows[0].dot(&jp.ddq[i]).abs() < 1e-10);
            // The task: J·q′ = the grasp's velocity along the path.
            let f = forward(&arm.robot, &jp.q[i]);
            let v = jacobian(&arm.robot, &f) * jp.dq[i];
            let want = task.path.eval(d.s[i]).unwrap().dpos;
            assert!((v.fixed_rows::<3>(0) - want).norm() < 1e-10 && v.fixed_rows::<3>(3).norm() < 1e-10);
        }
        // q′ and q″ are the derivatives of q (central differences, O(h²)).
        for i in 1..d.s.len() - 1 {
            let dq = (jp.q[i + 1] - jp.q[i - 1]) / (2.0 * h);
            let ddq = (jp.dq[i + 1] - jp.dq[i - 1]) / (2.0 * h);
            assert!((dq - jp.dq[i]).amax() < 1e-5 && (ddq - jp.ddq[i]).amax() < 1e-4, "arm {a} node {i}");
        }
    }
}

#[test]
fn two_pandas_plan_converged_within_every_limit() {
    let task = two_pandas();
    let p = plan(&task, &PlanOptions::default()).unwrap();
    assert!(p.fallback.is_none(), "{:?}", p.fallback);
    let fine = plan(&task, &PlanOptions { grid: 8000, ..Default::default() }).unwrap().duration();
    assert!((p.duration() - fine).abs() < 1e-7 * fine, "T(1000) = {}, T(8000) = {fine}", p.duration());
    let a = common::audit::audit(&p, 400);
    assert!(a.worst <= 1.0 + 1e-6 && a.rates <= 1.0 + 1e-6, "torque {} rates {}", a.worst, a.rates);
    assert!(a.newton < 1e-6, "Newton–Euler residual {}", a.newton);
    // Speed and acceleration limits bind (the Panda's own, from the preset).
    use cotopp::task::RowKind::{Acceleration, Velocity};
    let kinds: Vec<_> = p.saturations().iter().map(|s| s.kind).collect();
    assert!(kinds.contains(&Velocity) && kinds.contains(&Acceleration), "{kinds:?}");
    // The optimal load sharing (six internal forces) is faster still.
    let o = plan(&task, &PlanOptions { load_sharing: cotopp::LoadSharing::Optimal, ..Default::default() }).unwrap();
    assert!(o.duration() <= p.duration() * (1.0 + 1e-9), "{} vs {}", o.duration(), p.duration());
}

#[test]
fn locking_a_joint_is_the_other_way_and_a_bad_rule_is_an_error() {
    // Joint 3 locked at its ready value: six moving joints, no rule.
    let mut task = two_pandas();
    for arm in &mut task.arms {
        arm.robot.links[2].locked = Some(READY[2]);
        assert_eq!(arm.rule().unwrap().n, 0);
    }
    let locked = plan(&task, &PlanOptions::default()).unwrap();
    let free = plan(&two_pandas(), &PlanOptions::default()).unwrap();
    assert!(locked.duration() > 0.0 && free.duration() > 0.0);
    // A posture where the arm is stretched out straight: its Jacobian loses rank.
    let mut task = two_pandas();
    task.arms[1].posture = Some(JVec::zeros());
    let e = task.sample(100, 1.0).expect_err("refused");
    assert!(matches!(&e, TaskError::Arm { arm: 2, what } if what.contains("posture is singular")), "{e}");
    // A posture whose rule takes joint 1 out of its range along the path.
    let mut task = two_pandas();
    task.arms[0].robot.links[0].q_max = 0.01;
    task.arms[0].robot.links[0].q_min = -0.01;
    let e = task.sample(100, 1.0).expect_err("refused").to_string();
    assert!(e.starts_with("arm 1 at s = ") && e.contains("joint 1"), "{e}");
    // The rule's rows are the null space of the task Jacobian at the posture.
    let arm = &two_pandas().arms[0];
    let extra = rule(&arm.robot, &arm.grasp, &arm.seed).unwrap();
    let jac = jacobian(&arm.robot, &forward(&arm.robot, &arm.seed));
    assert!((jac * extra.rows[0]).norm() < 1e-12 && (extra.rows[0].norm() - 1.0).abs() < 1e-12);
}
