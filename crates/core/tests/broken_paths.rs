//! Broken-path campaign (seeded, reproducible): random smooth paths for the reference
//! task's two arms, each given one random defect — a jump in position or rotation, a
//! tangent break (corner) in either, a reversal (cusp), a curvature break, or jets that
//! disagree with the values — and single arms driven towards, onto and past full
//! stretch. Every case must end in one of two ways: a clear error that names where
//! (and, for a defect, the s where it is), or a plan that passes the final audit and
//! an independent re-evaluation of its torques. A defect the motion cannot take
//! (jump, corner, cusp, wrong jets) must never plan.
//! `cargo test --release --test broken_paths -- --nocapture` prints the counts.

mod common;

use common::rng::Rng;
use cotopp::math::{Mat3, Vec3, rot_z};
use cotopp::plan::{PlanOptions, plan};
use cotopp::task::path::{FnPath, PathPoint};
use cotopp::task::reference::paper1989;
use cotopp::topp::Solver;
use nalgebra::{Rotation3, Unit};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::Arc;

const PATHS: usize = 900;
const GRID: usize = 400;
/// Re-evaluated torques at N = 400 between knots (phase plane O(h⁴); the stand-in
/// O(h²)): the same bound the random-path campaign holds at N = 1000, loosened by the
/// coarser grid.
const TOL: f64 = 5e-3;

/// Random vectors for the paths and defects.
trait Vectors {
    fn vec(&mut self, lo: f64, hi: f64) -> Vec3;
    /// A random direction scaled to `len`.
    fn dir(&mut self, len: f64) -> Vec3;
}

impl Vectors for Rng {
    fn vec(&mut self, lo: f64, hi: f64) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    fn dir(&mut self, len: f64) -> Vec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            if v.norm() > 0.2 && v.norm() <= 1.0 {
                return v.normalize() * len;
            }
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Defect {
    /// No defect: the control group.
    None,
    PositionJump,
    RotationJump,
    PositionCorner,
    RotationCorner,
    /// The object retraces its path from s* on (P(s) = P₀(2s* − s)).
    Cusp,
    /// P'' jumps: the motion can take it, so it must plan or fail for another reason.
    CurvatureBreak,
    /// P' scaled by a factor ≠ 1 everywhere.
    ScaledJets,
    /// P' and P'' dropped (a path built from `s.value`).
    ValueOnly,
}

impl Defect {
    const ALL: [Defect; 9] = [
        Defect::None,
        Defect::PositionJump,
        Defect::RotationJump,
        Defect::PositionCorner,
        Defect::RotationCorner,
        Defect::Cusp,
        Defect::CurvatureBreak,
        Defect::ScaledJets,
        Defect::ValueOnly,
    ];
    /// Defects the motion cannot take: these must be refused.
    fn must_refuse(self) -> bool {
        !matches!(self, Defect::None | Defect::CurvatureBreak)
    }
    /// Defects located at one s, which the error must name.
    fn located(self) -> bool {
        self.must_refuse() && !matches!(self, Defect::ScaledJets | Defect::ValueOnly)
    }
}

/// The random smooth path of tests/campaign.rs: P(s) = P0 + (P1 − P0)s + A sin(πs) +
/// B sin(2πs), Rot(s) = Rz(θ0 + θ1 s), as (value, P', P'') and (θ, θ').
#[derive(Clone, Copy)]
struct Smooth {
    p0: Vec3,
    p1: Vec3,
    a: Vec3,
    b: Vec3,
    th0: f64,
    th1: f64,
}

impl Smooth {
    fn new(rng: &mut Rng) -> Self {
        let lo = Vec3::new(0.15, 0.20, 0.10);
        let hi = Vec3::new(0.45, 0.55, 0.40);
        let corner = |rng: &mut Rng| lo + (hi - lo).component_mul(&Vec3::new(rng.next(), rng.next(), rng.next()));
        let (p0, p1) = (corner(rng), corner(rng));
        Smooth {
            p0,
            p1,
            a: rng.vec(-0.08, 0.08),
            b: rng.vec(-0.04, 0.04),
            th0: rng.range(-0.3, 0.3),
            th1: rng.range(-0.6, 0.6),
        }
    }
    fn point(&self, s: f64) -> PathPoint {
        let (s1, c1) = (PI * s).sin_cos();
        let (s2, c2) = (2.0 * PI * s).sin_cos();
        PathPoint {
            pos: self.p0 + (self.p1 - self.p0) * s + self.a * s1 + self.b * s2,
            dpos: (self.p1 - self.p0) + self.a * (PI * c1) + self.b * (2.0 * PI * c2),
            ddpos: self.a * (-PI * PI * s1) + self.b * (-4.0 * PI * PI * s2),
            rot: rot_z(self.th0 + self.th1 * s),
            omega: Vec3::new(0.0, 0.0, self.th1),
            domega: Vec3::zeros(),
        }
    }
}

/// One case: the smooth path with `defect` at `at`, of size `size` along `dir`.
fn broken(
    base: Smooth,
    defect: Defect,
    at: f64,
    size: f64,
    dir: Vec3,
) -> impl Fn(f64) -> PathPoint + Send + Sync + 'static {
    move |s: f64| {
        let after = s >= at;
        let d = s - at;
        match defect {
            Defect::None => base.point(s),
            Defect::PositionJump => {
                let mut p = base.point(s);
                if after {
                    p.pos += dir * size;
                }
                p
            }
            Defect::RotationJump => {
                let mut p = base.point(s);
                if after {
                    // A fixed turn applied in the world frame: ω is unchanged.
                    let turn: Mat3 = *Rotation3::from_axis_angle(&Unit::new_normalize(dir), size).matrix();
                    p.rot = turn * p.rot;
                    p.omega = turn * p.omega;
                    p.domega = turn * p.domega;
                }
                p
            }
            Defect::PositionCorner => {
                let mut p = base.point(s);
                if after {
                    p.pos += dir * (size * d);
                    p.dpos += dir * size;
                }
                p
            }
            Defect::RotationCorner => {
                // The turn rate about z changes by `size` at s*.
                let mut p = base.point(s);
                if after {
                    p.rot = rot_z(size * d) * p.rot;
                    p.omega += Vec3::new(0.0, 0.0, size);
                }
                p
            }
            Defect::Cusp => {
                if after {
                    let mut p = base.point(2.0 * at - s);
                    p.dpos = -p.dpos;
                    p.omega = -p.omega;
                    p
                } else {
                    base.point(s)
                }
            }
            Defect::CurvatureBreak => {
                let mut p = base.point(s);
                if after {
                    p.pos += dir * (size * d * d);
                    p.dpos += dir * (2.0 * size * d);
                    p.ddpos += dir * (2.0 * size);
                }
                p
            }
            Defect::ScaledJets => {
                let mut p = base.point(s);
                p.dpos *= 1.0 + size;
                p
            }
            Defect::ValueOnly => {
                let mut p = base.point(s);
                p.dpos = Vec3::zeros();
                p.ddpos = Vec3::zeros();
                p.omega = Vec3::zeros();
                p
            }
        }
    }
}

