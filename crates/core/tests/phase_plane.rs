//! The phase plane on the classes of task that once needed the reachability solver
//! to stand in for it, or planned them conservatively. Each plans by the phase plane
//! itself, and its T at N = 1000 is checked against two independent computations: the
//! same task on a 16× finer grid, and the reachability solver's Richardson
//! extrapolation (first order: T ≈ 2·T(2N) − T(N)).

mod common;

use common::audit::audit;
use common::paths::random_path;
use common::rng::Rng;
use cotopp::math::{Mat3, Vec3, rot_z};
use cotopp::plan::{Plan, PlanOptions, plan};
use cotopp::task::Task;
use cotopp::task::path::{FnPath, PathPoint};
use cotopp::task::reference::paper1989;
use cotopp::topp::{Solver, SwitchKind};
use std::f64::consts::PI;
use std::sync::Arc;

/// Path k of the random-path campaign (`tests/campaign.rs`), on the reference task.
fn campaign_task(k: usize) -> Task {
    let mut rng = Rng(0x5EED_C0707);
    let mut task = paper1989();
    for _ in 0..k {
        let _ = random_path(&mut rng); // draws path k′ < k from the sequence
    }
    task.name = format!("random-{k}");
    task.path = Arc::new(FnPath(random_path(&mut rng)));
    task
}

fn duration(task: &Task, grid: usize, algorithm: Solver) -> f64 {
    let p = plan(task, &PlanOptions { grid, algorithm, ..Default::default() }).unwrap();
    assert!(p.fallback.is_none(), "{}: N = {grid}: {:?}", task.name, p.fallback);
    p.duration()
}

/// The phase plane at N = 1000 against a 16× finer grid (1e-7) and the reachability
/// solver's Richardson extrapolation at N = 4000/8000 (`richardson`).
fn converged(task: &Task, richardson: f64) {
    let t = duration(task, 1000, Solver::PhasePlane);
    let fine = duration(task, 16_000, Solver::PhasePlane);
    assert!(((t - fine) / fine).abs() < 1e-7, "{}: T = {t} at N = 1000, {fine} at N = 16000", task.name);
    let (r1, r2) = (duration(task, 4000, Solver::Reachability), duration(task, 8000, Solver::Reachability));
    let extrapolated = 2.0 * r2 - r1;
    assert!(
        ((t - extrapolated) / t).abs() < richardson,
        "{}: T = {t}, reachability {r1} (N = 4000), {r2} (N = 8000), extrapolated {extrapolated}",
        task.name
    );
    let p = plan(task, &PlanOptions::default()).unwrap();
    let a = audit(&p, 300);
    assert!(a.worst < 1.0 + 1e-3 && a.newton < 1e-6, "{}: re-evaluated {a:?}", task.name);
}

/// Campaign paths 64 and 340. On 64 a torque row of almost zero inertia bounds s̈ so
/// steeply in ṡ² that RK4 steps were inconsistent (stiff) and the curve was taken to
/// have hit the MVC: now such steps are halved down to backward Euler. On 340 the MVC
/// has a kink just past a node (the active pair of rows changes), where the switching
/// point was placed on the node, a grid step early.
#[test]
fn stiff_rows_and_mvc_kinks_plan_without_the_stand_in() {
    for k in [64, 340] {
        converged(&campaign_task(k), 2e-5);
    }
}

/// Campaign paths 28, 91 and 849: singular (zero-inertia) switching points. On 91
/// the switching point was classified on the interval its search started in, not the
/// one it ended in, so it was taken as a tangent one and its curves started in the
/// singular field. On 28 the singular arc was bridged by a straight line over a whole
/// grid step, where the arc curves: the torque at its bound left its limit by 1 %
/// inside; the bridge is an eighth of a step now. On 849 the bridge was refused
/// because its s̈ lay 4·10⁻⁴ outside [β, α] at its end, where that row's inertia is
/// almost zero and the torque moves by 10⁻⁸ of its range: the bridge is judged on the
/// rows now. Each at N = 500, 1000 and 1500, grids that put the singular point in
/// different places between nodes.
#[test]
fn singular_switching_points_plan_without_the_stand_in() {
    for k in [28, 91, 849] {
        let task = campaign_task(k);
        converged(&task, 2e-5);
        let fine = duration(&task, 16_000, Solver::PhasePlane);
        for grid in [500, 1500] {
            let t = duration(&task, grid, Solver::PhasePlane);
            assert!(((t - fine) / fine).abs() < 1e-7, "{}: T = {t} at N = {grid}, {fine} at N = 16000", task.name);
        }
    }
}

