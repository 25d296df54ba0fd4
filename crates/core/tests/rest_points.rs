//! Points inside a path where its velocity per unit s vanishes and it does not turn
//! back (a turn back is a fold: phase_plane.rs). Where two legs, each eased from rest
//! to rest, meet at a corner, the object must stop there: the plan is the legs'
//! plans joined, checked against each leg planned alone as a straight line in s.
//! Where the path goes straight on (s eased in the middle, or two legs in line), the
//! object need not stop but ṡ would have to be unbounded: refused by name.

mod common;

use common::audit::audit;
use cotopp::math::{Vec3, rot_z};
use cotopp::plan::{LoadSharing, PlanError, PlanOptions, plan};
use cotopp::task::path::{FnPath, PaperPath, PathPoint};
use cotopp::task::reference::paper1989;
use cotopp::task::{ObjectPath, Task, TaskError};
use cotopp::topp::Solver;
use std::f64::consts::PI;
use std::sync::Arc;

/// A waypoint of the object: its centre and its turn about z.
type Waypoint = (Vec3, f64);

/// The reference task on a path through the waypoints `a`, `m`, `b`: the first leg
/// for s < `c`, the second after, each eased by smoothstep from rest to rest (so the
/// path's velocity vanishes at `c`, where its second derivative jumps).
fn legs(a: Waypoint, m: Waypoint, b: Waypoint, c: f64) -> Task {
    let mut task = paper1989();
    task.name = format!("legs meeting at s = {c}");
    task.path = Arc::new(FnPath(move |s: f64| {
        let (from, to, s0, len) = if s < c { (a, m, 0.0, c) } else { (m, b, c, 1.0 - c) };
        let u = (s - s0) / len;
        let (w, dw, ddw) = (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / len, (6.0 - 12.0 * u) / (len * len));
        line(from, to, (w, dw, ddw))
    }));
    task
}

/// The point `w` of the way from `from` to `to` (with w′, w″ per unit s).
fn line(from: Waypoint, to: Waypoint, (w, dw, ddw): (f64, f64, f64)) -> PathPoint {
    let (dp, dt) = (to.0 - from.0, to.1 - from.1);
    PathPoint {
        pos: from.0 + dp * w,
        dpos: dp * dw,
        ddpos: dp * ddw,
        rot: rot_z(from.1 + dt * w),
        omega: Vec3::new(0.0, 0.0, dt * dw),
        domega: Vec3::new(0.0, 0.0, dt * ddw),
    }
}

/// One leg alone, the straight line in s from rest to rest: the independent answer.
fn leg(from: Waypoint, to: Waypoint) -> Task {
    let mut task = paper1989();
    task.path = Arc::new(FnPath(move |s: f64| line(from, to, (s, 1.0, 0.0))));
    task
}

/// The paper's path run by σ(s) (`sigma` gives σ, σ′, σ″): the same geometric path.
fn paper_path_run_by(sigma: impl Fn(f64) -> (f64, f64, f64) + Send + Sync + 'static) -> Arc<dyn ObjectPath> {
    Arc::new(FnPath(move |s: f64| {
        let (w, dw, ddw) = sigma(s);
        let p = PaperPath.point(w);
        PathPoint {
            pos: p.pos,
            dpos: p.dpos * dw,
            ddpos: p.ddpos * dw * dw + p.dpos * ddw,
            rot: p.rot,
            omega: p.omega * dw,
            domega: p.domega * dw * dw + p.omega * ddw,
        }
    }))
}

fn planned(task: &Task, opt: &PlanOptions) -> f64 {
    let p = plan(task, opt).unwrap_or_else(|e| panic!("{}: {e}", task.name));
    assert!(p.fallback.is_none(), "{}: {:?}", task.name, p.fallback);
    p.duration()
}

/// Two legs along the reference path's chords, eased to rest where they meet (at a
/// node of N = 1000, s = ½, and between two, s = 0.5003), turning with the path: the
/// plan equals the two legs planned alone to 1e-7, with friction and with optimal
/// sharing too, and passes the audit. (Such paths were refused: "the path jumps at
/// s = 0.5 … by 5.55e-17 m", one ulp of the position, or "a corner … its derivative
/// jumps from 7.9e-12 to 5.7e-11", the curvature break's own step; then the IK
/// prediction across its bracket ran the joints off to 10⁵ rad.)
#[test]
fn legs_eased_to_rest_at_a_corner_plan_as_the_legs_alone() {
    let p = |s: f64| PaperPath.point(s).pos;
    let (a, m, b) = ((p(0.0), 0.0), (p(0.5), PI / 12.0), (p(1.0), PI / 6.0));
    for (friction, load_sharing) in
        [(false, LoadSharing::MinNorm), (true, LoadSharing::MinNorm), (false, LoadSharing::Optimal)]
    {
        let opt = PlanOptions { load_sharing, ..Default::default() };
        let with = |mut t: Task| {
            t.friction = friction;
            t
        };
        let alone = planned(&with(leg(a, m)), &opt) + planned(&with(leg(m, b)), &opt);
        for c in [0.5, 0.5003] {
            let task = with(legs(a, m, b, c));
            let t = planned(&task, &opt);
            eprintln!("{} (friction {friction}, {load_sharing:?}): T = {t:.10} s, legs alone {alone:.10} s", task.name);
            assert!(((t - alone) / alone).abs() < 1e-7, "{}: {t} vs the legs' {alone}", task.name);
            let au = audit(&plan(&task, &opt).unwrap(), 2000);
            assert!(au.worst < 1.0 + 1e-4 && au.newton < 1e-6, "{}: re-evaluated {au:?}", task.name);
            // Coarse grids too (N = 4 to 12 were refused as a singular configuration:
            // the joint check halved the intervals beside the corner's bracket, whose
            // nodes are at rest by the snap, off by the bracket's width times q″).
            for grid in [4, 10] {
                let coarse = planned(&task, &PlanOptions { grid, ..opt.clone() });
                assert!(((coarse - alone) / alone).abs() < 1e-5, "{} (N = {grid}): {coarse} vs {alone}", task.name);
            }
        }
    }
}

