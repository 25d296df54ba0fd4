//! Wiggly splines with rigid grasps: six-joint arms on a random C² spline through
//! seven or eight waypoints (dozens of joint reversals) with a rotation spline. The
//! phase plane's plan broke a limit between its knots where the switching structure
//! is dense, and three rounds of halving the grid there (within a cap the coefficients'
//! own refinement had already passed at N = 50) left these on the reachability
//! stand-in, or refused them with friction. Each must now plan by the phase plane and
//! converge: T against the same task on a grid 80 (N = 50) or 4 (N = 1000) times finer.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use common::rng::Rng;
use cotopp::plan::{LoadSharing, PlanOptions, plan};

/// The two arms, object and grasps of scripts/lift-and-turn.rhai on `path`.
fn task(path: &str) -> cotopp::task::Task {
    let src = format!(
        r#"import "lib/paper" as paper;
let t = task("wiggly");
t.object = cylinder(4.0, 0.06, 0.15);
let r_o = paper::tool_rotation();
t.add_arm(#{{ robot: puma560(), base: [0.0, 0.0, 0.0], seed: deg([70, -9, -196, 52, 57, -152]), grasp: rigid_grasp(paper::GRASP_1, r_o) }});
t.add_arm(#{{ robot: puma560(), base: paper::BASE_2, seed: deg([-60, -19, -114, 66, -42, 70]), grasp: rigid_grasp(paper::GRASP_2, r_o) }});
{path}
t"#
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    cotopp_script::load_str(&src, "wiggly.rhai", Some(&dir)).unwrap()
}

const SEVEN_WAYPOINTS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2506, 0.2279, 0.2107], [0.2615, 0.2343, 0.2434], [0.2558, 0.2472, 0.2601], [0.2985, 0.2626, 0.2526], [0.3289, 0.2883, 0.2427], [0.3717, 0.3467, 0.2775]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(-8.29)) * rot_x(deg(4.60)), rot_z(deg(32.92)) * rot_x(deg(3.68))]));"#;

const EIGHT_WAYPOINTS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2104, 0.2223, 0.2452], [0.2478, 0.2510, 0.2576], [0.2850, 0.2908, 0.2476], [0.2591, 0.2749, 0.2473], [0.2986, 0.2792, 0.2255], [0.2886, 0.3150, 0.2281], [0.2731, 0.3631, 0.2293]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(-20.29)) * rot_x(deg(2.35))]));"#;

const SEVEN_ROTATION_KEYS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2428, 0.2289, 0.2335], [0.2230, 0.2845, 0.2417], [0.2514, 0.3106, 0.2254], [0.2558, 0.3025, 0.2552]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(29.09)) * rot_x(deg(5.73)), rot_z(deg(38.02)) * rot_x(deg(-9.42)), rot_z(deg(35.65)) * rot_x(deg(-5.55)), rot_z(deg(-20.94)) * rot_x(deg(1.95)), rot_z(deg(28.72)) * rot_x(deg(9.13)), rot_z(deg(-4.50)) * rot_x(deg(6.55))]));"#;

const EIGHT_WAYPOINTS_SIX_KEYS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2179, 0.2612, 0.2661], [0.2129, 0.3003, 0.2629], [0.1960, 0.3017, 0.2930], [0.1778, 0.3310, 0.2911], [0.1613, 0.3397, 0.2920], [0.1682, 0.3890, 0.3356], [0.1563, 0.4479, 0.3546]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(34.21)) * rot_x(deg(-8.78)), rot_z(deg(-7.09)) * rot_x(deg(6.49)), rot_z(deg(35.95)) * rot_x(deg(-2.83)), rot_z(deg(20.79)) * rot_x(deg(3.45)), rot_z(deg(-17.01)) * rot_x(deg(6.79))]));"#;

const FIVE_WAYPOINTS_FIVE_KEYS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2234, 0.2276, 0.2125], [0.2609, 0.2867, 0.2205], [0.3080, 0.2732, 0.2327], [0.3410, 0.2445, 0.2773]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(-25.15)) * rot_x(deg(5.88)), rot_z(deg(-13.74)) * rot_x(deg(-5.35)), rot_z(deg(-27.04)) * rot_x(deg(9.95)), rot_z(deg(21.71)) * rot_x(deg(7.50))]));"#;

const SIX_WAYPOINTS_FOUR_KEYS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2044, 0.2606, 0.2331], [0.2526, 0.2804, 0.2377], [0.2290, 0.2889, 0.2848], [0.2782, 0.2817, 0.3197], [0.2651, 0.3041, 0.3221]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(31.46)) * rot_x(deg(5.00)), rot_z(deg(-25.72)) * rot_x(deg(3.17)), rot_z(deg(-15.40)) * rot_x(deg(-0.77))]));"#;