/// With Coulomb friction the torque jumps where a joint reverses. Each reversal is
/// located and bracketed by two nodes, so the rows on either side carry their own
/// friction. Before, the rows next to a reversal were tightened for both signs, which
/// slowed the motion there. Viscous friction is left out so that the reachability
/// solver can check the result.
#[test]
fn coulomb_reversals_are_bracketed_and_planned_exactly() {
    let mut checked = 0;
    for k in 0..40 {
        let mut task = campaign_task(k);
        task.friction = true;
        for arm in &mut task.arms {
            for l in &mut arm.robot.links {
                l.viscous = 0.0;
            }
        }
        let Ok(with) = task.sample(1000, 1.0) else { continue };
        let without = Task { friction: false, ..task.clone() }.sample(1000, 1.0).unwrap();
        let reversals = with.constraints.breaks.len() - without.constraints.breaks.len();
        if reversals == 0 || plan(&task, &PlanOptions::default()).is_err() {
            continue;
        }
        // Each bracket is two nodes a millionth of a grid step apart, with the joint's
        // q' of opposite signs at them.
        for &i in &with.constraints.breaks {
            assert!(with.s[i + 1] - with.s[i] < 1e-8, "{}: bracket {} {}", task.name, with.s[i], with.s[i + 1]);
        }
        converged(&task, 2e-5);
        checked += 1;
        if checked == 3 {
            break;
        }
    }
    assert_eq!(checked, 3, "too few campaign paths with joint reversals plan");
}

/// A singular switching point 0.02 of a grid step past a joint reversal's bracket (the
/// object's position turns back while it keeps turning, so no fold): the singular
/// arc stays on its side of the bracket (it reached across, into the other side's
/// friction, and T was 8.8e-6 off at N = 1000). Against a 16× finer grid, friction
/// with viscous terms (the reachability solver cannot take them).
#[test]
fn a_singular_point_beside_a_reversal_keeps_to_its_side() {
    let p0 = Vec3::new(0.29928746124172956, 0.40883245968114423, 0.17221061955948702);
    let v = Vec3::new(0.004686134875462572, 0.07196538483796425, 0.0706686868632572);
    let c = 0.6989059744143438;
    let mut task = paper1989();
    task.name = "turning back while turning".into();
    task.friction = true;
    task.path = Arc::new(FnPath(move |s: f64| {
        let u = s - c;
        PathPoint {
            pos: p0 - v * (u * u),
            dpos: -v * (2.0 * u),
            ddpos: -v * 2.0,
            rot: rot_z(0.2 * s),
            omega: Vec3::new(0.0, 0.0, 0.2),
            domega: Vec3::zeros(),
        }
    }));
    let p = plan(&task, &PlanOptions::default()).unwrap();
    let d = &p.dynamics;
    let beside = |s: f64| d.constraints.breaks.iter().any(|&b| s > d.s[b] && s - d.s[b] < 0.05 * 1e-3);
    assert!(p.switches().iter().any(|w| w.kind == SwitchKind::Singular && beside(w.s)), "{:?}", p.switches());
    let (t, fine) = (duration(&task, 1000, Solver::PhasePlane), duration(&task, 16_000, Solver::PhasePlane));
    assert!(((t - fine) / fine).abs() < 1e-7, "T = {t} at N = 1000, {fine} at N = 16000");
}

