//! Random-path campaign: 1000 random smooth paths (seeded, reproducible) for the
//! reference task's two arms. Each either plans — and then its torques re-evaluated
//! from the output stay within the limits and both solvers agree on T — or fails with
//! an error that names where. Never a panic, never NaN.
//! `cargo test --release --test campaign -- --nocapture` prints the counts.

mod common;

use common::audit::audit;
use common::paths::random_path;
use common::rng::Rng;
use cotopp::plan::{Plan, PlanOptions, plan};
use cotopp::task::path::FnPath;
use cotopp::task::reference::paper1989;
use cotopp::topp::Solver;
use std::sync::Arc;

const PATHS: usize = 1000;
const GRID: usize = 1000;
/// Phase plane at N = 1000: limits met at knots, O(h⁴) between; the first interval
/// from rest is the worst (see the printed figures).
const PP_TOL: f64 = 1e-3;
/// Reachability at N = 1000: constraints met at stage ends, O(h²) inside.
const RA_TOL: f64 = 5e-3;

fn finite(p: &Plan) -> bool {
    p.duration().is_finite()
        && (0..=50).all(|k| {
            let mut out = vec![0.0; p.layout().len()];
            p.write_outputs(p.duration() * k as f64 / 50.0, &mut out);
            out.iter().all(|v| v.is_finite())
        })
}

#[derive(Default, Debug)]
struct Counts {
    planned: usize,
    failed: usize,
    disagreed: usize,
    worst_pp: f64,
    worst_ra: f64,
    worst_gap: f64,
    worst_newton: f64,
    /// Phase-plane requests the reachability solver stood in for.
    fallbacks: usize,
    /// Paths whose re-evaluated torques exceed the tolerance: (path, phase plane, reachability).
    over: Vec<(usize, f64, f64)>,
}

#[test]
fn random_paths_plan_honestly_or_fail_clearly() {
    let mut rng = Rng(0x5EED_C0707);
    let mut n = Counts::default();
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for k in 0..PATHS {
        let mut task = paper1989();
        task.name = format!("random-{k}");
        task.path = Arc::new(FnPath(random_path(&mut rng)));
        let run = |algorithm| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                plan(&task, &PlanOptions { grid: GRID, algorithm, ..Default::default() })
            }))
            .unwrap_or_else(|_| panic!("path {k}: the planner panicked ({algorithm})"))
        };
        match (run(Solver::PhasePlane), run(Solver::Reachability)) {
            (Ok(pp), Ok(ra)) => {
                n.planned += 1;
                n.fallbacks += usize::from(pp.fallback.is_some());
                if let Some(f) = &pp.fallback {
                    eprintln!("path {k}: {f}");
                }
                assert!(finite(&pp) && finite(&ra), "path {k}: NaN in the output");
                let (a, b) = (audit(&pp, 300), audit(&ra, 300));
                if a.worst > 1.0 + PP_TOL || b.worst > 1.0 + RA_TOL {
                    n.over.push((k, a.worst, b.worst));
                }
                assert!(
                    a.newton < 1e-6 && b.newton < 1e-6,
                    "path {k}: Newton–Euler residual {} {}",
                    a.newton,
                    b.newton
                );
                n.worst_newton = n.worst_newton.max(a.newton).max(b.newton);
                let gap = (ra.duration() - pp.duration()) / pp.duration();
                // Reachability is first order and conservative: a little slower, never faster.
                assert!(
                    gap > -1e-6 && gap < 0.03,
                    "path {k}: T phase plane {} vs reachability {}",
                    pp.duration(),
                    ra.duration()
                );
                n.worst_pp = n.worst_pp.max(a.worst - 1.0);
                n.worst_ra = n.worst_ra.max(b.worst - 1.0);
                n.worst_gap = n.worst_gap.max(gap);
            }
            (Err(e1), Err(e2)) => {
                n.failed += 1;
                for e in [e1.to_string(), e2.to_string()] {
                    assert!(e.contains("s = ") || e.contains("at s"), "path {k}: error without s: {e}");
                }
                // Group by what went wrong: the message after "arm i at s = …: ", up to its first number.
                let msg = e1.to_string();
                let what = msg.split_once(": ").map_or(msg.as_str(), |(_, w)| w);
                let key: String = what.chars().take_while(|c| !c.is_ascii_digit()).collect();
                *reasons.entry(key.trim().to_string()).or_default() += 1;
            }
            (Ok(p), Err(e)) | (Err(e), Ok(p)) => {
                // One solver found a plan, the other not: only near the edge of
                // feasibility (a stall the coarser discretisation cannot pass).
                n.disagreed += 1;
                eprintln!("path {k}: solvers disagree: T = {} vs error {e}", p.duration());
            }
        }
    }
    eprintln!(
        "{PATHS} random paths: {} planned ({} of them by the reachability solver standing in for the phase plane), {} failed with a clear error, {} disagreed",
        n.planned, n.fallbacks, n.failed, n.disagreed
    );
    eprintln!(
        "worst re-evaluated |τ|/τmax − 1: phase plane {:.2e}, reachability {:.2e}; worst T gap {:.2e}; worst Newton–Euler residual {:.1e} N",
        n.worst_pp, n.worst_ra, n.worst_gap, n.worst_newton
    );
    for (r, c) in &reasons {
        eprintln!("  {c:4} × {r}");
    }
    eprintln!("over the torque tolerance: {:?}", n.over);
    assert!(n.over.is_empty(), "plans that break the limits: {:?}", n.over);
    assert!(n.planned > PATHS / 4, "too few paths plan: {n:?}");
    // 40 of 745 needed the stand-in before stiff steps, MVC kinks and singular
    // switching points were handled (tests/phase_plane.rs has one of each); none now.
    assert!(n.fallbacks == 0, "the reachability solver stood in {} times: {n:?}", n.fallbacks);
    assert!(n.disagreed <= PATHS / 100, "{n:?}");
}

