//! The reachability solver and optimal load sharing on whole tasks: agreement with the
//! phase-plane solver, honest torques re-evaluated from the output (internal forces
//! included), the object's Newton–Euler met by the grasp wrenches, and grasp-force
//! limits respected.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use common::audit::audit;
use cotopp::plan::{LoadSharing, Plan, PlanOptions, plan};
use cotopp::task::Task;
use cotopp::task::reference::{paper1989, paper1989_6dof};
use cotopp::topp::{Solver, Trajectory, reachability};

/// Torque tolerance of reachability plans, relative to the limit. The interpolation
/// discretisation meets every constraint at both ends of each stage; inside a stage
/// the coefficients curve while s̈ stays constant, an O(h²) excess. Measured worst at
/// N = 1000 (`cargo test --release --test load_sharing -- --nocapture`): 6.4e-7 (min-norm),
/// 5.2e-6 (optimal); 2.3e-4 for the six-joint optimal plan at N = 200.
const RA_TORQUE_TOL: f64 = 1e-3;

fn make(task: &Task, n: usize, algorithm: Solver, load_sharing: LoadSharing) -> Plan {
    plan(task, &PlanOptions { grid: n, algorithm, load_sharing, ..Default::default() })
        .unwrap_or_else(|e| panic!("{} ({algorithm}, {load_sharing}): {e}", task.name))
}

fn script(name: &str) -> Task {
    cotopp_script::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts").join(name)).unwrap()
}

#[test]
fn reachability_agrees_with_the_phase_plane_on_tasks() {
    for task in [paper1989(), paper1989_6dof(), script("straight-carry.rhai"), script("lift-and-turn.rhai")] {
        let pp = make(&task, 4000, Solver::PhasePlane, LoadSharing::MinNorm).duration();
        let gaps: Vec<f64> = [250, 1000, 4000]
            .iter()
            .map(|&n| (make(&task, n, Solver::Reachability, LoadSharing::MinNorm).duration() - pp) / pp)
            .collect();
        eprintln!(
            "{}: T = {pp:.9} s; reachability − phase plane at N = 250/1000/4000: {:.2e} {:.2e} {:.2e}",
            task.name, gaps[0], gaps[1], gaps[2]
        );
        // Reachability is first order and conservative (slower); the gap halves per doubling.
        assert!(gaps.iter().all(|&g| g > -1e-9), "{}: {gaps:?}", task.name);
        assert!(gaps[2] < 0.5 * gaps[1] && gaps[1] < 0.5 * gaps[0], "{}: {gaps:?}", task.name);
        assert!(gaps[1] < 5e-3, "{}: {gaps:?}", task.name);
    }
}

fn check(p: &Plan, what: &str) {
    let a = audit(p, 8000);
    eprintln!(
        "{what}: T = {:.9} s, worst re-evaluated |τ|/τmax − 1 = {:.2e}, Newton–Euler residual {:.1e}",
        p.duration(),
        a.worst - 1.0,
        a.newton
    );
    assert!(a.worst <= 1.0 + RA_TORQUE_TOL, "{what}: worst |τ|/τmax = {}", a.worst);
    // The plan's torque interpolates the node coefficients (O(h⁴)); measured 2.4e-6 at N = 200.
    assert!(a.gap < 1e-5, "{what}: plan torque vs re-evaluation {}", a.gap);
    assert!(a.newton < 1e-8, "{what}: grasp wrenches miss Newton–Euler by {}", a.newton);
    // (No bang-bang fraction here: a stage's constraint is active at its ends, and the
    // torque drifts by O(h) inside it with s̈ held constant.)
    let (s, e) = (p.sample(0.0), p.sample(p.duration()));
    assert!(s.sd == 0.0 && e.sd.abs() < 1e-9 && (e.s - p.task.s_end).abs() < 1e-12);
}

#[test]
fn optimal_sharing_is_faster_and_honest() {
    for task in [paper1989(), script("straight-carry.rhai")] {
        let mn = make(&task, 1000, Solver::Reachability, LoadSharing::MinNorm);
        let op = make(&task, 1000, Solver::Reachability, LoadSharing::Optimal);
        check(&mn, &format!("{} min-norm", task.name));
        check(&op, &format!("{} optimal", task.name));
        eprintln!("{}: optimal sharing saves {:.2} %", task.name, 100.0 * (1.0 - op.duration() / mn.duration()));
        assert!(op.duration() < mn.duration(), "{}: {} vs {}", task.name, op.duration(), mn.duration());
        // The internal force is used: somewhere the grasp forces differ from W⁺·F_o.
        let used = (0..100).any(|k| {
            let smp = op.sample(op.duration() * k as f64 / 100.0);
            op.internal_forces(smp.s, smp.sd, smp.sdd).iter().any(|l| l.abs() > 1.0)
        });
        assert!(used, "{}: no internal force anywhere", task.name);
    }
}

