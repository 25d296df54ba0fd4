//! The reachability solver (TOPP-RA) on problems with known answers and against the
//! phase-plane solver: both converge to the same T, the gap closing as the grid is
//! refined; free variables (internal forces) projected out agree with the general LP.

mod common;
use common::*;
use cotopp::topp::{self, Constraints, ToppError, Trajectory, reachability};

fn ra_time(c: &Constraints, x0: f64, x1: f64) -> f64 {
    let p = reachability::solve(c, x0, x1).expect("reachability");
    Trajectory::from_profile(&p).expect("time").duration
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn point_mass_is_exact() {
    // |s̈| ≤ a with constant bounds: u is constant per stage in the exact solution too,
    // and the switch at L/2 is a node, so the discretisation makes no error.
    let (l, a) = (2.0, 3.0);
    let c = constraints(&|_| vec![[1.0, 0.0, 0.0, 0.0]], &[-a], &[a], 0.0, l, 100);
    let t = ra_time(&c, 0.0, 0.0);
    let exact = 2.0 * (l / a).sqrt();
    assert!(rel(t, exact) < 1e-9, "{t} vs {exact}");
    let p = reachability::solve(&c, 0.0, 0.0).unwrap();
    assert_eq!(p.switches.len(), 1, "{:?}", p.switches.iter().take(5).collect::<Vec<_>>());
    assert!((p.switches[0].s - l / 2.0).abs() < 1e-12, "{:?}", p.switches);
}

/// Varied problems: a pendulum, a velocity-limited dip, a zero-inertia point, a
/// tangent point, a smooth mix.
/// A named problem: coefficients as a function of s, lower and upper bounds.
type Case = (&'static str, Box<dyn Fn(f64) -> Coeffs>, Vec<f64>, Vec<f64>);

fn suite() -> Vec<Case> {
    vec![
        (
            "pendulum",
            Box::new(|s: f64| vec![[0.5 * 2.0, 0.0, 2.0 * 9.81 * 0.4 * (-1.2 + 2.0 * s).cos(), 0.0]]),
            vec![-12.0],
            vec![12.0],
        ),
        (
            "velocity dip",
            Box::new(|s: f64| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0 / (0.3 + 4.0 * (s - 0.5) * (s - 0.5)), 0.0, 0.0]]),
            vec![-1.0, -1.0],
            vec![1.0, 1.0],
        ),
        (
            "zero inertia",
            Box::new(|s: f64| vec![[s - 0.5, 1.0, 0.2, 0.0], [1.0, 0.3 * (3.0 * s).sin(), 0.0, 0.0]]),
            vec![-1.0, -1.5],
            vec![1.0, 1.5],
        ),
        (
            "tangent",
            Box::new(|s: f64| {
                let k = 1.0 + 3.0 * (-40.0 * (s - 0.55) * (s - 0.55)).exp();
                vec![[1.0, 0.2 * k, 0.1, 0.0], [-0.6, k, 0.0, 0.0]]
            }),
            vec![-1.0, -1.0],
            vec![1.0, 1.0],
        ),
        (
            "mix",
            Box::new(|s: f64| {
                vec![[1.0 + 0.5 * (2.0 * s).sin(), 0.4 * s.cos(), 0.3 * s, 0.0], [0.2 * s - 0.1, 1.0, 0.0, 0.0]]
            }),
            vec![-1.0, -0.8],
            vec![1.2, 0.8],
        ),
    ]
}

#[test]
fn agrees_with_the_phase_plane_and_the_gap_closes() {
    for (name, co, lo, hi) in suite() {
        let pp = cotopp_time(&constraints(&*co, &lo, &hi, 0.0, 1.0, 4000), 0.0, 0.0);
        let gaps: Vec<f64> = [250, 1000, 4000]
            .iter()
            .map(|&n| (ra_time(&constraints(&*co, &lo, &hi, 0.0, 1.0, n), 0.0, 0.0) - pp).abs() / pp)
            .collect();
        eprintln!(
            "{name}: phase plane T = {pp:.9}, reachability relative gaps at N = 250/1000/4000: {:.2e} {:.2e} {:.2e}",
            gaps[0], gaps[1], gaps[2]
        );
        assert!(gaps[2] < 2e-3, "{name}: {gaps:?}");
        // First order: 4× the grid, about ¼ of the gap (allow ½).
        assert!(gaps[2] < 0.5 * gaps[1] || gaps[2] < 1e-7, "{name}: {gaps:?}");
        assert!(gaps[1] < 0.5 * gaps[0] || gaps[1] < 1e-7, "{name}: {gaps:?}");
    }
}