/// The reference path run by σ(s) = s* + 4(s − s*)³ (σ′ = σ″ = 0 at s*, on a node of
/// N = 1000 and between two), and two legs eased to rest that meet in line: the
/// object need not stop there, yet ṡ would have to be unbounded. Refused by name,
/// by either solver. (A fold's split stopped the object there: T = 0.3773 s, 40 %
/// above the 0.2693 s of the same geometric path, with exit status 0.)
#[test]
fn a_parameter_at_rest_where_the_path_goes_straight_on_is_refused_by_name() {
    let eased = |at: f64| {
        let mut task = paper1989();
        task.path = paper_path_run_by(move |s| {
            let d = s - at;
            (at + 4.0 * d * d * d, 12.0 * d * d, 24.0 * d)
        });
        (task, at)
    };
    let p = |s: f64| PaperPath.point(s).pos;
    let in_line = (legs((p(0.0), 0.0), ((p(0.0) + p(1.0)) * 0.5, PI / 12.0), (p(1.0), PI / 6.0), 0.5003), 0.5003);
    for (task, at) in [eased(0.5), eased(0.50037), in_line] {
        for algorithm in [Solver::PhasePlane, Solver::Reachability] {
            match plan(&task, &PlanOptions { algorithm, ..Default::default() }) {
                Err(PlanError::Task(e @ TaskError::ParameterAtRest { s })) => {
                    assert!((s - at).abs() < 1e-6, "{}: at s = {s}, not {at}", task.name);
                    assert!(e.to_string().contains("parameterise the path by s itself"), "{e}");
                }
                Err(e) => panic!("{} ({algorithm:?}): {e}", task.name),
                Ok(p) => panic!("{} ({algorithm:?}): planned, T = {}", task.name, p.duration()),
            }
        }
    }
}

/// Rigid grasps, friction and optimal sharing on one leg eased to rest at its end
/// (smoothstep): there the joints are at rest whatever ṡ is (it ends at ṡ = 6.5),
/// their friction static. The final instant was written with q̇ of 1e-19 rad/s (the
/// quintic evaluated at its end), taken for moving, and the final audit refused the
/// plan at N = 1000 and 2000 ("arm 1 joint 1 needs 124.8 N m … beyond its limit of
/// 97.6"). Now the end of an interval is its node's values: T equals the same leg
/// run linearly in s, whose end is an ordinary rest, to 1e-7.
#[test]
fn a_leg_eased_to_its_end_with_friction_and_rigid_grasps_passes_its_audit() {
    use cotopp::task::reference::paper1989_6dof;
    let p = |s: f64| PaperPath.point(s).pos;
    let (m, b) = ((p(0.5), PI / 12.0), (p(1.0), PI / 6.0));
    let leg_as = |eased: bool| {
        let mut task = paper1989_6dof();
        task.friction = true;
        task.path = Arc::new(FnPath(move |s: f64| {
            let w = if eased { (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s) } else { (s, 1.0, 0.0) };
            line(m, b, w)
        }));
        task
    };
    for grid in [1000, 2000] {
        let opt = PlanOptions { grid, load_sharing: LoadSharing::Optimal, ..Default::default() };
        let (t, want) = (planned(&leg_as(true), &opt), planned(&leg_as(false), &opt));
        assert!(((t - want) / want).abs() < 1e-7, "N = {grid}: eased {t}, linear {want}");
    }
}