const EIGHT_WAYPOINTS_SEVEN_KEYS: &str = r#"let p = spline([[0.2200, 0.2200, 0.2200], [0.2034, 0.2110, 0.2573], [0.2117, 0.2602, 0.2699], [0.2239, 0.3183, 0.3123], [0.2694, 0.3172, 0.3373], [0.2778, 0.3126, 0.3611], [0.2535, 0.3199, 0.3725], [0.2954, 0.3567, 0.4113]]);
t.path = compose([p]).with_rotation(rotation_spline([identity(), rot_z(deg(-0.17)) * rot_x(deg(6.93)), rot_z(deg(34.96)) * rot_x(deg(1.11)), rot_z(deg(17.69)) * rot_x(deg(-7.65)), rot_z(deg(-26.08)) * rot_x(deg(9.60)), rot_z(deg(-10.09)) * rot_x(deg(-5.73)), rot_z(deg(32.77)) * rot_x(deg(5.00))]));"#;

fn converges(path: &str, grid: usize, finer: usize, load_sharing: LoadSharing, friction: bool, tol: f64) {
    let mut t = task(path);
    t.friction = friction;
    let run = |n| plan(&t, &PlanOptions { grid: n, load_sharing, ..Default::default() });
    let what = format!("N = {grid}, {load_sharing}, friction {friction}");
    let p = run(grid).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(p.fallback, None, "{what}: the stand-in planned it");
    let reference = run(finer).unwrap_or_else(|e| panic!("{what}, N = {finer}: {e}")).duration();
    let gap = (p.duration() / reference - 1.0).abs();
    eprintln!("{what}: T = {:.9} s, N = {finer}: {reference:.9} s, gap {gap:.1e}", p.duration());
    assert!(gap < tol, "{what}: T = {} against {reference} at N = {finer}", p.duration());
}

#[test]
fn wiggly_splines_plan_by_the_phase_plane_on_a_coarse_grid() {
    for path in [SEVEN_WAYPOINTS, EIGHT_WAYPOINTS] {
        for ls in [LoadSharing::MinNorm, LoadSharing::Optimal] {
            converges(path, 50, 4000, ls, false, 1e-4);
        }
    }
}

/// The first reversal's bracket came 1.6 mm into the path, before the first inner
/// node: a smooth segment of two nodes, interpolated linearly, was taken for a bracket
/// and never refined, and the audit refused the torque 0.4 mm in.
#[test]
fn a_wiggly_spline_with_friction_plans_on_a_coarse_grid() {
    converges(SEVEN_WAYPOINTS, 50, 4000, LoadSharing::MinNorm, true, 1e-4);
}

/// With optimal sharing the coarse grid hid a switching point between its nodes ("no
/// switching point found" for s in [0.028, 0.205]): the stretch searched is halved and
/// planned again.
#[test]
fn a_wiggly_spline_with_friction_and_optimal_sharing_plans_on_a_coarse_grid() {
    converges(SEVEN_WAYPOINTS, 50, 4000, LoadSharing::Optimal, true, 1e-4);
}

#[test]
fn a_wiggly_spline_with_friction_and_optimal_sharing_plans_at_n_1000() {
    converges(SEVEN_WAYPOINTS, 1000, 4000, LoadSharing::Optimal, true, 1e-6);
}

/// At N = 2000 the check's halvings piled nodes 10⁻¹⁰ apart at s = 0.053352 where
/// the timing law's quintic over a 1.6 ns segment rounded s̈ 0.2–0.4 % above the
/// profile's (an excess of 1.0003–1.0007 at the node through all eight rounds); such
/// a segment's s̈ is now linear in t (topp/trajectory.rs).
#[test]
fn a_wiggly_spline_with_friction_and_optimal_sharing_plans_at_n_2000() {
    converges(SEVEN_WAYPOINTS, 2000, 4000, LoadSharing::Optimal, true, 1e-6);
}

/// Seven rotation keys: just before a joint reversal the plan brakes hard for 0.3 ms
/// (s̈ ≈ −26 against −0.6 around), between two of the audit's 1024 samples, which
/// took q̇'s fall for a jump and refused the plan; the audit now looks between them.
#[test]
fn a_brake_between_the_audits_samples_is_no_jump() {
    converges(SEVEN_ROTATION_KEYS, 1000, 4000, LoadSharing::MinNorm, true, 1e-6);
}

/// Two zero-inertia points 3.4 mm apart (s = 0.1327 and 0.1362): the backward curve
/// from the second meets the first one's forward curve inside the step next to it,
/// where the field is too stiff to integrate to the next node; that step was taken for
/// the MVC, every candidate after it failed alike ("no switching point" at N = 500 to
/// 2 000, then the stand-in, 84 s at N = 1 000). A curve that cannot finish a step now
/// looks inside it for the profile it runs against.
#[test]
fn a_backward_curve_meets_the_profile_inside_a_stiff_step() {
    converges(EIGHT_WAYPOINTS_SIX_KEYS, 1000, 4000, LoadSharing::Optimal, false, 1e-6);
}

