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

use super::path::{ObjectPath, PathPoint};
use super::TaskError;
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
}

/// Residuals of one interval, per part: (value residual, tangent residual, badness).
#[derive(Clone, Copy, Debug, Default)]
struct Residual {
    e0: f64,
    e1: f64,
    bad: f64,
}

/// Value, first and second derivative of one part at a node, and its value change
/// to the other end (for the orientation: the rotation vector of R_b·R_aᵀ).
fn residual<const N: usize>(h: f64, delta: SVector<f64, N>, d: (SVector<f64, N>, SVector<f64, N>), dd: (SVector<f64, N>, SVector<f64, N>), extra: SVector<f64, N>, size: f64) -> Residual {
    let d0 = delta - (d.0 + d.1) * (h / 2.0) - (dd.0 - dd.1) * (h * h / 12.0) - extra;
    let d1 = d.1 - d.0 - (dd.0 + dd.1) * (h / 2.0);
    let (vn, an) = (d.0.norm().max(d.1.norm()), dd.0.norm().max(dd.1.norm()));
    // What rounding alone can leave (values, then derivatives).
    let floor0 = 1e-12 * (1.0 + size) + 1e-13 * (h * vn + h * h * an);
    let floor1 = 1e-12 * (vn + h * an) + f64::MIN_POSITIVE;
    let (e0, e1) = (d0.norm(), d1.norm());
    let bad = (e0 / (TOLERANCE * (h * vn + h * h * an) + floor0)).max(e1 / (TOLERANCE * (vn + h * an) + floor1));
    Residual { e0, e1, bad }
}

fn residuals(a: &PathPoint, b: &PathPoint, h: f64) -> [Residual; 2] {
    let pos = residual(h, b.pos - a.pos, (a.dpos, b.dpos), (a.ddpos, b.ddpos), Vec3::zeros(), a.pos.norm().max(b.pos.norm()));
    let turn = rotation_vector(&(b.rot * a.rot.transpose()));
    let magnus = -a.omega.cross(&b.omega) * (h * h / 12.0);
    let rot = residual(h, turn, (a.omega, b.omega), (a.domega, b.domega), magnus, 1.0);
    [pos, rot]
}

/// A joint path's badness over one interval of width `h` by the same Taylor
/// relations, from (q, q', q'') at its two ends: ≤ 1 where the grid resolves it.
pub fn joint_badness(h: f64, a: (&JVec, &JVec, &JVec), b: (&JVec, &JVec, &JVec)) -> f64 {
    residual(h, b.0 - a.0, (*a.1, *b.1), (*a.2, *b.2), JVec::zeros(), a.0.amax().max(b.0.amax())).bad
}

fn worst(r: &[Residual; 2]) -> (Part, Residual) {
    if r[0].bad >= r[1].bad { (Part::Position, r[0]) } else { (Part::Orientation, r[1]) }
}

pub(super) fn finite(p: &PathPoint) -> bool {
    [p.pos, p.dpos, p.ddpos, p.omega, p.domega].iter().all(|v| v.iter().all(|x| x.is_finite())) && p.rot.iter().all(|x| x.is_finite())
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
/// refining the intervals that fail; refuses the first break it finds.
pub fn check(path: &dyn ObjectPath, s: &[f64], pts: &[PathPoint]) -> Result<(), TaskError> {
    let mut budget = BUDGET;
    for i in 0..s.len().saturating_sub(1) {
        let r = residuals(&pts[i], &pts[i + 1], s[i + 1] - s[i]);
        if worst(&r).1.bad > 1.0 {
            follow(path, (s[i], pts[i]), (s[i + 1], pts[i + 1]), &mut budget)?;
        }
    }
    Ok(())
}

/// Halves a failing interval until every part passes; a failure that survives
/// [`DEPTH`] halvings is a break, classified by how its residuals shrank.
fn follow(path: &dyn ObjectPath, a: (f64, PathPoint), b: (f64, PathPoint), budget: &mut usize) -> Result<(), TaskError> {
    // Depth-first, left half first: the first break in s is the one reported.
    let mut stack = vec![(a, b, 0usize, None::<[Residual; 2]>)];
    while let Some((a, b, depth, parent)) = stack.pop() {
        let h = b.0 - a.0;
        let r = residuals(&a.1, &b.1, h);
        if worst(&r).1.bad <= 1.0 {
            continue;
        }
        let mid = 0.5 * (a.0 + b.0);
        if depth >= DEPTH || mid <= a.0 || mid >= b.0 {
            return Err(classify(a, b, &r, parent.as_ref()));
        }
        if *budget == 0 {
            return Err(TaskError::PathUnresolved { s: a.0 });
        }
        *budget -= 1;
        let m = (mid, eval(path, mid)?);
        stack.push((m, b, depth + 1, Some(r)));
        stack.push((a, m, depth + 1, Some(r)));
    }
    Ok(())
}

/// Names the break in [a, b] (width ~2⁻DEPTH of a grid interval) from its residuals
/// `r` and its parent interval's `parent`.
fn classify(a: (f64, PathPoint), b: (f64, PathPoint), r: &[Residual; 2], parent: Option<&[Residual; 2]>) -> TaskError {
    let (part, res) = worst(r);
    let k = part as usize;
    let s = 0.5 * (a.0 + b.0);
    let prev = parent.map(|p| p[k]).unwrap_or(res);
    let (va, vb, da, db) = match part {
        Part::Position => (a.1.pos, b.1.pos, a.1.dpos, b.1.dpos),
        Part::Orientation => (Vec3::zeros(), rotation_vector(&(b.1.rot * a.1.rot.transpose())), a.1.omega, b.1.omega),
    };
    // A jump leaves the value residual as it was on the parent (twice as wide); a
    // tangent break halves it but keeps the tangent residual; anything else is a
    // derivative that disagrees with the values around it.
    if res.e0 > 0.75 * prev.e0 {
        TaskError::PathJump { s, part: part.name(), unit: part.unit(), size: (vb - va).norm() }
    } else if res.e1 > 0.75 * prev.e1 && (db - da).norm() > 1e3 * TOLERANCE * da.norm().max(db.norm()) {
        TaskError::PathCorner { s, part: part.name(), before: [da.x, da.y, da.z], after: [db.x, db.y, db.z] }
    } else {
        let h = b.0 - a.0;
        let from_values = (vb - va) / h;
        let jets = (da + db) * 0.5;
        TaskError::PathJets { s, part: part.name(), unit: part.unit(), jets: [jets.x, jets.y, jets.z], values: [from_values.x, from_values.y, from_values.z] }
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
        check(path, &s, &pts)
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
        let p = FnPath(|s| PathPoint { dpos: Vec3::zeros(), ddpos: Vec3::zeros(), omega: Vec3::zeros(), domega: Vec3::zeros(), ..PaperPath.point(s) });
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
            PathPoint { pos: Vec3::new(x, 0.0, 0.0), dpos: Vec3::new(dx, 0.0, 0.0), ddpos: Vec3::new(ddx, 0.0, 0.0), rot: Mat3::identity(), omega: Vec3::zeros(), domega: Vec3::zeros() }
        });
        run(&p, 999).unwrap();
        run(&p, 1000).unwrap();
    }
}