/// The s an error names (the first "s = <number>").
fn named_s(msg: &str) -> Option<f64> {
    let rest = &msg[msg.find("s = ")? + 4..];
    let num: String = rest.chars().take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | '+')).collect();
    num.trim_end_matches('.').parse().ok()
}

#[derive(Default)]
struct Tally {
    planned: usize,
    refused: usize,
}

#[test]
fn broken_paths_are_refused_where_they_break_or_plan_honestly() {
    let mut rng = Rng(0xB40C_E7A7);
    let mut tally: BTreeMap<Defect, Tally> = BTreeMap::new();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for k in 0..PATHS {
        let base = Smooth::new(&mut rng);
        let defect = Defect::ALL[k % Defect::ALL.len()];
        // Half of the located defects sit exactly on a grid node, half between nodes.
        let at = if rng.next() < 0.5 {
            (rng.range(0.05, 0.95) * GRID as f64).round() / GRID as f64
        } else {
            rng.range(0.05, 0.95)
        };
        let size = match defect {
            Defect::PositionJump => rng.log(1e-6, 3e-2),
            Defect::RotationJump => rng.log(1e-5, 0.3),
            Defect::PositionCorner | Defect::CurvatureBreak => rng.log(1e-3, 0.5),
            Defect::RotationCorner => rng.sign() * rng.log(1e-3, 0.6),
            Defect::ScaledJets => rng.sign() * rng.log(1e-3, 0.5),
            _ => 0.0,
        };
        let dir = rng.dir(1.0);
        let mut task = paper1989();
        task.name = format!("broken-{k}");
        task.path = Arc::new(FnPath(broken(base, defect, at, size, dir)));
        let solver = if k % 5 == 4 { Solver::Reachability } else { Solver::PhasePlane };
        let what = format!("case {k} ({defect:?} at s = {at}, size {size:e}, {solver})");
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            plan(&task, &PlanOptions { grid: GRID, algorithm: solver, ..Default::default() })
        }))
        .unwrap_or_else(|_| panic!("{what}: the planner panicked"));
        let t = tally.entry(defect).or_default();
        match result {
            Ok(p) => {
                assert!(
                    !defect.must_refuse(),
                    "{what}: planned T = {} s through a defect the motion cannot take",
                    p.duration()
                );
                p.audit().unwrap_or_else(|e| panic!("{what}: a reported plan fails its own audit: {e}"));
                let a = common::audit::audit(&p, 200);

                assert!(a.worst <= 1.0 + TOL, "{what}: re-evaluated |τ|/τmax = {}", a.worst);
                assert!(a.newton < 1e-6, "{what}: Newton–Euler residual {}", a.newton);
                t.planned += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                let s = named_s(&msg).unwrap_or_else(|| panic!("{what}: the error names no s: {msg}"));
                if defect.located() {
                    // The path check halves the failing interval down to 2⁻²⁶ of it.
                    assert!((s - at).abs() < 1e-6, "{what}: the error names s = {s}, not where the path breaks: {msg}");
                    let words = match defect {
                        Defect::PositionJump | Defect::RotationJump => "jumps",
                        _ => "corner",
                    };
                    assert!(msg.contains(words), "{what}: expected \"{words}\" in: {msg}");
                }
                if matches!(defect, Defect::ScaledJets | Defect::ValueOnly) {
                    assert!(msg.contains("do not match its values"), "{what}: {msg}");
                }
                let key: String = msg
                    .split_once(": ")
                    .map_or(msg.as_str(), |(_, w)| w)
                    .chars()
                    .take_while(|c| !c.is_ascii_digit())
                    .collect();
                *reasons.entry(format!("{defect:?}: {}", key.trim())).or_default() += 1;
                t.refused += 1;
            }
        }
    }
    for (d, t) in &tally {
        eprintln!("{d:?}: {} planned (audited), {} refused", t.planned, t.refused);
    }
    for (r, c) in &reasons {
        eprintln!("  {c:4} × {r}");
    }
    // The controls must mostly plan, else the campaign tests nothing.
    let control = &tally[&Defect::None];
    assert!(control.planned * 2 > control.planned + control.refused, "too few smooth controls plan");
    assert!(tally[&Defect::CurvatureBreak].planned > 0, "no curvature break planned");
}