#[test]
fn six_joint_optimal_sharing_is_faster_and_honest_with_reachability() {
    // Rigid grasps: six internal forces (squeeze, shear, twist).
    let task = paper1989_6dof();
    let mn = make(&task, 200, Solver::Reachability, LoadSharing::MinNorm);
    let op = make(&task, 200, Solver::Reachability, LoadSharing::Optimal);
    check(&op, "paper1989-6dof optimal (N = 200)");
    eprintln!("six-joint: optimal sharing saves {:.2} %", 100.0 * (1.0 - op.duration() / mn.duration()));
    assert!(op.duration() < mn.duration());
}

#[test]
fn six_internal_forces_projected_match_the_general_lp() {
    // The same constraints two ways: projected out (circuit rows, then the exact
    // two-variable LPs) and kept as variables of one general LP per stage (microlp).
    let task = paper1989_6dof();
    let mut d = task.sample(80, 1.0).unwrap();
    d.constraints = d.with_free_internal_forces();
    assert_eq!(d.constraints.m, 6);
    let t = |p: cotopp::topp::Profile| Trajectory::from_profile(&p).unwrap().duration;
    let projected = t(cotopp::topp::TimeOptimal::solve(&cotopp::topp::Reachability, &d.constraints, 0.0, 0.0).unwrap());
    let general = t(reachability::solve(&d.constraints, 0.0, 0.0).unwrap());
    eprintln!("six-joint, N = 80: projected {projected:.9} s, general LP {general:.9} s");
    // The general LP lowers each controllable set by 1e-8 (its tolerances).
    assert!((projected - general).abs() < 1e-6 * general, "projected {projected} vs microlp {general}");
}

#[test]
fn projection_matches_the_general_lp_on_the_reference_task() {
    let task = paper1989();
    let mut d = task.sample(300, 1.0).unwrap();
    d.constraints = d.with_free_internal_forces();
    assert_eq!(d.constraints.m, 1);
    let t = |general| {
        Trajectory::from_profile(&reachability::solve_with(&d.constraints, 0.0, 0.0, general).unwrap())
            .unwrap()
            .duration
    };
    let (fm, lp) = (t(false), t(true));
    assert!((fm - lp).abs() < 1e-6 * lp, "Fourier–Motzkin {fm} vs microlp {lp}");
}

/// The largest grasp-force component (object frame) a plan uses.
fn peak_grasp_force(p: &Plan) -> f64 {
    let mut peak: f64 = 0.0;
    for k in 0..=400 {
        let smp = p.sample(p.duration() * k as f64 / 400.0);
        let rot = p.task.path.eval(smp.s).unwrap().rot;
        for a in &smp.arms {
            peak = peak.max((rot.transpose() * cotopp::math::Vec3::new(a.wrench[0], a.wrench[1], a.wrench[2])).amax());
        }
    }
    peak
}

#[test]
fn grasp_force_limits_hold_and_cost_time() {
    for (algorithm, sharing) in [
        (Solver::PhasePlane, LoadSharing::Optimal),
        (Solver::Reachability, LoadSharing::Optimal),
        (Solver::Reachability, LoadSharing::MinNorm),
        (Solver::PhasePlane, LoadSharing::MinNorm),
    ] {
        let free = make(&paper1989(), 500, algorithm, sharing);
        // Limit every grasp to 70 % of the largest force the unlimited plan uses.
        let limit = 0.7 * peak_grasp_force(&free);
        let mut task = paper1989();
        for arm in &mut task.arms {
            arm.grasp_force_limit = Some(limit);
        }
        let p = make(&task, 500, algorithm, sharing);
        let a = audit(&p, 4000);
        eprintln!(
            "{algorithm}, {sharing}: grasp limit {limit:.1} N: T = {:.6} s (unlimited {:.6} s), worst |f|/limit = {:.6}",
            p.duration(),
            free.duration(),
            a.grasp
        );
        let tol = if algorithm == Solver::PhasePlane { 1e-5 } else { RA_TORQUE_TOL };
        assert!(a.grasp <= 1.0 + tol, "{sharing}: grasp force {} of its limit", a.grasp);
        assert!(a.grasp > 0.99, "{sharing}: the grasp limit is never reached ({})", a.grasp);
        assert!(a.worst <= 1.0 + tol && a.newton < 1e-8);
        assert!(p.duration() > free.duration(), "{} vs {}", p.duration(), free.duration());
    }
}

