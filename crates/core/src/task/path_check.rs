//! Are the path's jets honest? The planner trusts P, P', P'' (and R, ω', dω'/ds) at
//! the grid nodes and interpolates between them; a path whose derivatives disagree
//! with its own values (a script built from `s.value`, a piecewise definition with a
//! jump or a corner) would give a plan that is physically impossible. So every grid
//! interval is checked against the Taylor relations a smooth path satisfies
//! between its two ends:
//!
//! ```text
//!   P_b − P_a = h/2 (P'_a + P'_b) + h²/12 (P''_a − P''_b) + O(h⁵)
//!   P'_b − P'_a = h/2 (P''_a + P''_b) + O(h³)
//! ```
//!
//! and for the orientation the same with the rotation vector of R_b·R_aᵀ (plus the
//! first Magnus term −h²/12 ω'_a × ω'_b, since the axis may turn). An interval whose
//! residual exceeds [`TOLERANCE`] of what its jets predict is halved (the path is
//! evaluated at its midpoint) until its halves pass — a smooth path the grid merely
//! under-resolves — or the failure persists down to a width of 2⁻[`DEPTH`] of the
//! interval. How the residuals shrink over the last halvings then says what breaks:
//! a jump in value (the value residual does not shrink), a tangent break (the value
//! residual halves, the tangent residual does not) or derivatives that do not match
//! the values. Curvature breaks (P'' jumps, as where a line meets an arc) pass: the
//! motion can take them.

use super::TaskError;
use super::path::{ObjectPath, PathPoint};
use crate::math::{JVec, Vec3, rotation_vector};
use nalgebra::SVector;

/// Largest residual accepted, relative to the change the jets predict over the
/// interval (h·|P'| + h²·|P''|).
pub const TOLERANCE: f64 = 1e-6;

/// How many halvings a failing interval is followed before the failure is final.
pub const DEPTH: usize = 26;

/// Path evaluations the refinement may spend on one task (a smooth path at a coarse
/// grid needs a few per interval; a broken one `DEPTH`).
const BUDGET: usize = 50_000;

/// Which part of the pose a residual belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Position,
    Orientation,
}

impl Part {
    fn name(self) -> &'static str {
        match self {
            Part::Position => "position",
            Part::Orientation => "orientation",
        }
    }
    fn unit(self) -> &'static str {
        match self {
            Part::Position => "m",
            Part::Orientation => "rad",
        }
    }

    /// This part at both ends of [a, b]: value at a, value at b, derivative at a and at
    /// b (for the orientation the values are 0 and the rotation vector of R_b·R_aᵀ).
    fn ends(self, a: &PathPoint, b: &PathPoint) -> (Vec3, Vec3, Vec3, Vec3) {
        match self {
            Part::Position => (a.pos, b.pos, a.dpos, b.dpos),
            Part::Orientation => (Vec3::zeros(), rotation_vector(&(b.rot * a.rot.transpose())), a.omega, b.omega),
        }
    }
}

/// Residuals of one interval, per part: (value residual, tangent residual, badness).
#[derive(Clone, Copy, Debug, Default)]
struct Residual {
    e0: f64,
    e1: f64,
    bad: f64,
}

/// The path's largest first and second derivatives on the grid, per part (|P′|, |P″|)
/// and (|Ω|, |Ω′|): the scale of the rounding its jets carry anywhere. Where the path
/// comes to rest (an eased start or end, P′ = P″ = 0) its jets are rounding of zero
/// at that scale, not at their own.
type Scales = [(f64, f64); 2];

fn scales(pts: &[PathPoint]) -> Scales {
    let most = |f: fn(&PathPoint) -> f64| pts.iter().map(f).fold(0.0, f64::max);
    [(most(|p| p.dpos.norm()), most(|p| p.ddpos.norm())), (most(|p| p.omega.norm()), most(|p| p.domega.norm()))]
}