/// At the rest instants (ṡ = 0) every joint is at rest and its friction is static:
/// the written torque has no Coulomb term (the model's friction acts on moving joints
/// only) as long as that keeps it within its limit — the re-evaluated torque at rest.
#[test]
fn rest_instants_report_static_friction() {
    let mut task = paper1989();
    task.friction = true;
    let p = plan(&task, &PlanOptions::default()).unwrap();
    for t in [0.0, p.duration()] {
        let smp = p.sample(t);
        assert_eq!(smp.sd, 0.0);
        let guess: Vec<_> = p.joint_path(smp.s).iter().map(|j| j.0).collect();
        let states = task.evaluate(smp.s, 0.0, smp.sdd, &guess, &[]).unwrap();
        let mut row = 0;
        for (a, arm) in task.arms.iter().enumerate() {
            for (jj, j) in arm.robot.active_joints().into_iter().enumerate() {
                let (written, rigid) = (smp.arms[a].tau[jj], states[a].tau[j]);
                let lim = p.dynamics.labels[row].limit;
                assert!(written.abs() <= lim * (1.0 + 1e-9), "t = {t}: arm {} joint {}: {written}", a + 1, j + 1);
                if rigid.abs() <= lim {
                    assert!((written - rigid).abs() < 1e-9 * lim, "t = {t}: {written} vs {rigid}");
                }
                row += 1;
            }
        }
    }
}

/// A path that weaves sideways three times and up and down twice: with friction its
/// joints reverse 35 times at N = 4000. The search used to crawl along the MVC one node per
/// switching point (each integrated back far: O(N²)) and end with no switching point
/// found; a step whose RK4 result fell below zero from inner stages above the MVC was
/// taken for a stall; inside a reversal's bracket the plan's own check read a friction
/// sign the solver had not planned with. Coulomb friction only, so that the
/// reachability solver checks T (Richardson from N = 1000 and 4000, ratio 4).
#[test]
fn many_joint_reversals_plan_by_the_phase_plane() {
    let mut task = paper1989();
    task.name = "weave".into();
    task.friction = true;
    for arm in &mut task.arms {
        for l in &mut arm.robot.links {
            l.viscous = 0.0;
        }
    }
    task.path = Arc::new(FnPath(|s: f64| {
        let (w1, w2) = (6.0 * PI, 4.0 * PI);
        PathPoint {
            pos: Vec3::new(0.22 + 0.11 * s, 0.4 + 0.05 * (w1 * s).sin(), 0.22 + 0.03 * (w2 * s).cos()),
            dpos: Vec3::new(0.11, 0.05 * w1 * (w1 * s).cos(), -0.03 * w2 * (w2 * s).sin()),
            ddpos: Vec3::new(0.0, -0.05 * w1 * w1 * (w1 * s).sin(), -0.03 * w2 * w2 * (w2 * s).cos()),
            rot: Mat3::identity(),
            omega: Vec3::zeros(),
            domega: Vec3::zeros(),
        }
    }));
    let d = task.sample(4000, 1.0).unwrap();
    assert!(d.constraints.breaks.len() >= 30, "{} brackets", d.constraints.breaks.len());
    let t = duration(&task, 4000, Solver::PhasePlane);
    let (r1, r4) = (duration(&task, 1000, Solver::Reachability), duration(&task, 4000, Solver::Reachability));
    let extrapolated = r4 + (r4 - r1) / 3.0;
    assert!(((t - extrapolated) / t).abs() < 1e-4, "T = {t}, reachability {r1}, {r4}: {extrapolated}");
    let p = plan(&task, &PlanOptions { grid: 4000, ..Default::default() }).unwrap();
    let a = audit(&p, 300);
    assert!(a.worst < 1.0 + 1e-3 && a.newton < 1e-6, "re-evaluated {a:?}");
    // N = 1000, with viscous friction too (phase plane only): next to a reversal where
    // a row's inertia is almost zero the timing law between two knots missed the
    // field by 0.34 % of a limit; the grid is now halved where the plan's own check
    // finds that, and planned again.
    for viscous in [false, true] {
        let mut task = task.clone();
        if viscous {
            task.arms = paper1989().arms;
        }
        let (coarse, fine) = (duration(&task, 1000, Solver::PhasePlane), duration(&task, 4000, Solver::PhasePlane));
        eprintln!("weave (viscous: {viscous}): T = {coarse:.9} s at N = 1000, {fine:.9} s at N = 4000");
        assert!(((coarse - fine) / fine).abs() < 1e-6, "viscous {viscous}: {coarse} vs {fine}");
    }
}