/// Optimal sharing in the phase plane against itself on a finer grid and against
/// reachability's Richardson extrapolation (first order: 2·T(2N) − T(N)), an
/// independent solver: T at N = 1000 within `gap_tol` of N = `fine`, Richardson from
/// `fine`/2 and `fine` within `richardson_tol`; the plan audited at 8000 instants and
/// faster than min-norm sharing.
fn converges_like_min_norm(mut task: Task, friction: bool, fine: usize, gap_tol: f64, richardson_tol: f64) {
    task.friction = friction;
    let what = format!("{}{}", task.name, if friction { " with friction" } else { "" });
    let pp = |n| {
        let p = make(&task, n, Solver::PhasePlane, LoadSharing::Optimal);
        assert!(p.fallback.is_none(), "{what}: {:?}", p.fallback);
        p
    };
    let (coarse, fine_plan) = (pp(1000), pp(fine));
    let gap = (coarse.duration() - fine_plan.duration()).abs() / fine_plan.duration();
    let a = audit(&coarse, 8000);
    eprintln!(
        "{what}: T = {:.9} s (N = {fine}: {:.9}), gap {gap:.1e}, worst |τ|/τmax − 1 = {:.1e}, Newton–Euler {:.1e}",
        coarse.duration(),
        fine_plan.duration(),
        a.worst - 1.0,
        a.newton
    );
    assert!(gap < gap_tol, "{what}: {gap}");
    // With viscous friction ṡ² has an s^{3/2} term next to rest that the first
    // knots' cubic cannot carry: measured 3.8e-5 (paper1989) and 5.7e-5
    // (round-the-corner, at s = 6.7e-4) there; min-norm 1.9e-5 (tests/reference.rs).
    // Without: measured 1.2e-6 (round-the-corner, next to its singular switching
    // point), the tolerance of min-norm plans (tests/reference.rs).
    let tol = if friction { 1e-4 } else { 1e-5 };
    assert!(a.worst <= 1.0 + tol && a.newton < 1e-8 && a.gap < 1e-5, "{what}: {a:?}");
    if !friction {
        let ra = |n| make(&task, n, Solver::Reachability, LoadSharing::Optimal).duration();
        let (r1, r2) = (ra(fine / 2), ra(fine));
        let richardson = 2.0 * r2 - r1;
        eprintln!("{what}: reachability {r1:.9} / {r2:.9}, Richardson {richardson:.9}");
        assert!(r2 > fine_plan.duration(), "{what}: reachability {r2} below the phase plane");
        assert!(
            (richardson - fine_plan.duration()).abs() < richardson_tol * fine_plan.duration(),
            "{what}: {richardson}"
        );
    }
    let mn = make(&task, 1000, Solver::PhasePlane, LoadSharing::MinNorm).duration();
    assert!(coarse.duration() < mn, "{what}: {} vs min-norm {mn}", coarse.duration());
}

#[test]
fn optimal_sharing_in_the_phase_plane_converges_like_min_norm() {
    // The internal force projected out of the constraints (Fourier–Motzkin): O(h⁴).
    // Richardson leaves reachability's O(h²): measured 3.1e-6 (paper1989).
    for (task, friction) in [
        (paper1989(), false),
        (paper1989(), true),
        (script("straight-carry.rhai"), true),
        (script("round-the-corner.rhai"), false),
        (script("round-the-corner.rhai"), true),
    ] {
        converges_like_min_norm(task, friction, 8000, 1e-6, 1e-5);
    }
}

#[test]
fn several_internal_forces_converge_in_the_phase_plane() {
    // Six internal forces (rigid grasps) or three (three arms, point grasps) projected
    // out of the constraints (circuit rows). Measured gap 1e-8 without friction, up to
    // 3.2e-7 with; Richardson (from 2000 and 4000) within 1.6e-5.
    for (task, friction) in [
        (paper1989_6dof(), false),
        (paper1989_6dof(), true),
        (script("lift-and-turn.rhai"), false),
        (script("lift-and-turn.rhai"), true),
        (script("three-arms.rhai"), false),
        (script("three-arms.rhai"), true),
    ] {
        converges_like_min_norm(task, friction, 4000, 2e-6, 2e-5);
    }
}

