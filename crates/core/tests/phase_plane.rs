//! The phase plane on the classes of task that once needed the reachability solver
//! to stand in for it, or planned them conservatively. Each plans by the phase plane
//! itself, and its T at N = 1000 is checked against two independent computations: the
//! same task on a 16× finer grid, and the reachability solver's Richardson
//! extrapolation (first order: T ≈ 2·T(2N) − T(N)).

mod common;

use common::audit::audit;
use common::paths::random_path;
use common::rng::Rng;
use cotopp::plan::{PlanOptions, plan};
use cotopp::task::Task;
use cotopp::task::path::FnPath;
use cotopp::task::reference::paper1989;
use cotopp::topp::Solver;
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