/// A joint that does not move (the base joints on a vertical path: q′ is rounding,
/// 10⁻¹⁷) must not look as if it reversed at every node: with friction that gave 260
/// brackets, no switching point and, through the re-evaluation's own random signs,
/// a failed audit. Its q′ is zero now, and its friction static (none needed).
#[test]
fn a_joint_that_does_not_move_has_no_reversals() {
    let still = |_s: f64| [0.0, 0.0, 0.0];
    for (name, z) in
        [("up", (|s| [0.22 + 0.1 * s, 0.1, 0.0]) as fn(f64) -> [f64; 3]), ("down", |s| [0.32 - 0.1 * s, -0.1, 0.0])]
    {
        let mut task = vertical(name, z, still);
        task.friction = true;
        let d = task.sample(1000, 1.0).unwrap();
        assert!(d.constraints.breaks.is_empty(), "{name}: {} brackets", d.constraints.breaks.len());
        assert!(d.joints.iter().all(|jp| jp.dq.iter().all(|v| v[0] == 0.0)), "{name}: the base joints move");
        let (t, fine) = (duration(&task, 1000, Solver::PhasePlane), duration(&task, 8000, Solver::PhasePlane));
        assert!(((t - fine) / fine).abs() < 1e-7, "{name}: {t} vs {fine} at N = 8000");
        let a = audit(&plan(&task, &PlanOptions::default()).unwrap(), 2000);
        assert!(a.worst < 1.0 + 1e-4 && a.newton < 1e-8, "{name}: re-evaluated {a:?}");
    }
}

/// The reference arms and object on a vertical path z(s) from `z` (values and two
/// derivatives), turned about z by `turn(s)` (likewise).
fn vertical(name: &str, z: fn(f64) -> [f64; 3], turn: fn(f64) -> [f64; 3]) -> Task {
    let mut task = paper1989();
    task.name = name.into();
    task.path = Arc::new(FnPath(move |s: f64| {
        let ([z, dz, ddz], [a, da, dda]) = (z(s), turn(s));
        PathPoint {
            pos: Vec3::new(0.3, 0.4, z),
            dpos: Vec3::new(0.0, 0.0, dz),
            ddpos: Vec3::new(0.0, 0.0, ddz),
            rot: Mat3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0),
            omega: Vec3::new(0.0, 0.0, da),
            domega: Vec3::new(0.0, 0.0, dda),
        }
    }));
    task
}

/// The object straight up 0.1 m and straight back down: the two halves as straight
/// paths, and two parameterisations of the whole (z = 0.22 + 0.4·s(1 − s) and
/// z = 0.22 + 0.1·sin πs), whose path velocity vanishes at the top, s = ½.
fn up_and_down(friction: bool) -> [Task; 4] {
    let still = |_s: f64| [0.0, 0.0, 0.0];
    [
        vertical("up", |s| [0.22 + 0.1 * s, 0.1, 0.0], still),
        vertical("down", |s| [0.32 - 0.1 * s, -0.1, 0.0], still),
        vertical("parabola", |s| [0.22 + 0.4 * s * (1.0 - s), 0.4 * (1.0 - 2.0 * s), -0.8], still),
        vertical(
            "sine",
            |s| [0.22 + 0.1 * (PI * s).sin(), 0.1 * PI * (PI * s).cos(), -0.1 * PI * PI * (PI * s).sin()],
            still,
        ),
    ]
    .map(|mut task| {
        task.friction = friction;
        task
    })
}