/// Value, first and second derivative of one part at a node, and its value change
/// to the other end (for the orientation: the rotation vector of R_b·R_aᵀ); `scale`:
/// the part's derivatives at their largest ([`Scales`]).
fn residual<const N: usize>(
    h: f64,
    delta: SVector<f64, N>,
    d: (SVector<f64, N>, SVector<f64, N>),
    dd: (SVector<f64, N>, SVector<f64, N>),
    extra: SVector<f64, N>,
    size: f64,
    scale: (f64, f64),
) -> Residual {
    let d0 = delta - (d.0 + d.1) * (h / 2.0) - (dd.0 - dd.1) * (h * h / 12.0) - extra;
    let d1 = d.1 - d.0 - (dd.0 + dd.1) * (h / 2.0);
    let (vn, an) = (d.0.norm().max(d.1.norm()), dd.0.norm().max(dd.1.norm()));
    // What rounding alone can leave (values, then derivatives).
    let (vs, as_) = (vn.max(scale.0), an.max(scale.1));
    let floor0 = 1e-12 * (1.0 + size) + 1e-13 * (h * vs + h * h * as_);
    let floor1 = 1e-12 * (vs + h * as_) + f64::MIN_POSITIVE;
    let (e0, e1) = (d0.norm(), d1.norm());
    let bad = (e0 / (TOLERANCE * (h * vn + h * h * an) + floor0)).max(e1 / (TOLERANCE * (vn + h * an) + floor1));
    Residual { e0, e1, bad }
}

fn residuals(a: &PathPoint, b: &PathPoint, h: f64, scales: &Scales) -> [Residual; 2] {
    let size = a.pos.norm().max(b.pos.norm());
    let pos = residual(h, b.pos - a.pos, (a.dpos, b.dpos), (a.ddpos, b.ddpos), Vec3::zeros(), size, scales[0]);
    let turn = rotation_vector(&(b.rot * a.rot.transpose()));
    let magnus = -a.omega.cross(&b.omega) * (h * h / 12.0);
    let rot = residual(h, turn, (a.omega, b.omega), (a.domega, b.domega), magnus, 1.0, scales[1]);
    [pos, rot]
}

/// A joint path's badness over one interval of width `h` by the same Taylor
/// relations, from (q, q', q'') at its two ends: ≤ 1 where the grid resolves it.
pub fn joint_badness(h: f64, a: (&JVec, &JVec, &JVec), b: (&JVec, &JVec, &JVec)) -> f64 {
    residual(h, b.0 - a.0, (*a.1, *b.1), (*a.2, *b.2), JVec::zeros(), a.0.amax().max(b.0.amax()), (0.0, 0.0)).bad
}

fn worst(r: &[Residual; 2]) -> (Part, Residual) {
    if r[0].bad >= r[1].bad { (Part::Position, r[0]) } else { (Part::Orientation, r[1]) }
}

pub(super) fn finite(p: &PathPoint) -> bool {
    [p.pos, p.dpos, p.ddpos, p.omega, p.domega].iter().all(|v| v.iter().all(|x| x.is_finite()))
        && p.rot.iter().all(|x| x.is_finite())
}

/// Evaluates the path at s for the refinement.
fn eval(path: &dyn ObjectPath, s: f64) -> Result<PathPoint, TaskError> {
    let p = path.eval(s).map_err(|msg| TaskError::PathFailed { s, msg })?;
    if !finite(&p) {
        return Err(TaskError::BadPath { s });
    }
    Ok(p)
}

/// Checks the path's jets at the grid nodes `s` (values `pts`) against each other,
/// but on the intervals `checked` says were (an earlier grid's, kept whole),
/// refining the intervals that fail; refuses the first break it finds. Returns the
/// curvature breaks it located, each as a bracket (l, r) of width ≤ [`BRACKET`] of
/// its grid interval, for the caller to make grid nodes: interpolating the dynamics
/// across a jump in P'' would misstate the torques over a whole grid interval.
pub fn check(
    path: &dyn ObjectPath,
    s: &[f64],
    pts: &[PathPoint],
    checked: impl Fn(usize) -> bool,
) -> Result<Vec<(f64, f64)>, TaskError> {
    let mut budget = BUDGET;
    let mut breaks = Vec::new();
    let scales = scales(pts);
    for i in (0..s.len().saturating_sub(1)).filter(|&i| !checked(i)) {
        let r = residuals(&pts[i], &pts[i + 1], s[i + 1] - s[i], &scales);
        if worst(&r).1.bad > 1.0 {
            follow(path, (s[i], pts[i]), (s[i + 1], pts[i + 1]), &mut budget, &mut breaks, &scales)?;
        }
    }
    Ok(breaks)
}