/// The same with friction, beside a joint reversal ("no switching point found for s in
/// [0.147547, 0.171897]" at every N).
#[test]
fn a_backward_curve_meets_the_profile_inside_a_stiff_step_with_friction() {
    converges(FIVE_WAYPOINTS_FIVE_KEYS, 1000, 4000, LoadSharing::MinNorm, true, 1e-6);
}

/// At N = 50 the audit's first-principles torque of arm 1 joint 1 at s = 0.1968 was
/// 97.643 N m, over its 97.6 N m limit, where the plan's interpolated one kept it, and
/// the plan was refused ("no switching point" before the stiff-step crossing). The
/// grid is now halved around where the audit fails, and the plan made again.
#[test]
fn a_plan_the_audit_refuses_on_a_coarse_grid_is_planned_again_finer_there() {
    converges(SIX_WAYPOINTS_FOUR_KEYS, 50, 1000, LoadSharing::Optimal, true, 1e-4);
}

/// At N = 50 three rounds of halving where no switching point was found took the grid
/// from 305 to 844 nodes, past the check's room (twice the first plan's), so its first
/// excess between knots (1.0068 of arm 2 joint 1's limit) refused the plan; the check
/// now has its own rounds and room, counted from the first plan it sees.
#[test]
fn the_searchs_rounds_leave_the_check_its_own() {
    converges(EIGHT_WAYPOINTS_SEVEN_KEYS, 50, 1000, LoadSharing::MinNorm, true, 1e-4);
}

/// A random wiggly task: five to eight waypoints, each a random step from the last
/// (−3 to +5 cm in x and z, −3 to +6 cm in y), and two to seven rotation keys (about
/// z by −30° to 40°, then x by ±10°).
fn random_path(rng: &mut Rng) -> String {
    let n = 5 + (rng.next() * 4.0) as usize;
    let mut p = [0.22, 0.22, 0.22];
    let mut pts = vec![format!("[{:.4}, {:.4}, {:.4}]", p[0], p[1], p[2])];
    for _ in 1..n {
        p = [p[0] + rng.range(-0.03, 0.05), p[1] + rng.range(-0.03, 0.06), p[2] + rng.range(-0.03, 0.05)];
        pts.push(format!("[{:.4}, {:.4}, {:.4}]", p[0], p[1], p[2]));
    }
    let m = 2 + (rng.next() * 6.0) as usize;
    let mut keys = vec!["identity()".to_string()];
    for _ in 1..m {
        keys.push(format!("rot_z(deg({:.2})) * rot_x(deg({:.2}))", rng.range(-30.0, 40.0), rng.range(-10.0, 10.0)));
    }
    format!(
        "let p = spline([{}]);\nt.path = compose([p]).with_rotation(rotation_spline([{}]));",
        pts.join(", "),
        keys.join(", ")
    )
}

/// The campaign: random wiggly paths at N = 50 and 1000, both sharings, friction off
/// and on. Each plans by the phase plane (never the stand-in), converged (N = 50 within
/// 10⁻⁴ of N = 1000), or is refused naming where. `cargo test --release --test wiggly
/// -- --nocapture` prints the counts.
#[test]
fn random_wiggly_paths_plan_by_the_phase_plane_or_are_refused_clearly() {
    const PATHS: usize = 12;
    let mut rng = Rng(0x3157_1A6E);
    let (mut planned, mut refused, mut out_of_reach) = (0, 0, 0);
    for k in 0..PATHS {
        let path = random_path(&mut rng);
        let Ok(t) = std::panic::catch_unwind(|| task(&path)) else { panic!("path {k}: {path}") };
        for ls in [LoadSharing::MinNorm, LoadSharing::Optimal] {
            for friction in [false, true] {
                let mut t = t.clone();
                t.friction = friction;
                let mut ts = Vec::new();
                for grid in [50, 1000] {
                    match plan(&t, &PlanOptions { grid, load_sharing: ls, ..Default::default() }) {
                        Ok(p) => {
                            assert_eq!(p.fallback, None, "path {k}, N = {grid}, {ls}, friction {friction}: {path}");
                            planned += 1;
                            ts.push(p.duration());
                        }
                        Err(e) => {
                            let msg = e.to_string();
                            assert!(msg.contains("s = ") || msg.contains("s in ["), "path {k}: {msg}");
                            if msg.contains("inverse-kinematics") {
                                out_of_reach += 1;
                            } else {
                                refused += 1;
                                eprintln!("path {k}, N = {grid}, {ls}, friction {friction}: {msg}");
                            }
                        }
                    }
                }
                if let [coarse, fine] = ts[..] {
                    assert!(
                        (coarse / fine - 1.0).abs() < 1e-4,
                        "path {k}, {ls}, friction {friction}: {coarse} against {fine}"
                    );
                }
            }
        }
    }
    eprintln!("{} plans: {planned} by the phase plane, {out_of_reach} out of reach, {refused} refused", PATHS * 8);
}
