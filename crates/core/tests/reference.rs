//! The reference task (docs/reference-task.md) end to end: the plan is honest (its torques,
//! re-evaluated from first principles, stay within the limits), bang-bang, and
//! converged in the grid; bad tasks fail with errors that name arm and s.

mod common;

use cotopp::math::Vec3;
use cotopp::plan::{Plan, PlanOptions, plan};
use cotopp::task::reference::{paper1989, paper1989_6dof};
use cotopp::task::{Task, path};
use std::sync::Arc;

/// Relative torque tolerance of the re-evaluated trajectory at N = 1000. The plan meets
/// the limits exactly at its knots (grid nodes, switching points and every hand-over of
/// the active joint); between knots its interpolation is high-order. Measured worst:
/// 1.4e-6 (three-joint), 1.4e-6 (six-joint), in the first interval from rest.
const TORQUE_TOL: f64 = 1e-5;
/// The same with viscous friction on (see `friction_plans_are_within_limits_and_slower`).
const FRICTION_TORQUE_TOL: f64 = 5e-5;

fn planned(task: &Task, n: usize) -> Plan {
    plan(task, &PlanOptions { grid: n, ..Default::default() }).unwrap_or_else(|e| panic!("{}: {e}", task.name))
}

/// (worst |τ|/τmax, fraction of instants at a limit, plan-vs-re-evaluation gap).
fn audit(p: &Plan, m: usize) -> (f64, f64, f64) {
    let a = common::audit::audit(p, m);
    assert!(a.newton < 1e-9, "{}: the grasp wrenches miss the object's Newton–Euler by {}", p.task.name, a.newton);
    (a.worst, a.bang, a.gap)
}

fn check_task(task: Task) {
    let p = planned(&task, 1000);
    // 10× finer than the default 1 ms output: the knots are ~1000, samples 10 000.
    let (worst, bang, gap) = audit(&p, 10 * p.trajectory.knot_times().len());
    eprintln!("{}: worst re-evaluated |τ|/τmax − 1 = {:.3e}", task.name, worst - 1.0);
    assert!(worst <= 1.0 + TORQUE_TOL, "{}: worst |τ|/τmax = {worst}", task.name);
    assert!(gap < 1e-6, "{}: sampled torques differ from re-evaluation by {gap} of the limit", task.name);
    assert!(bang > 0.99, "{}: only {bang} of the motion has a joint at its limit", task.name);
    // Rest to rest.
    let (a, b) = (p.sample(0.0), p.sample(p.duration()));
    assert!(a.sd == 0.0 && b.sd.abs() < 1e-9 && (b.s - 1.0).abs() < 1e-12);
}

#[test]
fn reference_plan_is_within_limits_and_bang_bang() {
    check_task(paper1989());
}

#[test]
fn six_joint_variant_is_within_limits_and_bang_bang() {
    check_task(paper1989_6dof());
}

#[test]
fn friction_plans_are_within_limits_and_slower() {
    for task in [paper1989(), paper1989_6dof()] {
        let t0 = planned(&task, 1000).duration();
        let mut f = task.clone();
        f.friction = true;
        let p = planned(&f, 1000);
        assert!(p.duration() > t0, "friction must cost time: {} vs {t0}", p.duration());
        let (worst, bang, _) = audit(&p, 4000);
        // Viscous friction puts an s^{3/2} term into ṡ² next to rest, which the cubic
        // between the first knots cannot carry exactly: measured worst 1.9e-5 there.
        assert!(worst <= 1.0 + FRICTION_TORQUE_TOL && bang > 0.99, "{}: {worst} {bang}", task.name);
    }
}

#[test]
fn duration_converges_as_the_grid_is_refined() {
    for task in [paper1989(), paper1989_6dof()] {
        let t: Vec<f64> = [125, 250, 500, 1000, 4000].iter().map(|&n| planned(&task, n).duration()).collect();
        let limit = t[4];
        let err: Vec<f64> = t[..4].iter().map(|v| (v - limit).abs() / limit).collect();
        eprintln!("{}: |T(N) − T(4000)|/T at N = 125, 250, 500, 1000: {err:?}", task.name);
        assert!(err[3] < 1e-4, "{}: T(1000) off by {} of T(4000)", task.name, err[3]);
        // Settled: even the coarsest grid is within 1e-6 (measured ≈ 1e-7; RK4 in s,
        // knots at every hand-over, extra knots next to rest).
        assert!(err.iter().all(|&e| e < 1e-6), "{}: not settled: {err:?}", task.name);
    }
}