#[test]
fn matches_the_independent_first_order_reachability() {
    // tests/common's own discrete reachability (bisection, no LP) on the same problems.
    for (name, co, lo, hi) in suite() {
        let n = 400;
        let ours = ra_time(&constraints(&*co, &lo, &hi, 0.0, 1.0, n), 0.0, 0.0);
        let theirs = reachability_time(&*co, &lo, &hi, 0.0, 1.0, 0.0, 0.0, 100_000);
        assert!(rel(ours, theirs) < 5e-3, "{name}: {ours} vs {theirs}");
    }
}

#[test]
fn the_stage_constraints_hold_at_both_ends() {
    // The interpolation discretisation: u_i is feasible at s_i with x_i and at s_{i+1}
    // with x_{i+1}, for every stage, to rounding.
    let (_, co, lo, hi) = suite().swap_remove(4);
    let c = constraints(&*co, &lo, &hi, 0.0, 1.0, 300);
    let p = reachability::solve(&c, 0.0, 0.0).unwrap();
    for w in p.knots.windows(2) {
        let u = w[0].u_right;
        assert_eq!(u, w[1].u_left);
        for kn in [&w[0], &w[1]] {
            for (k, [a, b, cc, _]) in co(kn.s).into_iter().enumerate() {
                let tau = a * u + b * kn.x + cc;
                assert!(tau <= hi[k] + 1e-7 && tau >= lo[k] - 1e-7, "s = {}: constraint {k} = {tau}", kn.s);
            }
        }
        let h = w[1].s - w[0].s;
        assert!((w[1].x - w[0].x - 2.0 * h * u).abs() < 1e-9 * (1.0 + w[1].x));
    }
}

/// Two constraints sharing one free variable λ: |u + λ| ≤ 1, |u − λ + 0.5·x| ≤ 1. The
/// best λ lets u reach almost 2 − 0.5x: the projection is |2u + 0.5x| ≤ 2 and the
/// rows' own bounds. Phase-plane refuses free variables; the general LP agrees.
#[test]
fn free_variables_are_projected_exactly() {
    let n = 200;
    let mut c = constraints(
        &|s: f64| vec![[1.0, 0.0, 0.0, 0.0], [1.0, 0.5 + 0.2 * s, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]],
        &[-1.0, -1.0, -1.0],
        &[1.0, 1.0, 4.0],
        0.0,
        1.0,
        n,
    );
    c.m = 1;
    c.e = (0..c.nodes()).flat_map(|_| [1.0, -1.0, 0.0]).collect();
    let planar = reachability::solve(&c, 0.0, 0.0).unwrap();
    let general = reachability::solve_with(&c, 0.0, 0.0, true).unwrap();
    let (tp, tg) =
        (Trajectory::from_profile(&planar).unwrap().duration, Trajectory::from_profile(&general).unwrap().duration);
    assert!(rel(tp, tg) < 1e-6, "projected {tp} vs general LP {tg}");
    // Without λ the rows bound u by 1 − …; with it the arms help each other: faster.
    let mut fixed = c.clone();
    fixed.m = 0;
    fixed.e.clear();
    assert!(tp < 0.99 * ra_time(&fixed, 0.0, 0.0), "{tp} vs {}", ra_time(&fixed, 0.0, 0.0));
    // The λ the solver reports meet every row at both ends of every stage.
    for (i, w) in planar.knots.windows(2).enumerate() {
        for (e, kn) in [(0, &w[0]), (1, &w[1])] {
            let lam = planar.internal()[2 * i + e];
            let s = kn.s;
            let rows = [w[0].u_right + lam, w[0].u_right + (0.5 + 0.2 * s) * kn.x - lam];
            assert!(rows.iter().all(|r| r.abs() <= 1.0 + 1e-7), "stage {i}: {rows:?}");
        }
    }
    assert!(matches!(topp::solve(&c, 0.0, 0.0, &Default::default()), Err(ToppError::BadInput(_))));
}