/// Random paths for the six-joint arms with rigid grasps and optimal sharing: the six
/// internal forces projected out (circuit rows). Each plans — re-evaluated torques
/// within the limits, Newton–Euler met, the phase plane not slower than reachability
/// on the same projection — or fails naming where.
#[test]
fn random_rigid_paths_share_optimally_and_honestly() {
    use cotopp::plan::LoadSharing;
    const RIGID_PATHS: usize = 40;
    let mut rng = Rng(0x0005_161D_5EED);
    let (mut planned, mut failed, mut worst, mut worst_gap) = (0, 0, 0.0f64, 0.0f64);
    for k in 0..RIGID_PATHS {
        let mut task = cotopp::task::reference::paper1989_6dof();
        task.name = format!("rigid-{k}");
        task.path = Arc::new(FnPath(random_path(&mut rng)));
        task.friction = k % 2 == 1;
        let run = |algorithm| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                plan(
                    &task,
                    &PlanOptions { grid: GRID, algorithm, load_sharing: LoadSharing::Optimal, ..Default::default() },
                )
            }))
            .unwrap_or_else(|_| panic!("rigid path {k}: the planner panicked ({algorithm})"))
        };
        match run(Solver::PhasePlane) {
            Ok(pp) => {
                planned += 1;
                assert!(pp.fallback.is_none() && finite(&pp), "rigid path {k}: {:?}", pp.fallback);
                let a = audit(&pp, 2000);
                // The same tolerance as above: between knots the timing law leaves the
                // field by up to 3.3e-5 here (path 8, mid-path, measured against the
                // exact projection at that s, which the interpolated rows match to 1e-10).
                // Newton–Euler: 4.3e-6 N on path 37 (with friction; min-norm sharing on it: 2.1e-6).
                assert!(a.worst <= 1.0 + PP_TOL && a.newton < 1e-5, "rigid path {k}: {a:?}");
                worst = worst.max(a.worst - 1.0);
                if !task.friction {
                    let ra = run(Solver::Reachability).unwrap_or_else(|e| panic!("rigid path {k}: reachability: {e}"));
                    let gap = (ra.duration() - pp.duration()) / pp.duration();
                    assert!(
                        gap > -1e-6 && gap < 0.03,
                        "rigid path {k}: T {} vs reachability {}",
                        pp.duration(),
                        ra.duration()
                    );
                    worst_gap = worst_gap.max(gap);
                }
            }
            Err(e) => {
                failed += 1;
                let e = e.to_string();
                assert!(e.contains("s = ") || e.contains("at s"), "rigid path {k}: error without s: {e}");
            }
        }
    }
    eprintln!(
        "{RIGID_PATHS} random rigid-grasp paths, optimal sharing: {planned} planned, {failed} failed clearly; worst |τ|/τmax − 1 = {worst:.1e}, worst reachability gap {worst_gap:.1e}"
    );
    assert!(planned >= RIGID_PATHS / 4, "{planned} planned");
}