/// An interval on its way down: its ends, depth, its parent's residuals and
/// P''-jump, how many halvings in a row showed each signature, and whether a
/// curvature break was already looked for in it.
struct Probe {
    a: (f64, PathPoint),
    b: (f64, PathPoint),
    depth: usize,
    parent: Option<([Residual; 2], f64)>,
    first_order: usize,
    curvature: usize,
    looked: bool,
}

/// Halves a failing interval until every part passes; a failure that survives
/// [`DEPTH`] halvings is a break, classified by how its residuals shrank. A jump of
/// P'' is followed past the point where the residuals pass (they can vanish by
/// symmetry when the jump sits mid-interval) and located.
fn follow(
    path: &dyn ObjectPath,
    a: (f64, PathPoint),
    b: (f64, PathPoint),
    budget: &mut usize,
    breaks: &mut Vec<(f64, f64)>,
    scales: &Scales,
) -> Result<(), TaskError> {
    // Brackets are as wide as BRACKET of the grid interval, and a few ulps at least.
    let width = ((b.0 - a.0) * BRACKET).max(8.0 * f64::EPSILON * a.0.abs().max(b.0.abs()));
    // Depth-first, left half first: the first break in s is the one reported.
    let mut stack = vec![Probe { a, b, depth: 0, parent: None, first_order: 0, curvature: 0, looked: false }];
    while let Some(Probe { a, b, depth, parent, first_order: fo, curvature: cv, mut looked }) = stack.pop() {
        let h = b.0 - a.0;
        let r = residuals(&a.1, &b.1, h, scales);
        let fails = worst(&r).1.bad > 1.0;
        let dd = curvature_jump(&a.1, &b.1);
        // A jump in P'' stays whole in the half that holds it; smooth P'' halves.
        let cv = if parent.is_some_and(|(_, pd)| dd > 0.75 * pd) { cv + 1 } else { 0 };
        if cv >= 2 && !looked {
            looked = true;
            if let Some(bracket) = locate_curvature_break(path, a, b, width, budget, scales)? {
                breaks.push(bracket);
                continue;
            }
        }
        // A passing interval is only followed while its P'' jump persists.
        if !fails && (cv == 0 || looked) {
            continue;
        }
        // The rotation vector of R_b·R_aᵀ wraps at a half turn: over an interval the
        // object turns by a radian or more in, the orientation's residual is aliasing,
        // no signature of its jets (the halving goes on until it turns less).
        let turns = h * a.1.omega.norm().max(b.1.omega.norm()) >= 1.0;
        let fo = if fails && !turns && parent.is_some_and(|(p, _)| first_order(&r, &p)) { fo + 1 } else { 0 };
        if fo >= STREAK {
            return Err(jets_error(a, b, worst(&r).0));
        }
        let mid = 0.5 * (a.0 + b.0);
        if depth >= DEPTH || mid <= a.0 || mid >= b.0 {
            // As narrow as it gets: a failure here is final; a passing interval only
            // followed for its P'' jump just ends.
            if !fails {
                continue;
            }
            return Err(classify(a, b, &r, parent.as_ref().map(|(p, _)| p)));
        }
        let m = (mid, spend(path, mid, budget, a.0)?);
        let parent = Some((r, dd));
        stack.push(Probe { a: m, b, depth: depth + 1, parent, first_order: fo, curvature: cv, looked });
        stack.push(Probe { a, b: m, depth: depth + 1, parent, first_order: fo, curvature: cv, looked });
    }
    Ok(())
}

/// One more evaluation of the path for the refinement, within the budget.
fn spend(path: &dyn ObjectPath, s: f64, budget: &mut usize, from: f64) -> Result<PathPoint, TaskError> {
    if *budget == 0 {
        return Err(TaskError::PathUnresolved { s: from });
    }
    *budget -= 1;
    eval(path, s)
}

