//! Limits on the object's motion: its speed and acceleration along a straight line
//! give the closed-form trapezoid and triangle, on curved paths the acceleration's
//! polygon keeps the true |p̈| within the limit and binds within its 0.48 %, and the
//! angular speed binds on a turning path; bad limits are refused.

#[path = "../../core/tests/common/mod.rs"]
mod common;

use cotopp::plan::{PlanOptions, plan};
use cotopp::task::{ObjectLimits, RowKind, Task};
use cotopp::topp::Solver;

fn script(name: &str) -> Task {
    cotopp_script::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts").join(name)).unwrap()
}

fn limited(name: &str, limits: ObjectLimits) -> Task {
    let mut t = script(name);
    t.object_limits = limits;
    t
}

#[test]
fn a_straight_carry_at_its_speed_and_acceleration_limits_is_the_closed_form() {
    // straight-carry.rhai: a straight line of L = |(0.28, 0.14, 0.10)| m.
    let l = (0.28f64 * 0.28 + 0.14 * 0.14 + 0.10 * 0.10).sqrt();
    for (v, a, exact) in [(0.5, 3.0, l / 0.5 + 0.5 / 3.0), (5.0, 3.0, 2.0 * (l / 3.0).sqrt())] {
        let task = limited(
            "straight-carry.rhai",
            ObjectLimits { speed: Some(v), acceleration: Some(a), ..Default::default() },
        );
        let p = plan(&task, &PlanOptions { grid: 200, ..Default::default() }).unwrap();
        assert!((p.duration() - exact).abs() < 1e-9 * exact, "v = {v}: T = {}, closed form {exact}", p.duration());
        let audit = common::audit::audit(&p, 400);
        assert!(audit.object <= 1.0 + 1e-9 && audit.object >= 1.0 - 1e-6, "|ṗ|/v, |p̈|/a up to {}", audit.object);
        let r = plan(&task, &PlanOptions { grid: 200, algorithm: Solver::Reachability, ..Default::default() }).unwrap();
        assert!((r.duration() - exact).abs() < 2e-3 * exact, "reachability: {} vs {exact}", r.duration());
    }
}

#[test]
fn round_the_corner_keeps_the_true_acceleration_within_its_limit() {
    let a = 2.0;
    let task = limited("round-the-corner.rhai", ObjectLimits { acceleration: Some(a), ..Default::default() });
    let p = plan(&task, &PlanOptions::default()).unwrap();
    assert!(p.fallback.is_none(), "{:?}", p.fallback);
    let fine = plan(&task, &PlanOptions { grid: 8000, ..Default::default() }).unwrap().duration();
    assert!((p.duration() - fine).abs() < 1e-7 * fine, "T(1000) = {}, T(8000) = {fine}", p.duration());
    let audit = common::audit::audit(&p, 2000);
    // Within the limit, and within the polygon's inscribed gap of it.
    let inscribed = (std::f64::consts::PI / (2 * cotopp::task::ACCELERATION_SIDES) as f64).cos();
    assert!(audit.object <= 1.0 + 1e-9 && audit.object >= inscribed - 1e-6, "|p̈|/a up to {}", audit.object);
    assert!(p.saturations().iter().any(|s| s.kind == RowKind::ObjectAcceleration && s.arm == 0));
    // Slower than without, and the corner is what limits it: the centripetal part.
    assert!(p.duration() > plan(&script("round-the-corner.rhai"), &PlanOptions::default()).unwrap().duration());
}

#[test]
fn the_angular_speed_binds_on_a_turning_path() {
    // paper1989.rhai turns the sphere at π/6 rad per unit s.
    let w = 0.6;
    let task = limited("paper1989.rhai", ObjectLimits { angular_speed: Some(w), ..Default::default() });
    let p = plan(&task, &PlanOptions::default()).unwrap();
    let audit = common::audit::audit(&p, 1000);
    assert!(audit.object <= 1.0 + 1e-9 && audit.object >= 1.0 - 1e-4, "|ω|/w up to {}", audit.object);
    // ṡ ≤ w / (π/6) wherever it binds: T at least the time at that speed.
    assert!(p.duration() > std::f64::consts::PI / 6.0 / w);
}

#[test]
fn object_limits_must_be_positive_numbers() {
    for bad in [
        ObjectLimits { speed: Some(-1.0), ..Default::default() },
        ObjectLimits { acceleration: Some(f64::NAN), ..Default::default() },
    ] {
        let e = plan(&limited("paper1989.rhai", bad), &PlanOptions::default()).err().unwrap().to_string();
        assert!(e.contains("limit must be finite and > 0"), "{e}");
    }
    let src = "let t = task(\"x\");\nt.object_limits = #{ speed: -2.0 };\nt\n";
    let e = cotopp_script::load_str(src, "bad.rhai", None).err().unwrap().to_string();
    assert!(e.contains("bad.rhai:2:") && e.contains("speed must be a number > 0"), "{e}");
}