#[test]
fn viscous_friction_needs_the_phase_plane() {
    let mut t = paper1989();
    t.friction = true;
    let e = plan(&t, &PlanOptions { algorithm: Solver::Reachability, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("viscous") && e.contains("phase-plane"), "{e}");
}

#[test]
fn every_script_converges_at_n_1000_with_either_sharing() {
    // The phase plane at N = 1000 against N = 4000, every script in scripts/, min-norm
    // and optimal sharing, with and without friction. Measured worst 3.2e-7
    // (lift-and-turn, friction, optimal); the target is 1e-4.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    let mut worst: f64 = 0.0;
    for path in names {
        let base = cotopp_script::load(&path).unwrap();
        for friction in [false, true] {
            let task = Task { friction, ..base.clone() };
            for sharing in [LoadSharing::MinNorm, LoadSharing::Optimal] {
                let t = |n| {
                    let p = make(&task, n, Solver::PhasePlane, sharing);
                    assert!(p.fallback.is_none(), "{}: {:?}", task.name, p.fallback);
                    p.duration()
                };
                let (coarse, fine) = (t(1000), t(4000));
                let gap = (coarse - fine).abs() / fine;
                worst = worst.max(gap);
                assert!(gap < 2e-6, "{} (friction {friction}, {sharing}): {coarse} vs {fine}", task.name);
            }
        }
    }
    eprintln!("every script, N = 1000 vs 4000: worst gap {worst:.1e}");
}

/// Script `name` with every arm's grasp force limited to `limit` N.
fn with_grasp_limits(name: &str, limit: f64) -> Task {
    let mut task = script(name);
    for arm in &mut task.arms {
        arm.grasp_force_limit = Some(limit);
    }
    task
}

/// Two UR5e holding rigid grasps with grasp-force limits, optimal sharing: six free
/// forces in 18 rows, beyond the projection, so each stage is one LP of microlp's.
/// Rows whose coefficients are rounding of zero (1e-17 N m per unit s̈ on a joint the
/// motion does not load, a speed row's 1e-36) made its simplex call the feasible LPs
/// infeasible ("cannot hold the object at rest, however the arms share its load"),
/// while min-norm sharing, one of the sharings it chooses from, planned.
#[test]
fn six_free_forces_in_general_lps_plan_where_min_norm_sharing_does() {
    let task = with_grasp_limits("two-ur5e.rhai", 60.0);
    let min_norm = make(&task, 1000, Solver::PhasePlane, LoadSharing::MinNorm);
    let optimal = make(&task, 1000, Solver::Reachability, LoadSharing::Optimal);
    check(&optimal, "two UR5e, grasp-force limits, optimal sharing (reachability)");
    // The speed limits bind, not the loads: optimal sharing gains nothing, and the
    // first-order solver is within its discretisation (≈ 5e-4 here) of the phase plane.
    let gap = (optimal.duration() - min_norm.duration()) / min_norm.duration();
    assert!((-1e-6..1e-3).contains(&gap), "optimal {} vs min-norm {}", optimal.duration(), min_norm.duration());
}

/// Three point grasps with grasp-force limits, optimal sharing, the reachability solver
/// on the projected rows (3 free forces, 18 rows → 75): near-duplicate rows (1e-13
/// apart in angle, 1e-11 in bound) that cross within the LP box were judged parallel,
/// and the planar LP called feasible stages infeasible ("ṡ falls to zero at s = 0").
/// Optimal sharing may choose min-norm's forces, so it plans, no slower than that.
#[test]
fn near_duplicate_projected_rows_keep_a_feasible_stage_feasible() {
    let task = with_grasp_limits("three-arms.rhai", 60.0);
    let min_norm = make(&task, 1000, Solver::Reachability, LoadSharing::MinNorm);
    let optimal = make(&task, 1000, Solver::Reachability, LoadSharing::Optimal);
    check(&optimal, "three arms, grasp-force limits, optimal sharing (reachability)");
    assert!(
        optimal.duration() < min_norm.duration(),
        "optimal {} vs min-norm {}",
        optimal.duration(),
        min_norm.duration()
    );
}

/// The same task in the phase plane: the nodes put at the projected rows' kinks come
/// in clusters (1e-6 apart beside steps of 5e-4), and the cubic stencils through them
/// amplified a projected row's roughness between its nodes a hundredfold, until
/// interpolated rows no node has bound s̈ from both sides at a thirtieth of the
/// maximum velocity curve: "ṡ falls to zero", and the stand-in planned (T 0.75 %,
/// 0.41 % and 0.12 % above the optimum at N = 100, 250 and 1000; before the planar
/// LP's fix above, an error). Projected rows' stencils are now chosen not to amplify
/// (`Constraints::rough`). T is checked against the reachability solver's Richardson
/// extrapolation (first order: 2·T(2N) − T(N)).
#[test]
fn clusters_of_kink_nodes_do_not_stall_the_phase_plane() {
    let task = with_grasp_limits("three-arms.rhai", 60.0);
    let t = |n| make(&task, n, Solver::Reachability, LoadSharing::Optimal).duration();
    let richardson = 2.0 * t(2000) - t(1000);
    for n in [100, 250] {
        let p = make(&task, n, Solver::PhasePlane, LoadSharing::Optimal);
        assert_eq!(p.fallback, None, "N = {n}");
        check(&p, &format!("three arms, grasp-force limits, optimal sharing (phase plane, N = {n})"));
        let gap = (p.duration() - richardson) / richardson;
        assert!(gap.abs() < 3e-4, "N = {n}: phase plane {} vs Richardson {richardson}", p.duration());
    }
}