#[test]
fn bad_input_is_an_error() {
    let co = |_s: f64| vec![[1.0, 0.0, 0.5, 0.1]];
    let c = constraints(&co, &[-1.0], &[1.0], 0.0, 1.0, 50);
    let e = reachability::solve(&c, 0.0, 0.0).unwrap_err().to_string();
    assert!(e.contains("viscous") && e.contains("phase-plane"), "{e}");
    // Gravity beyond the limit: infeasible at rest, named.
    let c = constraints(
        &|s: f64| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, if s > 0.5 { 2.0 } else { 0.0 }, 0.0]],
        &[-1.0, -1.0],
        &[1.0, 1.0],
        0.0,
        1.0,
        50,
    );
    match reachability::solve(&c, 0.0, 0.0) {
        Err(ToppError::InfeasibleAtRest { s, constraint: 1, with: None }) => assert!(s > 0.5, "{s}"),
        other => panic!("{other:?}"),
    }
    // Too fast at the end.
    let c =
        constraints(&|_| vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]], &[-1.0, -1.0], &[1.0, 1.0], 0.0, 1.0, 50);
    assert!(matches!(reachability::solve(&c, 0.0, 4.0), Err(ToppError::BoundaryVelocity { .. })));
    let mut nan = constraints(&|_| vec![[1.0, 0.0, 0.0, 0.0]], &[-1.0], &[1.0], 0.0, 1.0, 50);
    nan.b[7] = f64::NAN;
    // Node 7 of a one-row problem: s = 7/50.
    assert!(
        matches!(reachability::solve(&nan, 0.0, 0.0), Err(ToppError::NonFinite { s, constraint: 0 }) if s == 7.0 / 50.0)
    );
}

#[test]
fn nothing_bounding_the_speed_is_an_error_not_the_solvers_box() {
    // No finite bound anywhere (a robot without any limit): both solvers refuse.
    let inf = f64::INFINITY;
    let c = constraints(&|_| vec![[1.0, 0.2, 0.5, 0.0]], &[-inf], &[inf], 0.0, 1.0, 50);
    assert!(matches!(reachability::solve(&c, 0.0, 0.0), Err(ToppError::Unbounded { s: 0.0 })));
    assert!(matches!(topp::solve(&c, 0.0, 0.0, &Default::default()), Err(ToppError::Unbounded { s: 0.0 })));
    // A speed limit that stops acting at s = 0.5 (the joint stops moving there) and
    // nothing bounding s̈: past 0.5 only the box would bound ṡ.
    let c =
        constraints(&|s: f64| vec![[0.0, if s < 0.5 { 1.0 } else { 0.0 }, 0.0, 0.0]], &[-1.0], &[1.0], 0.0, 1.0, 50);
    match reachability::solve(&c, 0.0, 0.0) {
        // From the interval into the unbounded stretch on (grid step 0.02).
        Err(ToppError::Unbounded { s }) => assert!((0.48 - 1e-12..1.0).contains(&s), "{s}"),
        other => panic!("{other:?}"),
    }
    // Acting all along, the same limit plans: ṡ = 1 from the first node on.
    let c = constraints(&|_| vec![[0.0, 1.0, 0.0, 0.0]], &[-1.0], &[1.0], 0.0, 1.0, 50);
    let p = reachability::solve(&c, 0.0, 0.0).unwrap();
    assert!(p.knots[1..50].iter().all(|k| (k.x - 1.0).abs() < 1e-9), "{:?}", &p.knots[..3]);
}

#[test]
fn torque_limits_of_any_size_plan_as_the_scaling_law_says() {
    // Without gravity, limits k times as large allow the same motion √k times as
    // fast (time scaled by 1/√k scales every torque and grasp force by k): T(k)·√k =
    // T(1), to rounding. The solver's box (ṡ² ≤ 10⁹) bounded the speed instead of the
    // limits from k ≈ 10⁸ on: T 2.4 times too long at 10⁸, 2.4·10⁴ times at 10¹⁶, and
    // with optimal sharing of rigid grasps 3.2 times at 10⁸, with no error; at 10⁻¹²
    // its absolute tolerances left T 1.3e-7 off. It now works in a unit of ṡ² of the
    // task's own speeds.
    use cotopp::plan::{LoadSharing, PlanOptions, plan};
    use cotopp::task::reference::{paper1989, paper1989_6dof};
    for (name, mut task) in [("three-joint", paper1989()), ("six-joint", paper1989_6dof())] {
        task.gravity = cotopp::math::Vec3::zeros();
        for load_sharing in [LoadSharing::MinNorm, LoadSharing::Optimal] {
            let opt = |torque_scale| PlanOptions {
                grid: 300,
                algorithm: cotopp::Solver::Reachability,
                load_sharing,
                torque_scale,
                ..Default::default()
            };
            let base = plan(&task, &opt(1.0)).unwrap().duration();
            for k in [1e-12, 1e8, 1e16] {
                let t = plan(&task, &opt(k)).unwrap_or_else(|e| panic!("{name} {load_sharing:?} k = {k}: {e}"));
                let ratio = t.duration() * k.sqrt() / base;
                assert!((ratio - 1.0).abs() < 1e-12, "{name} {load_sharing:?} k = {k}: T·√k / T(1) = {ratio}");
            }
        }
    }
}