/// Width of a located curvature break's (or joint reversal's) bracket, relative to
/// the interval it was found in: small enough that no output sample of the plan falls
/// inside in practice, wide enough that the solvers see an ordinary (if short) interval.
pub(crate) const BRACKET: f64 = 1e-6;

/// The largest jump of P'' (or of dω'/ds) across [a, b].
fn curvature_jump(a: &PathPoint, b: &PathPoint) -> f64 {
    (b.ddpos - a.ddpos).norm().max((b.domega - a.domega).norm())
}

/// Follows the jump of P'' in [a, b] down to a bracket of `width` by keeping the half
/// with the larger jump. If the value and the tangent are continuous across the
/// bracket and P'' still jumps there, it is a curvature break the motion can take;
/// otherwise (`None`) it is something worse, left to the classification, or nothing.
fn locate_curvature_break(
    path: &dyn ObjectPath,
    mut a: (f64, PathPoint),
    mut b: (f64, PathPoint),
    width: f64,
    budget: &mut usize,
    scales: &Scales,
) -> Result<Option<(f64, f64)>, TaskError> {
    let jump = curvature_jump(&a.1, &b.1);
    while b.0 - a.0 > width {
        let mid = 0.5 * (a.0 + b.0);
        if mid <= a.0 || mid >= b.0 {
            break;
        }
        let m = (mid, spend(path, mid, budget, a.0)?);
        if curvature_jump(&a.1, &m.1) >= curvature_jump(&m.1, &b.1) {
            b = m;
        } else {
            a = m;
        }
    }
    // Smooth P'' shrinks to nothing over the bracket; a break keeps its jump. Value and
    // tangent are continuous across it if their residuals are within the tolerance or
    // within what the jump itself leaves there (h·ΔP″ in the tangent, h²·ΔP″ in the
    // value): where the path comes to rest at the break (P′ = 0, two legs of a path
    // each eased to a stop) that is all of the tangent's change, far above a
    // tolerance relative to P′.
    let h = b.0 - a.0;
    let r = residuals(&a.1, &b.1, h, scales);
    let jumps = [(b.1.ddpos - a.1.ddpos).norm(), (b.1.domega - a.1.domega).norm()];
    let continuous = r.iter().zip(jumps).all(|(res, j)| res.bad <= 1.0 || (res.e1 <= h * j && res.e0 <= h * h * j));
    Ok((continuous && curvature_jump(&a.1, &b.1) > 0.5 * jump).then_some((a.0, b.0)))
}

/// Consecutive halvings with the signature of [`first_order`] after which the jets
/// are refused as disagreeing with the values.
const STREAK: usize = 4;

/// Does the failing part's residual shrink like jets that are off by a fixed factor
/// (value residual halving with the width, tangent residual at least halving)? A
/// smooth path the grid under-resolves shrinks by 32 and 8, a jump not at all, a
/// corner by 2 and 1, a curvature break by 4 and 2. This is the signature to catch
/// early: its residual falls below the rounding floor only ~20 halvings down, and
/// by then the refinement would have evaluated ~2²⁰ points of every grid interval.
fn first_order(r: &[Residual; 2], parent: &[Residual; 2]) -> bool {
    let (part, res) = worst(r);
    let prev = parent[part as usize];
    let ratio = |now: f64, before: f64| if before > 0.0 { now / before } else { 0.0 };
    (0.35..=0.75).contains(&ratio(res.e0, prev.e0)) && ratio(res.e1, prev.e1) <= 0.75
}

/// The jets of `part` disagree with its values over [a, b] (named by a: where the
/// disagreement is first seen).
fn jets_error(a: (f64, PathPoint), b: (f64, PathPoint), part: Part) -> TaskError {
    let (va, vb, da, db) = part.ends(&a.1, &b.1);
    let from_values = (vb - va) / (b.0 - a.0);
    let jets = (da + db) * 0.5;
    TaskError::PathJets {
        s: a.0,
        part: part.name(),
        unit: part.unit(),
        jets: [jets.x, jets.y, jets.z],
        values: [from_values.x, from_values.y, from_values.z],
    }
}

