//! Joint speed and acceleration limits: the closed form of a single joint's
//! trapezoidal and triangular velocity profiles, convergence and an audit from
//! first principles on the reference task, and bad limits refused by name.

mod common;

use cotopp::math::{Mat3, Vec3, rot_z};
use cotopp::plan::{PlanOptions, plan};
use cotopp::robot::kinematics::forward;
use cotopp::task::path::{FnPath, PathPoint};
use cotopp::task::reference::paper1989;
use cotopp::task::{RowKind, Task};
use cotopp::topp::Solver;
use std::sync::Arc;

/// Arm 1 of the reference task alone, holding the sphere at its centre, turned by
/// its base joint through `turn` rad (s is that angle): joint 1 moves at q′ = 1, the
/// others not at all. No torque limits; joint 1 limited to `v` rad/s and `a` rad/s²,
/// the still joints to 1 rad/s and 1 rad/s² (which they never use).
fn base_turn(turn: f64, v: f64, a: f64) -> Task {
    let mut t = paper1989();
    t.name = "base-turn".into();
    t.arms.truncate(1);
    t.arms[0].grasp = cotopp::task::Grasp::Point(Vec3::zeros());
    let robot = &mut t.arms[0].robot;
    for (j, l) in robot.links.iter_mut().enumerate() {
        l.torque_limit = f64::INFINITY;
        (l.velocity_limit, l.acceleration_limit) = if j == 0 { (v, a) } else { (1.0, 1.0) };
    }
    let (robot, seed) = (&t.arms[0].robot, t.arms[0].seed);
    let p0 = forward(robot, &seed).tool_pos;
    let base = robot.base_position;
    let r = p0 - base;
    t.path = Arc::new(FnPath(move |s: f64| {
        // The tool point turned about the base's vertical axis by s.
        let (rz, d) = (rot_z(s), Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        PathPoint {
            pos: base + rz * r,
            dpos: rz * d * r,
            ddpos: rz * d * d * r,
            rot: Mat3::identity(),
            omega: Vec3::zeros(),
            domega: Vec3::zeros(),
        }
    }));
    (t.s_start, t.s_end) = (0.0, turn);
    t
}

#[test]
fn a_single_joint_at_its_speed_and_acceleration_limits_moves_as_the_closed_form_says() {
    // (turn, v, a, T): a trapezoid (the speed limit is reached: T = Θ/v + v/a) and a
    // triangle (it is not: T = 2√(Θ/a)).
    for (turn, v, a, exact) in [(1.0, 2.0, 8.0, 1.0 / 2.0 + 2.0 / 8.0), (1.0, 4.0, 8.0, 2.0 * (1.0f64 / 8.0).sqrt())] {
        let task = base_turn(turn, v, a);
        let p = plan(&task, &PlanOptions { grid: 200, ..Default::default() }).unwrap();
        assert!(p.fallback.is_none(), "{:?}", p.fallback);
        assert!((p.duration() - exact).abs() < 1e-9 * exact, "v = {v}: T = {}, closed form {exact}", p.duration());
        let audit = common::audit::audit(&p, 400);
        assert!(audit.rates <= 1.0 + 1e-9, "v = {v}: re-evaluated rate / limit = {}", audit.rates);
        assert!(audit.rates >= 1.0 - 1e-6, "v = {v}: the limits never bind ({})", audit.rates);
        // The reachability solver is first order in the grid, and exact here: its
        // stages are constant s̈, the closed form's own pieces (up to the stage the
        // speed limit is reached in).
        let r = plan(&task, &PlanOptions { grid: 200, algorithm: Solver::Reachability, ..Default::default() }).unwrap();
        assert!((r.duration() - exact).abs() < 2e-3 * exact, "reachability: T = {}, closed form {exact}", r.duration());
        let kinds: Vec<RowKind> = p.saturations().iter().map(|s| s.kind).collect();
        let want: &[RowKind] = if v == 2.0 {
            &[RowKind::Acceleration, RowKind::Velocity, RowKind::Acceleration]
        } else {
            &[RowKind::Acceleration]
        };
        assert_eq!(kinds, want, "{:?}", p.saturations());
    }
}

/// The reference task with joint speed limits of `v` and acceleration limits of
/// `a` on every joint of both arms, next to its torque limits.
fn limited_reference(v: f64, a: f64) -> Task {
    let mut t = paper1989();
    for arm in &mut t.arms {
        for l in &mut arm.robot.links {
            (l.velocity_limit, l.acceleration_limit) = (v, a);
        }
    }
    t
}

#[test]
fn speed_and_acceleration_limits_with_torque_limits_converge_and_pass_the_audit() {
    for (v, a) in [(4.0, f64::INFINITY), (f64::INFINITY, 80.0), (2.0, 30.0)] {
        let task = limited_reference(v, a);
        let t = |grid: usize, algorithm: Solver| {
            let p = plan(&task, &PlanOptions { grid, algorithm, ..Default::default() }).unwrap();
            assert!(p.fallback.is_none(), "{:?}", p.fallback);
            p
        };
        let p = t(1000, Solver::PhasePlane);
        let fine = t(8000, Solver::PhasePlane).duration();
        assert!(
            (p.duration() - fine).abs() < 1e-7 * fine,
            "v = {v}, a = {a}: T(1000) = {}, T(8000) = {fine}",
            p.duration()
        );
        // A second algorithm: the reachability solver, first order in h, extrapolated
        // (its h and h² terms eliminated).
        let r = [1000, 2000, 4000].map(|n| t(n, Solver::Reachability).duration());
        let richardson = (8.0 * r[2] - 6.0 * r[1] + r[0]) / 3.0;
        assert!(
            (richardson - fine).abs() < 1e-5 * fine,
            "v = {v}, a = {a}: reachability extrapolates to {richardson}, phase plane {fine}"
        );
        let audit = common::audit::audit(&p, 500);
        assert!(audit.rates <= 1.0 + 1e-6, "v = {v}, a = {a}: re-evaluated rate / limit = {}", audit.rates);
        assert!(audit.rates >= 1.0 - 1e-3, "v = {v}, a = {a}: the limits never bind ({})", audit.rates);
        assert!(audit.worst <= 1.0 + 1e-6, "v = {v}, a = {a}: re-evaluated |τ|/τmax = {}", audit.worst);
        // Slower than without the limits.
        assert!(p.duration() > plan(&paper1989(), &PlanOptions::default()).unwrap().duration());
    }
}

#[test]
fn limits_that_are_not_positive_numbers_are_refused_naming_the_joint() {
    for (field, bad) in [(0, -1.0), (0, f64::NAN), (1, 0.0), (1, f64::NEG_INFINITY)] {
        let mut task = paper1989();
        let l = &mut task.arms[1].robot.links[2];
        if field == 0 {
            l.velocity_limit = bad
        } else {
            l.acceleration_limit = bad
        }
        let e = plan(&task, &PlanOptions::default()).err().expect("refused").to_string();
        let name = ["velocity", "acceleration"][field];
        assert!(
            e.contains("arm 2") && e.contains("joint 3") && e.contains(&format!("{name} limit must be > 0")),
            "{e}"
        );
    }
}

/// Speed limits alone (no torque or acceleration limit acts on the moving joint): the
/// motion would leave rest, and come to it, with ṡ jumping, at infinite joint
/// accelerations. Here the phase plane planned T = 0.5 s, ṡ = 2 from t = 0 (a still
/// joint's acceleration row, a = q′ = 6e-17, let s̈ reach 2e16), and the audit passed
/// it; on the reference task the phase plane stalled and the stand-in planned
/// accelerations of 1/h, the grid's. Both solvers now refuse, and the audit checks
/// that the joints leave and reach the ends at the task's ṡ; at the speed limit from
/// end to end no acceleration is needed, and it plans exactly.
#[test]
fn speed_limits_alone_refuse_to_leave_rest_and_plan_at_the_limit_throughout() {
    let mut task = base_turn(1.0, 2.0, f64::INFINITY);
    for algorithm in [Solver::PhasePlane, Solver::Reachability] {
        let Err(e) = plan(&task, &PlanOptions { grid: 200, algorithm, ..Default::default() }) else {
            panic!("{algorithm}: planned");
        };
        let msg = e.to_string();
        assert!(msg.contains("nothing bounds the acceleration at s = 0.000000"), "{algorithm}: {msg}");
    }
    // ṡ = 2 at both ends: the speed limit (q′ = 1, 2 rad/s) from end to end, T = 1/2.
    (task.sd_start, task.sd_end) = (2.0, 2.0);
    for algorithm in [Solver::PhasePlane, Solver::Reachability] {
        let p = plan(&task, &PlanOptions { grid: 200, algorithm, ..Default::default() }).unwrap();
        assert!(p.fallback.is_none(), "{:?}", p.fallback);
        assert!((p.duration() - 0.5).abs() < 1e-9, "{algorithm}: T = {}", p.duration());
        let audit = common::audit::audit(&p, 400);
        assert!((audit.rates - 1.0).abs() < 1e-9, "{algorithm}: re-evaluated speed / limit = {}", audit.rates);
    }
}