/// A limit on the object's acceleration where the path stops (legs eased to rest at
/// a corner, and at the ends): its rows live in the plane of the path's tangent and
/// normal, and there the tangent is the limit of P′/|P′| on each side, not a fixed
/// axis (which made the rows jump at the node: the phase plane stalled, "ṡ falls to
/// zero at s = 0.500300", and the stand-in planned 0.03 % slow, an error with
/// friction; at a fold likewise). T equals the legs planned alone as straight lines
/// in s, and up and down a line 4·√(L/a), to 1e-7.
#[test]
fn an_object_acceleration_limit_holds_where_the_path_stops() {
    use cotopp::task::ObjectLimits;
    let p = |s: f64| PaperPath.point(s).pos;
    let (a, m, b) = ((p(0.0), 0.0), (p(0.5), PI / 12.0), (p(1.0), PI / 6.0));
    let limited = |mut t: Task| {
        t.object_limits = ObjectLimits { acceleration: Some(2.0), ..Default::default() };
        t
    };
    let opt = PlanOptions::default();
    let alone = planned(&limited(leg(a, m)), &opt) + planned(&limited(leg(m, b)), &opt);
    for c in [0.5, 0.5003] {
        let task = limited(legs(a, m, b, c));
        let t = planned(&task, &opt);
        assert!(((t - alone) / alone).abs() < 1e-7, "{}: {t} vs the legs' {alone}", task.name);
        let au = audit(&plan(&task, &opt).unwrap(), 2000);
        assert!(au.object < 1.0 + 1e-4 && au.worst < 1.0 + 1e-4, "{}: re-evaluated {au:?}", task.name);
    }
    // Straight up 0.1 m and back down (a fold at s = ½), the acceleration limit the
    // only one that binds: bang-bang along a line, T = 4·√(L/a) exactly.
    let mut fold = limited(paper1989());
    fold.object_limits.acceleration = Some(1.5);
    fold.path = Arc::new(FnPath(|s: f64| PathPoint {
        pos: Vec3::new(0.3, 0.4, 0.22 + 0.4 * s * (1.0 - s)),
        dpos: Vec3::new(0.0, 0.0, 0.4 * (1.0 - 2.0 * s)),
        ddpos: Vec3::new(0.0, 0.0, -0.8),
        rot: rot_z(0.0),
        omega: Vec3::zeros(),
        domega: Vec3::zeros(),
    }));
    let (t, exact) = (planned(&fold, &opt), 4.0 * (0.1f64 / 1.5).sqrt());
    assert!(((t - exact) / exact).abs() < 1e-7, "up and down: {t} vs 4√(L/a) = {exact}");
}

/// A boundary speed at an end where the path stops (a leg eased to rest there):
/// the object is at rest whatever ṡ is, so ṡ = 2 at the start or 3 at the end is the
/// same state as ṡ = 0, and the plan is the same (the phase plane stalled on it, "ṡ
/// falls to zero at s = 0", the stand-in 0.26 % slow; with friction an error, "the
/// timing law overflows … s̈ = inf"). T equals the leg run linearly in s, rest to
/// rest, to 1e-7, with friction too.
#[test]
fn a_boundary_speed_where_the_path_stops_is_rest() {
    let p = |s: f64| PaperPath.point(s).pos;
    let (a, m) = ((p(0.0), 0.0), (p(0.5), PI / 12.0));
    for friction in [false, true] {
        let mut linear = leg(a, m);
        linear.friction = friction;
        let want = planned(&linear, &PlanOptions::default());
        for (sd_start, sd_end) in [(2.0, 0.0), (0.0, 3.0), (2.0, 2.0)] {
            let mut eased = linear.clone();
            eased.path = Arc::new(FnPath(move |s: f64| {
                line(a, m, (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s))
            }));
            (eased.sd_start, eased.sd_end) = (sd_start, sd_end);
            let t = planned(&eased, &PlanOptions::default());
            assert!(((t - want) / want).abs() < 1e-7, "ṡ = {sd_start}, {sd_end} (friction {friction}): {t} vs {want}");
        }
    }
}

/// The reference path run by σ(s) = ½ + 4(s − ½)³ + 10⁻⁴·s: its parameter nearly
/// comes to rest at s = ½ (σ′ = 10⁻⁴ there), and no grid the check's rounds reach
/// resolves it: the phase plane's profile breaks a limit there by 2 %, and the
/// stand-in, valid (audited) but 38 % slower, is what is planned. Its note says how
/// much slower than the refused profile, so a user is not left to think it optimal.
/// (Open in issue 14: such a path wants planning by path length.)
#[test]
fn a_path_nearly_at_rest_is_planned_slowly_and_says_how_slowly() {
    let mut task = paper1989();
    task.path = paper_path_run_by(|s| {
        let d = s - 0.5;
        (0.5 + 4.0 * d * d * d + 1e-4 * s, 12.0 * d * d + 1e-4, 24.0 * d)
    });
    let p = plan(&task, &PlanOptions::default()).unwrap();
    let note = p.fallback.as_deref().unwrap_or_default();
    let said: f64 = note
        .split("whose plan takes ")
        .nth(1)
        .and_then(|rest| rest.split(" % longer").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("T = {}: {note:?}", p.duration()));
    assert!(said > 30.0, "{note}");
    let au = audit(&p, 1000);
    assert!(au.worst < 1.0 + 1e-4, "re-evaluated {au:?}");
}