/// One three-joint arm reaching along the diagonal (the catalogue's `singular-arm`
/// task); at k* its end is at full stretch.
fn singular_arm(k: f64) -> cotopp::task::Task {
    let mut t = paper1989();
    t.name = "stretch".into();
    t.arms.truncate(1);
    t.arms[0].grasp = cotopp::task::Grasp::Point(Vec3::zeros());
    t.path = Arc::new(FnPath(move |s: f64| PathPoint {
        pos: Vec3::new(0.22 + k * s, 0.22 + k * s, 0.22),
        dpos: Vec3::new(k, k, 0.0),
        ddpos: Vec3::zeros(),
        rot: Mat3::identity(),
        omega: Vec3::zeros(),
        domega: Vec3::zeros(),
    }));
    t
}

#[test]
fn arms_towards_onto_and_past_full_stretch_are_refused_or_plan_honestly() {
    const STRETCH: f64 = 0.31151701527569453;
    let mut rng = Rng(0x0057_E7C4);
    let (mut planned, mut refused) = (0, 0);
    for k in 0..40 {
        // Relative distance from the stretch, log-uniform over 1e-14…1e-1, on both sides.
        let gap = rng.log(1e-14, 1e-1) * if k % 4 == 3 { -1.0 } else { 1.0 };
        let reach = STRETCH * (1.0 - gap);
        let task = singular_arm(reach);
        let what = format!("reach {reach:?} (gap {gap:e})");
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            plan(&task, &PlanOptions { grid: 1000, ..Default::default() })
        }))
        .unwrap_or_else(|_| panic!("{what}: the planner panicked"));
        match result {
            Ok(p) => {
                p.audit().unwrap_or_else(|e| panic!("{what}: a reported plan fails its own audit: {e}"));
                let a = common::audit::audit(&p, 300);
                assert!(a.worst <= 1.0 + 1e-3, "{what}: re-evaluated |τ|/τmax = {}", a.worst);
                planned += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("arm 1") && named_s(&msg).is_some(),
                    "{what}: the error names no arm and s: {msg}"
                );
                // The path reaches full stretch at s = k*/k (past its end when k < k*):
                // the error must name s there, not earlier.
                let stretch = (STRETCH / reach).min(1.0);
                assert!(named_s(&msg).is_some_and(|s| s >= stretch - 0.01), "{what}: stretch at s = {stretch}: {msg}");
                refused += 1;
            }
        }
    }
    eprintln!("stretch: {planned} planned (audited), {refused} refused");
    assert!(planned > 0 && refused > 0, "the campaign must see both outcomes");
}