/// Names the break in [a, b] (width ~2⁻DEPTH of a grid interval) from its residuals
/// `r` and its parent interval's `parent`.
fn classify(a: (f64, PathPoint), b: (f64, PathPoint), r: &[Residual; 2], parent: Option<&[Residual; 2]>) -> TaskError {
    let (part, res) = worst(r);
    let k = part as usize;
    let s = 0.5 * (a.0 + b.0);
    let prev = parent.map(|p| p[k]).unwrap_or(res);
    let (va, vb, da, db) = part.ends(&a.1, &b.1);
    // A jump leaves the value residual as it was on the parent (twice as wide); a
    // tangent break keeps the tangent residual (its value residual depends on where
    // in the interval the corner lies, so it is no evidence either way); anything
    // else is a derivative that disagrees with the values around it.
    let h = b.0 - a.0;
    let kink = (db - da).norm();
    let corner = res.e1 > 0.75 * prev.e1 && kink > 1e3 * TOLERANCE * da.norm().max(db.norm());
    // A corner alone leaves a value residual of at most h/2 times the kink.
    if res.e0 > 0.75 * prev.e0 && (!corner || res.e0 > h * kink) {
        TaskError::PathJump { s, part: part.name(), unit: part.unit(), size: (vb - va).norm() }
    } else if corner {
        TaskError::PathCorner { s, part: part.name(), before: [da.x, da.y, da.z], after: [db.x, db.y, db.z] }
    } else {
        jets_error(a, b, part)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat3, rot_x, rot_z};
    use crate::task::path::{FnPath, PaperPath};

    fn grid(n: usize) -> Vec<f64> {
        (0..=n).map(|i| i as f64 / n as f64).collect()
    }

    fn run(path: &dyn ObjectPath, n: usize) -> Result<(), TaskError> {
        let s = grid(n);
        let pts: Vec<PathPoint> = s.iter().map(|&v| path.eval(v).unwrap()).collect();
        check(path, &s, &pts, |_| false).map(|_| ())
    }

    /// A smooth path with a turning axis (ω × ω' ≠ 0) for the Magnus term.
    fn twisted(s: f64) -> PathPoint {
        let (a, b) = (1.3 * s, 0.7 * s * s);
        let rot = rot_z(a) * rot_x(b);
        // ω = a'·z + b'·Rz(a)·x, world frame.
        let x_turned = rot_z(a) * Vec3::x();
        let omega = Vec3::z() * 1.3 + x_turned * (1.4 * s);
        let domega = x_turned * 1.4 + Vec3::z().cross(&x_turned) * (1.3 * 1.4 * s);
        PathPoint {
            pos: Vec3::new(s.sin(), s * s, 0.2 * s.cos()),
            dpos: Vec3::new(s.cos(), 2.0 * s, -0.2 * s.sin()),
            ddpos: Vec3::new(-s.sin(), 2.0, -0.2 * s.cos()),
            rot,
            omega,
            domega,
        }
    }

    #[test]
    fn smooth_paths_pass_at_every_grid() {
        for n in [2, 3, 10, 100, 1000] {
            run(&PaperPath, n).unwrap();
            run(&FnPath(twisted), n).unwrap();
        }
    }

    #[test]
    fn a_spin_the_grid_does_not_resolve_is_not_refused_for_its_jets() {
        // The object spun about z at ω rad per unit s, honest jets: over an interval
        // where it turns past a half turn the rotation vector wraps, which halving
        // resolves; it was refused as jets disagreeing with the values ("changes at
        // 195752 rad per unit s, but its jets say 1000000").
        let spin = |omega: f64| {
            FnPath(move |s| PathPoint { rot: rot_z(omega * s), omega: Vec3::z() * omega, ..PaperPath.point(s) })
        };
        for (omega, n) in [(1e3, 2), (1e4, 10), (3e4, 30), (1e5, 10)] {
            run(&spin(omega), n).unwrap_or_else(|e| panic!("ω = {omega}, N = {n}: {e}"));
        }
        // Beyond what the check's budget resolves: said so.
        assert!(matches!(run(&spin(1e6), 10), Err(TaskError::PathUnresolved { .. })));
    }

    #[test]
    fn a_value_jump_is_located_and_sized() {
        let p = FnPath(|s| {
            let mut q = PaperPath.point(s);
            if s >= 0.4321 {
                q.pos.x += 0.02;
            }
            q
        });
        match run(&p, 1000) {
            Err(TaskError::PathJump { s, part: "position", size, .. }) => {
                assert!((s - 0.4321).abs() < 1e-9, "{s}");
                assert!((size - 0.02).abs() < 1e-6, "{size}");
            }
            other => panic!("{other:?}"),
        }
        // In the orientation too, exactly at a node.
        let p = FnPath(|s| {
            let mut q = PaperPath.point(s);
            if s >= 0.5 {
                q.rot = rot_x(0.1) * q.rot;
            }
            q
        });
        assert!(matches!(run(&p, 1000), Err(TaskError::PathJump { part: "orientation", .. })));
    }

    #[test]
    fn a_tangent_break_is_a_corner() {
        // abs(s − 0.37): the object reverses along x.
        let p = FnPath(|s| {
            let mut q = PaperPath.point(s);
            let sg = if s < 0.37 { -1.0 } else { 1.0 };
            q.pos.x = 0.22 + 0.11 * (s - 0.37).abs();
            q.dpos.x = 0.11 * sg;
            q.ddpos.x = 0.0;
            q
        });
        match run(&p, 1000) {
            Err(TaskError::PathCorner { s, before, after, .. }) => {
                assert!((s - 0.37).abs() < 1e-9);
                assert!((before[0] + 0.11).abs() < 1e-12 && (after[0] - 0.11).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn derivatives_that_ignore_the_values_are_refused() {
        let p = FnPath(|s| PathPoint {
            dpos: Vec3::zeros(),
            ddpos: Vec3::zeros(),
            omega: Vec3::zeros(),
            domega: Vec3::zeros(),
            ..PaperPath.point(s)
        });
        assert!(matches!(run(&p, 1000), Err(TaskError::PathJets { .. })), "{:?}", run(&p, 1000));
        // Twice the true derivative.
        let p = FnPath(|s| {
            let q = PaperPath.point(s);
            PathPoint { dpos: q.dpos * 2.0, ddpos: q.ddpos * 2.0, ..q }
        });
        assert!(matches!(run(&p, 100), Err(TaskError::PathJets { .. })));
    }

    #[test]
    fn a_curvature_break_passes() {
        // x = s² for s ≥ 0.5, linear before: P'' jumps, P and P' are continuous.
        let p = FnPath(|s| {
            let (x, dx, ddx) = if s < 0.5 { (s - 0.25, 1.0, 0.0) } else { (s * s, 2.0 * s, 2.0) };
            PathPoint {
                pos: Vec3::new(x, 0.0, 0.0),
                dpos: Vec3::new(dx, 0.0, 0.0),
                ddpos: Vec3::new(ddx, 0.0, 0.0),
                rot: Mat3::identity(),
                omega: Vec3::zeros(),
                domega: Vec3::zeros(),
            }
        });
        // It is located to a bracket, between nodes (N = 999) and at a node (N = 1000).
        for n in [999, 1000] {
            let s = grid(n);
            let pts: Vec<PathPoint> = s.iter().map(|&v| p.eval(v).unwrap()).collect();
            let breaks = check(&p, &s, &pts, |_| false).unwrap();
            assert_eq!(breaks.len(), 1, "N = {n}: {breaks:?}");
            let (l, r) = breaks[0];
            assert!(l < 0.5 + 1e-15 && r >= 0.5 && r - l <= BRACKET / n as f64 * 1.0001, "N = {n}: {l} {r}");
            // Once the bracket is in the grid, there is nothing more to find.
            let mut s2 = s.clone();
            s2.extend([l, r]);
            s2.sort_by(f64::total_cmp);
            s2.dedup();
            let pts2: Vec<PathPoint> = s2.iter().map(|&v| p.eval(v).unwrap()).collect();
            assert!(check(&p, &s2, &pts2, |_| false).unwrap().is_empty(), "N = {n}");
        }
    }
}