/// T of both parameterisations of [`up_and_down`] against the sum of its halves
/// planned as separate rest-to-rest motions (the independent answer: each half ends
/// at rest where its path speed is not zero), with the fold on a node (N = 1000:
/// exactly zero velocity for the parabola, 10⁻¹⁷ for the sine) and between two
/// (N = 999, where it is located), to `tol`; their torques re-evaluated within
/// `limit`. A path that ends (or starts) at the fold, where the object is at rest
/// whatever ṡ is, plans as the upper (lower) half, every joint at rest at both ends.
/// Returns the halves' sum and the plans of the whole at N = 1000.
fn folds_match_the_halves(friction: bool, tol: f64, limit: f64) -> (f64, Vec<Plan>) {
    let [up, down, parabola, sine] = up_and_down(friction);
    let halves = duration(&up, 4000, Solver::PhasePlane) + duration(&down, 4000, Solver::PhasePlane);
    let mut plans = Vec::new();
    for task in [&parabola, &sine] {
        for grid in [1000, 999] {
            let t = duration(task, grid, Solver::PhasePlane);
            eprintln!("{} (friction {friction}, N = {grid}): T = {t:.9} s, halves {halves:.9} s", task.name);
            assert!(((t - halves) / halves).abs() < tol, "{} (N = {grid}): {t} vs halves {halves}", task.name);
        }
        let p = plan(task, &PlanOptions::default()).unwrap();
        let a = audit(&p, 2000);
        assert!(a.worst < 1.0 + limit && a.newton < 1e-8 && a.gap < 1e-6, "{}: re-evaluated {a:?}", task.name);
        plans.push(p);
    }
    // The fold a hair past node 500 of N = 1000 (the path starts as far before the
    // parabola's, 10⁻¹⁴ m lower): the node gives way to it. (It used to stay, and
    // left T 0.12 % too long; with friction, the fold's bracket was refused as a corner.)
    for d in [1e-7, 1e-9] {
        let whole = parabola.clone();
        let shifted =
            Task { path: Arc::new(FnPath(move |s: f64| whole.path.eval(s - d).unwrap())), ..parabola.clone() };
        let t = duration(&shifted, 1000, Solver::PhasePlane);
        assert!(((t - halves) / halves).abs() < tol, "a fold {d} past a node: {t} vs halves {halves}");
    }
    let mut top = parabola.clone();
    top.s_end = 0.5;
    let mut from_top = parabola;
    from_top.s_start = 0.5;
    for (task, half) in [(&top, &up), (&from_top, &down)] {
        let (t, want) = (duration(task, 1000, Solver::PhasePlane), duration(half, 4000, Solver::PhasePlane));
        assert!(((t - want) / want).abs() < tol, "ends at the fold: {t} vs {want}");
        let p = plan(task, &PlanOptions::default()).unwrap();
        let a = audit(&p, 2000);
        assert!(a.worst < 1.0 + limit && a.newton < 1e-8, "ends at the fold: re-evaluated {a:?}");
        for t in [0.0, p.duration()] {
            let smp = p.sample(t);
            assert!(smp.arms.iter().all(|arm| arm.qd.iter().all(|v| v.abs() < 1e-9)), "t = {t}: {:?}", smp.arms);
        }
    }
    (halves, plans)
}