#[test]
fn torque_scale_scales_the_motion() {
    // Without gravity, τ ∝ (s̈, ṡ²): scaling every limit by k scales time by 1/√k.
    let mut task = paper1989();
    task.gravity = Vec3::zeros();
    let opt = |k: f64| PlanOptions { grid: 1000, torque_scale: k, ..Default::default() };
    let t1 = plan(&task, &opt(1.0)).unwrap().duration();
    let t4 = plan(&task, &opt(4.0)).unwrap().duration();
    assert!((t1 / t4 - 2.0).abs() < 1e-9, "{t1} {t4}");
}

fn err_of(task: &Task) -> String {
    match plan(task, &PlanOptions { grid: 200, ..Default::default() }) {
        Ok(p) => panic!("{} planned (T = {}), expected an error", task.name, p.duration()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unreachable_path_names_the_arm_and_s() {
    let mut task = paper1989();
    task.path =
        Arc::new(path::line(Vec3::new(0.22, 0.22, 0.22), Vec3::new(2.2, 0.22, 0.22), nalgebra::Matrix3::identity()));
    // The object drifts away from both bases; arm 2 (1 m further along y) loses it first.
    let e = err_of(&task);
    assert!(e.contains("arm 2") && e.contains("at s = ") && e.contains("out of reach"), "{e}");
}

#[test]
fn joint_limit_violation_names_the_joint_and_s() {
    let mut task = paper1989();
    // Arm 2 joint 1 moves from about −60° upwards; cap it at −58°.
    task.arms[1].robot.links[0].q_max = (-58f64).to_radians();
    let e = err_of(&task);
    assert!(
        e.contains("arm 2") && e.contains("joint 1") && e.contains("outside its limits") && e.contains("at s = "),
        "{e}"
    );
}

#[test]
fn gravity_beyond_the_torque_limits_is_infeasible_at_rest() {
    let task = paper1989();
    let e =
        plan(&task, &PlanOptions { grid: 200, torque_scale: 0.05, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("even at rest") && e.contains("arm") && e.contains("joint") && e.contains("s = "), "{e}");
    // A limit scaled to almost nothing is written as a person writes it, not as 300
    // decimals: joint 2's limit times 1e-300.
    let tiny = plan(&task, &PlanOptions { grid: 200, torque_scale: 1e-300, ..Default::default() }).err().unwrap();
    let e = tiny.to_string();
    let limit = task.arms[0].robot.links[1].torque_limit * 1e-300;
    assert!(e.contains("arm 1 joint 2") && e.contains(&format!("its limit {} N m", cotopp::math::human(limit))), "{e}");
    assert!(e.len() < 400 && e.contains("e-298") && e.contains("e-299"), "{e}");
}

#[test]
fn infeasible_at_rest_names_the_joints_that_conflict_and_their_static_torques() {
    // Gravity 10⁴ times the earth's: each joint alone could be kept within its limit
    // by some path acceleration s̈ (the object accelerating along its path takes load
    // off it), but not all by one s̈. Joint 1 turns about the vertical and carries no
    // static torque: it must not be the one blamed for gravity (it was, as the first
    // pair that failed, "arm 1 joint 1 … the static torque exceeds its limit").
    let mut task = paper1989();
    task.gravity *= 1e4;
    let e = plan(&task, &PlanOptions { grid: 200, ..Default::default() }).err().unwrap().to_string();
    // The static torques, evaluated apart from the solver at the start's configuration.
    let s0 = task.s_start;
    let p = plan(&paper1989(), &PlanOptions { grid: 200, ..Default::default() }).unwrap();
    let q: Vec<_> = p.joint_path(s0).iter().map(|j| j.0).collect();
    let st = task.evaluate(s0, 0.0, 0.0, &q, &[]).unwrap();
    let (joint2, joint1) = (st[0].tau[1], st[0].tau[0]);
    assert!(joint1.abs() < 1e-9 * joint2.abs(), "joint 1 {joint1}, joint 2 {joint2}");
    assert!(e.contains("even at rest at s = 0.000000") && !e.contains("joint 1"), "{e}");
    let named = format!("arm 1 joint 2: static torque {} N m, its limit 186.4 N m", cotopp::math::human(joint2));
    assert!(e.contains(&named), "{e}\nwants {named}");
    // A link of 10³⁰⁰ kg: the pair is arm 1 joint 2 and a joint 1 whose limit bounds
    // s̈, its static torque rounding (10⁻¹⁶ N m), not shown as a load.
    let mut task = paper1989();
    task.arms[0].robot.links[1].mass = 1e300;
    let e = plan(&task, &PlanOptions { grid: 200, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("arm 1 joint 2: static torque") && e.contains("joint 1: its limit 97.6 N m)"), "{e}");
}

#[test]
fn singular_or_degenerate_tasks_are_errors_not_nan() {
    // Straight up through the shoulder axis of arm 1: the Jacobian degenerates there.
    let mut task = paper1989();
    task.path = Arc::new(path::line(
        Vec3::new(0.0, 0.06 + 0.15005, 0.3),
        Vec3::new(0.0, 0.06 + 0.15005, 1.6),
        nalgebra::Matrix3::identity(),
    ));
    let e = err_of(&task);
    assert!(e.contains("arm") && e.contains("s = "), "{e}");
    // Empty s range.
    let mut task = paper1989();
    task.s_end = task.s_start;
    assert!(err_of(&task).contains("empty"));
    // A path that returns NaN.
    let mut task = paper1989();
    task.path = Arc::new(path::FnPath(|s| {
        let mut p = path::PaperPath.point(s);
        if s > 0.5 {
            p.pos.x = f64::NAN;
        }
        p
    }));
    assert!(err_of(&task).contains("not finite"));
    // A 3-joint arm cannot hold a rigid grasp.
    let mut task = paper1989();
    task.arms[0].grasp = cotopp::task::Grasp::Rigid(Vec3::zeros(), nalgebra::Matrix3::identity());
    assert!(err_of(&task).contains("rigid grasp"));
}

/// The allocation-free outputs (the FMU's, the CSV's) and the structured sample are
/// the same plan: every column, found by its name, holds the sample's value; and
/// `done` flips at T.
#[test]
fn outputs_by_name_are_the_sample_and_done_flips_at_t() {
    let mut task = paper1989();
    task.friction = true;
    let p = planned(&task, 300);
    let layout = p.layout();
    let col = |name: &str| layout.columns().iter().position(|c| c.name == name).unwrap_or_else(|| panic!("{name}"));
    let mut out = vec![0.0; layout.len()];
    for k in 0..=40 {
        let t = -0.05 + (p.duration() + 0.1) * k as f64 / 40.0;
        let done = p.write_outputs(t, &mut out);
        assert_eq!(done, t >= p.duration());
        let smp = p.sample(t);
        let mut want = vec![("s".to_string(), smp.s), ("sd".into(), smp.sd), ("sdd".into(), smp.sdd)];
        for (a, arm) in smp.arms.iter().enumerate() {
            for j in 0..3 {
                for (q, v) in [("q", arm.q[j]), ("qd", arm.qd[j]), ("qdd", arm.qdd[j]), ("tau", arm.tau[j])] {
                    want.push((format!("arm{}.{q}[{}]", a + 1, j + 1), v));
                }
                want.push((format!("arm{}.f[{}]", a + 1, j + 1), arm.wrench[j]));
            }
        }
        for (c, v) in ["x", "y", "z"].iter().zip(smp.object) {
            want.push((format!("object.{c}"), v));
        }
        assert_eq!(want.len(), layout.len(), "every column checked");
        for (name, v) in want {
            let got = out[col(&name)];
            assert!((got - v).abs() <= 1e-12 * (1.0 + v.abs()), "t = {t}, {name}: {got} vs {v}");
        }
    }
}

/// The same task gives the same plan on any number of cores: the work split over
/// threads (the projection's passes, the check between knots, the saturations) is
/// cut where it does not change a result, even by rounding.
#[test]
fn a_plan_is_the_same_on_any_number_of_cores() {
    let mut task = paper1989_6dof();
    task.friction = true;
    let opt = PlanOptions { grid: 3000, load_sharing: cotopp::plan::LoadSharing::Optimal, ..Default::default() };
    let run = |threads| {
        cotopp::par::set_threads(threads);
        let p = plan(&task, &opt).unwrap();
        let times: Vec<f64> = (0..=200).map(|k| p.duration() * k as f64 / 200.0).collect();
        (p.duration(), p.dynamics.s.clone(), format!("{:?}", p.saturations()), p.outputs_at(&times))
    };
    let one = run(1);
    for threads in [2, 3, 7] {
        let other = run(threads);
        assert!(one.0 == other.0 && one.1 == other.1, "{threads} threads: T or the grid differ");
        assert_eq!(one.2, other.2, "{threads} threads: the saturations differ");
        assert!(one.3 == other.3, "{threads} threads: the outputs differ");
    }
}