/// Folds with joint friction: at the top every joint reverses at once, and its
/// Coulomb torque jumps from one sign to the other. The plan is the two sides'
/// rest-to-rest plans joined (ṡ may jump at the fold, where the object is at rest),
/// so it must equal the sum of the halves ([`folds_match_the_halves`]; friction
/// plans meet their limits to 5e-5 between knots, reference.rs). At the fold the
/// joints are at rest, their friction static, and the torques within their limits;
/// with two folds the plan is three straight pieces'.
#[test]
fn folds_with_friction_join_two_rest_to_rest_halves() {
    let (_, plans) = folds_match_the_halves(true, 1e-7, 5e-5);
    for p in plans {
        // The instant of the fold (s = ½), and either side of it.
        let (mut lo, mut hi) = (0.0, p.duration());
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p.sample(mid).s < 0.5 { lo = mid } else { hi = mid }
        }
        for t in [lo - 1e-6, lo, hi, hi + 1e-6] {
            let smp = p.sample(t);
            let mut row = 0;
            for (arm, a_s) in smp.arms.iter().enumerate() {
                for (jj, tau) in a_s.tau.iter().enumerate() {
                    let lim = p.labels()[row].limit;
                    row += 1;
                    assert!(tau.abs() <= lim * (1.0 + 1e-6), "t = {t}: arm {arm} joint {jj}: {tau} beyond {lim}");
                }
                if (t - lo).abs() < 1e-9 {
                    assert!(a_s.qd.iter().all(|v| v.abs() < 1e-6), "t = {t}: the fold's joints move: {:?}", a_s.qd);
                }
            }
        }
    }
    // Two folds (up, down past the start, back up).
    let still = |_s: f64| [0.0, 0.0, 0.0];
    let with_friction = |mut t: Task| {
        t.friction = true;
        t
    };
    let wave = with_friction(vertical(
        "wave",
        |s| {
            let w = 2.0 * PI;
            [0.22 + 0.05 * (w * s).sin(), 0.05 * w * (w * s).cos(), -0.05 * w * w * (w * s).sin()]
        },
        still,
    ));
    let pieces: f64 = [
        vertical("up", |s| [0.22 + 0.05 * s, 0.05, 0.0], still),
        vertical("down", |s| [0.27 - 0.1 * s, -0.1, 0.0], still),
        vertical("up again", |s| [0.17 + 0.05 * s, 0.05, 0.0], still),
    ]
    .into_iter()
    .map(|piece| duration(&with_friction(piece), 4000, Solver::PhasePlane))
    .sum();
    let t = duration(&wave, 1000, Solver::PhasePlane);
    assert!(((t - pieces) / pieces).abs() < 1e-7, "two folds: {t} vs the pieces' {pieces}");
}

/// Random folds: the object out along a random direction and back, P = P₀ − v·(s − c)²,
/// turning back about z at the same time, θ = w·(s − c)², with friction and without.
/// Each plans by the phase plane and agrees with a 4× finer grid. (Passed as one node
/// along its singular arc, fold 5 without friction needed the stand-in at N = 4000;
/// in a first probe of 60, 3 did.)
#[test]
fn random_folds_plan_by_the_phase_plane() {
    let mut rng = Rng(0xF01D);
    let mut planned = 0;
    for k in 0..30 {
        let p0 = Vec3::new(rng.range(0.2, 0.4), rng.range(0.25, 0.5), rng.range(0.15, 0.3));
        let v = Vec3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), rng.range(-0.1, 0.1));
        let (w, c) = (rng.range(-0.4, 0.4), rng.range(0.2, 0.8));
        let path = move |s: f64| {
            let u = s - c;
            PathPoint {
                pos: p0 - v * (u * u),
                dpos: -v * (2.0 * u),
                ddpos: -v * 2.0,
                rot: rot_z(-w * u * u),
                omega: Vec3::new(0.0, 0.0, -2.0 * w * u),
                domega: Vec3::new(0.0, 0.0, -2.0 * w),
            }
        };
        for friction in [false, true] {
            let mut task = paper1989();
            (task.name, task.friction, task.path) = (format!("fold {k}"), friction, Arc::new(FnPath(path)));
            // Some leave the arms' reach: those fail, and say so.
            let Ok(p) = plan(&task, &PlanOptions::default()) else { continue };
            assert!(p.fallback.is_none(), "{} (friction {friction}): {:?}", task.name, p.fallback);
            let fine = duration(&task, 4000, Solver::PhasePlane);
            let gap = ((p.duration() - fine) / fine).abs();
            assert!(
                gap < 1e-6,
                "{} (friction {friction}): T = {} at N = 1000, {fine} at 4000",
                task.name,
                p.duration()
            );
            planned += 1;
        }
    }
    assert!(planned >= 20, "only {planned} of 60 random folds plan");
}

/// Folds: the object goes straight up 0.1 m and straight back down, so its path
/// velocity and every torque's s̈ coefficient vanish at the top. The phase plane
/// passes the fold along a singular arc at the one ṡ its torques allow there. T does
/// not depend on how s runs along the path ([`folds_match_the_halves`]).
#[test]
fn folds_are_passed_exactly() {
    let (halves, _) = folds_match_the_halves(false, 1e-8, 1e-5);
    // The object also turns to and fro about the vertical: its angular velocity
    // vanishes at the same fold. Against a 16× finer grid.
    let turning = vertical(
        "turning",
        |s| [0.22 + 0.1 * (PI * s).sin(), 0.1 * PI * (PI * s).cos(), -0.1 * PI * PI * (PI * s).sin()],
        |s| [0.3 * (PI * s).sin(), 0.3 * PI * (PI * s).cos(), -0.3 * PI * PI * (PI * s).sin()],
    );
    let (t, fine) = (duration(&turning, 999, Solver::PhasePlane), duration(&turning, 16_000, Solver::PhasePlane));
    assert!(((t - fine) / fine).abs() < 1e-7 && t > halves, "turning: {t} vs {fine} (N = 16000)");
}

/// The reference object turned on the spot, about z by π/6 at the path's midpoint,
/// shared optimally (one internal force). The internal force's coefficient in arm 2's
/// base torque changes sign at s ≈ 0.803; between nodes there rounding left no λ at
/// all, and the plan took the midpoint of the rows' intervals of λ, one of them
/// huge and far off (e → 0): the check found 56× a limit and the stand-in planned
/// (N = 1000), or the phase plane stalled, an error (N = 250, 4000). Now the λ of the
/// least excess: by the phase plane at every N, T(1000) within 1e-7 of T(4000) and of
/// the turn eased by smoothstep (rest to rest, T does not depend on how s runs), and
/// within 1e-6 of the reachability solver's Richardson extrapolation (0.1101899 s).
#[test]
fn turning_on_the_spot_with_optimal_sharing_plans_by_the_phase_plane() {
    use cotopp::plan::LoadSharing;
    let turn = |eased: bool| {
        let mut task = paper1989();
        task.path = Arc::new(FnPath(move |s: f64| {
            let (w, dw, ddw) =
                if eased { (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s) } else { (s, 1.0, 0.0) };
            let k = PI / 6.0;
            PathPoint {
                pos: Vec3::new(0.275, 0.385, 0.22),
                dpos: Vec3::zeros(),
                ddpos: Vec3::zeros(),
                rot: rot_z(k * w),
                omega: Vec3::new(0.0, 0.0, k * dw),
                domega: Vec3::new(0.0, 0.0, k * ddw),
            }
        }));
        task
    };
    let opt =
        |grid, algorithm| PlanOptions { grid, algorithm, load_sharing: LoadSharing::Optimal, ..Default::default() };
    let t_at = |task: &Task, grid, algorithm| {
        let p = plan(task, &opt(grid, algorithm)).unwrap();
        assert!(p.fallback.is_none(), "N = {grid}: {:?}", p.fallback);
        p.duration()
    };
    let (linear, eased) = (turn(false), turn(true));
    let t = t_at(&linear, 1000, Solver::PhasePlane);
    for (task, grid) in [(&linear, 250), (&linear, 4000), (&eased, 1000)] {
        let other = t_at(task, grid, Solver::PhasePlane);
        assert!(((t - other) / t).abs() < 1e-7, "T = {t} at N = 1000, {other} (N = {grid}, {})", task.name);
    }
    let (r1, r2) = (t_at(&linear, 4000, Solver::Reachability), t_at(&linear, 8000, Solver::Reachability));
    assert!(((t - (2.0 * r2 - r1)) / t).abs() < 1e-6, "T = {t}, reachability {r1}, {r2}");
    let p = plan(&linear, &opt(1000, Solver::PhasePlane)).unwrap();
    let a = audit(&p, 2000);
    assert!(a.worst < 1.0 + 1e-4 && a.newton < 1e-8, "re-evaluated {a:?}");
}
