//! Folds: points where the object's path velocity (P′, ω′) vanishes, as where it goes
//! straight up and back down. There every joint's q′ vanishes and so does every
//! torque's coefficient of s̈: only ṡ² is bounded (through the object's acceleration
//! P″·ṡ²), and the object is at rest whatever ṡ is. Each fold is located (a root of
//! the velocity's component along its direction before it) and made a bracket: two
//! nodes a millionth of a step apart, each with zero velocity (off by the bracket's
//! width times P″) and its own side's joint friction (every joint reverses there, its
//! Coulomb torque jumps sign). The path is split there (`topp::split`): each side is
//! planned rest to rest, its fold end passed at its own maximum velocity. (A fold
//! passed as one node, along its singular arc, missed the switching point where the
//! path turned as well as it went back; the split is the exact answer, the sum of
//! two rest-to-rest halves, for every fold.)

use super::path::{ObjectPath, PathPoint};
use super::path_check::BRACKET;
use crate::math::bracketed_root;

/// Length that weighs the angular velocity against the linear one \[m]: any scale
/// of a task's size will do, only the zero matters.
const LENGTH: f64 = 1.0;

/// |P′| + L·|ω′|: the path's speed per unit ṡ.
fn speed(p: &PathPoint) -> f64 {
    p.dpos.norm() + LENGTH * p.omega.norm()
}

/// Whether node i of the evaluated `points` is a fold: its speed is nothing next to
/// its neighbours' (a located root has 10⁻¹³ of theirs; a smooth path's nodes are
/// all alike).
fn is_fold(points: &[PathPoint], i: usize) -> bool {
    let v = speed(&points[i]);
    let near = |j: Option<usize>| j.and_then(|j| points.get(j)).map(speed);
    let (l, r) = (near(i.checked_sub(1)), near(Some(i + 1)));
    let least = match (l, r) {
        (Some(l), Some(r)) => l.min(r),
        (Some(x), None) | (None, Some(x)) => x,
        (None, None) => return false,
    };
    v <= 1e-9 * least
}

/// The projection of the velocity at `p` on the velocity `v0`.
fn along(p: &PathPoint, v0: &PathPoint) -> f64 {
    p.dpos.dot(&v0.dpos) + LENGTH * LENGTH * p.omega.dot(&v0.omega)
}

/// Folds strictly between the nodes `s` (with their `points`) and outside the
/// `brackets` (intervals that are a fold's already, or a break's): where the
/// velocity turns against its direction at the interval's start, the root of its
/// component along that direction, if the whole velocity vanishes there.
pub(crate) fn locate(path: &dyn ObjectPath, s: &[f64], points: &[PathPoint], brackets: &[(f64, f64)]) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..s.len() - 1 {
        let (p0, p1) = (&points[i], &points[i + 1]);
        if is_fold(points, i) || is_fold(points, i + 1) || brackets.contains(&(s[i], s[i + 1])) {
            continue;
        }
        let (f0, f1) = (along(p0, p0), along(p1, p0));
        if !(f1 < 0.0) {
            continue;
        }
        let f = |x: f64| path.eval(x).ok().map(|p| along(&p, p0));
        let tol = (s[i + 1] - s[i]) * 2f64.powi(-44);
        let Some(r) = bracketed_root(f, (s[i], f0), (s[i + 1], f1), tol) else { continue };
        if r <= s[i] || r >= s[i + 1] {
            continue;
        }
        // A fold only if all of the velocity vanishes there, not just this component
        // (a tight turn reverses the direction too).
        if path.eval(r).is_ok_and(|p| speed(&p) <= 1e-6 * speed(p0).min(speed(p1))) {
            out.push(r);
        }
    }
    out
}

/// Largest angle \[rad] between the path's velocity just before and just after a point
/// where it vanishes for the path to go on through it (no corner there).
const STRAIGHT_ON: f64 = 1e-3;

/// Where the path's velocity vanishes inside it but goes on in its own direction: the
/// parameter comes to rest without the path turning (an easing of s in the middle,
/// σ′ = σ″ = 0 at s*). The object need not stop there, yet in s the optimal ṡ is
/// unbounded there; a fold's split would stop it (a valid plan 40 % slower than the
/// optimum on the reference path), the phase plane finds no profile. None if there is
/// no such point. Candidates are the nodes where the speed dips to a fraction of a
/// neighbour's; their least speed (golden section between the neighbours) must vanish
/// as a located fold's does, and the velocity on either side must point the same way.
pub(crate) fn at_rest(path: &dyn ObjectPath, s: &[f64], points: &[PathPoint]) -> Option<f64> {
    let speeds: Vec<f64> = points.iter().map(speed).collect();
    for i in 1..points.len().saturating_sub(1) {
        let (l, v, r) = (speeds[i - 1], speeds[i], speeds[i + 1]);
        if !(v <= l && v <= r && v <= 0.5 * l.max(r)) {
            continue;
        }
        let speed_at = |x: f64| path.eval(x).map_or(f64::NAN, |p| speed(&p));
        let (least, at) = golden_min(speed_at, s[i - 1], s[i + 1]);
        if !(least <= 1e-6 * l.max(r)) {
            continue;
        }
        let d = 1e-3 * (s[i + 1] - s[i - 1]);
        let (Ok(before), Ok(after)) = (path.eval((at - d).max(s[i - 1])), path.eval((at + d).min(s[i + 1]))) else {
            continue;
        };
        let cos = along(&after, &before) / (speed_norm(&after) * speed_norm(&before));
        if cos >= STRAIGHT_ON.cos() {
            return Some(at);
        }
    }
    None
}

/// The weighted norm of the path's velocity that [`along`] is the inner product of.
fn speed_norm(p: &PathPoint) -> f64 {
    along(p, p).sqrt()
}

/// The least value of `f` on [a, b] and where, by golden-section search to 2⁻⁴⁰ of
/// the interval or a few ulps of s (f unimodal there: a speed's dip).
fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let tol = ((b - a) * 2f64.powi(-40)).max(4.0 * f64::EPSILON * a.abs().max(b.abs()));
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    // 2⁻⁴⁰ takes 58 steps; the bound only guards against rounding that stalls.
    for _ in 0..100 {
        if b - a <= tol {
            break;
        }
        if fc <= fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd { (fc, c) } else { (fd, d) }
}

/// Nodes closer to a fold than this fraction of the grid step give way to it: the
/// phase plane passes a fold between nodes about a step away (a node 10⁻⁷ of a step
/// from it left T 0.12 % too long), and the joint path's check weighs a fold's bracket
/// against the intervals beside it (one that short refused it as a corner).
const NEAR: f64 = 1e-3;

/// Removes the inner nodes of the sorted grid `s` nearer than [`NEAR`] of its step to
/// one of the `folds` (but the ends of the `brackets` already made).
pub(crate) fn clear_near(s: &mut Vec<f64>, folds: &[f64], brackets: &[(f64, f64)]) {
    let last = s.len() - 1;
    let near: Vec<(f64, f64)> = folds
        .iter()
        .map(|&r| {
            let i = s.partition_point(|&x| x < r).clamp(1, last);
            (r, NEAR * (s[i] - s[i - 1]))
        })
        .collect();
    let (first, end) = (s[0], s[last]);
    s.retain(|&x| x == first || x == end || bracket_end(brackets, x) || near.iter().all(|&(r, d)| (x - r).abs() >= d));
}

/// The fold nodes of `points` (at the nodes `s`) but the first and the last, and but
/// the ends of the `brackets`: a break on a node (two legs eased to rest meeting
/// there) is at rest across its bracket already, the fold's ([`snap`]).
pub(crate) fn inner_nodes(s: &[f64], points: &[PathPoint], brackets: &[(f64, f64)]) -> Vec<usize> {
    (1..points.len().saturating_sub(1)).filter(|&i| is_fold(points, i) && !bracket_end(brackets, s[i])).collect()
}

/// Whether `x` is an end of one of the `brackets`.
fn bracket_end(brackets: &[(f64, f64)], x: f64) -> bool {
    brackets.iter().any(|&(l, r)| x == l || x == r)
}

/// The bracket of the fold at `r`, strictly inside the sorted grid `s`: [`BRACKET`] of
/// the grid either side (a quarter of the nearer node's distance: a side of one
/// interval gets its midpoint, [`sides`]), a few ulps at least. Its nodes are at rest
/// to the bracket's width times q″, which the joint path's check weighs against the
/// intervals beside it: as wide as the interval around the fold, it would be a
/// thousand times theirs where the fold is near a node.
pub(crate) fn bracket(s: &[f64], r: f64) -> (f64, f64) {
    let i = s.partition_point(|&x| x < r).clamp(1, s.len() - 1);
    let near = (r - s[i - 1]).min(s[i] - r);
    let e = (BRACKET * 0.25 * near).max(4.0 * f64::EPSILON * r.abs());
    (r - e, r + e)
}

/// Nodes that give every side of the fold brackets `folds` (nodes of the sorted
/// grid `s`) two grid intervals at least, the least a side is solved on alone:
/// the midpoint of a side that is a single interval.
pub(crate) fn sides(s: &[f64], folds: &[(f64, f64)]) -> Vec<f64> {
    let mut ends: Vec<f64> = folds.iter().flat_map(|&(l, r)| [l, r]).collect();
    ends.sort_by(f64::total_cmp);
    let bounds: Vec<f64> = [s[0]].into_iter().chain(ends).chain([s[s.len() - 1]]).collect();
    bounds
        .chunks(2)
        .filter(|side| side.len() == 2 && !s.iter().any(|&x| x > side[0] && x < side[1]))
        .map(|side| 0.5 * (side[0] + side[1]))
        .collect()
}

/// Whether the path does not move at all: zero velocity at every node.
pub(crate) fn still(points: &[PathPoint]) -> bool {
    points.iter().all(|p| speed(p) == 0.0)
}

/// Whether the bracket (i, i + 1), a millionth of a step wide, holds a fold: the
/// velocity turns back across it. (The path's velocity is continuous, checked by
/// `path_check`: across so short an interval it can only turn back by vanishing.
/// A joint reversal's or a curvature break's bracket keeps its direction.)
fn is_fold_bracket(points: &[PathPoint], i: usize) -> bool {
    along(&points[i + 1], &points[i]) < 0.0 || rest_bracket(points, i)
}

/// Whether the path comes to rest across the bracket (i, i + 1): the speed at both
/// its nodes a thousandth of its neighbours' at most (at a corner where two legs
/// each eased to a stop meet, P″ jumping: their speeds are the bracket's width
/// times P″; a curvature break where the path moves keeps its speed across).
fn rest_bracket(points: &[PathPoint], i: usize) -> bool {
    let (Some(l), Some(r)) = (i.checked_sub(1).map(|k| &points[k]), points.get(i + 2)) else { return false };
    let least = speed(l).min(speed(r));
    speed(&points[i]).max(speed(&points[i + 1])) <= 1e-3 * least
}

/// Sets the velocity to exactly zero at every fold node and at both ends of every
/// bracket (interval `breaks`) that holds a fold (where the path is off by the
/// bracket's width times P″, a millionth of a step: the object is at rest across
/// it). Returns the break intervals that hold a fold.
pub(crate) fn snap(points: &mut [PathPoint], breaks: &[usize]) -> Vec<usize> {
    let brackets: Vec<usize> = breaks.iter().copied().filter(|&b| is_fold_bracket(points, b)).collect();
    let folds: Vec<usize> = (0..points.len()).filter(|&i| is_fold(points, i)).collect();
    for i in folds.into_iter().chain(brackets.iter().flat_map(|&b| [b, b + 1])) {
        points[i].dpos.fill(0.0);
        points[i].omega.fill(0.0);
    }
    brackets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat3, Vec3};
    use crate::task::path::FnPath;

    /// A point moving in the xy plane with velocity `v(s)` (position and acceleration
    /// are not looked at).
    fn planar(v: impl Fn(f64) -> [f64; 2] + Send + Sync) -> impl ObjectPath {
        FnPath(move |s| {
            let [x, y] = v(s);
            PathPoint {
                pos: Vec3::zeros(),
                dpos: Vec3::new(x, y, 0.0),
                ddpos: Vec3::zeros(),
                rot: Mat3::identity(),
                omega: Vec3::zeros(),
                domega: Vec3::zeros(),
            }
        })
    }

    fn folds_of(path: &dyn ObjectPath, n: usize) -> Vec<f64> {
        let s: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
        let points: Vec<PathPoint> = s.iter().map(|&x| path.eval(x).unwrap()).collect();
        locate(path, &s, &points, &[])
    }

    #[test]
    fn a_fold_is_located_and_a_tight_turn_is_not_one() {
        // Straight out and back along x: the velocity 0.3 − s vanishes at s = 0.3.
        let fold = planar(|s| [0.3 - s, 0.0]);
        let found = folds_of(&fold, 7);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0] - 0.3).abs() < 1e-12, "{found:?}");
        // A U-turn within one interval at constant speed (the direction turns by π
        // between s = 0.4 and 0.45): the velocity reverses but never vanishes.
        let turn = planar(|s| {
            let a = std::f64::consts::PI * ((s - 0.4) / 0.05).clamp(0.0, 1.0);
            [a.cos(), a.sin()]
        });
        assert!(folds_of(&turn, 10).is_empty());
        // Nor is one where only one component vanishes (it turns back in x, goes on in y).
        let skew = planar(|s| [0.3 - s, 0.2]);
        assert!(folds_of(&skew, 7).is_empty());
    }

    #[test]
    fn a_velocity_that_vanishes_without_turning_is_at_rest_and_a_fold_or_corner_is_not() {
        let found = |path: &dyn ObjectPath, n: usize| {
            let s: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
            let points: Vec<PathPoint> = s.iter().map(|&x| path.eval(x).unwrap()).collect();
            at_rest(path, &s, &points)
        };
        // Along x at speed (s − 0.3)²: between nodes (n = 7) and on one (n = 10).
        let eased = planar(|s| [(s - 0.3) * (s - 0.3), 0.0]);
        for n in [7, 10] {
            let at = found(&eased, n).unwrap_or_else(|| panic!("n = {n}: not found"));
            assert!((at - 0.3).abs() < 1e-6, "n = {n}: {at}");
        }
        // Turning back (a fold), turning a right angle as it stops (a corner: the
        // object must stop there), slowing to half speed: none.
        let fold = planar(|s| [0.3 - s, 0.0]);
        let corner = planar(|s| [(0.3 - s).max(0.0), (s - 0.3).max(0.0)]);
        let slowing = planar(|s| [1.0 - 0.5 * (std::f64::consts::PI * s).sin(), 0.0]);
        for (name, path) in [("fold", &fold as &dyn ObjectPath), ("corner", &corner), ("slowing", &slowing)] {
            assert_eq!(found(path, 7), None, "{name}");
            assert_eq!(found(path, 10), None, "{name}");
        }
    }

    #[test]
    fn the_least_speed_is_searched_to_rounding_between_nodes_an_ulp_apart() {
        // 2⁻⁴⁰ of an interval a few ulps wide is below the ulp of s: the search must
        // stop at rounding (it once never did).
        let calls = std::cell::Cell::new(0);
        let (least, at) = golden_min(
            |x| {
                calls.set(calls.get() + 1);
                (x - 0.5).abs()
            },
            0.5 - 4e-16,
            0.5 + 4e-16,
        );
        assert!(least <= 4e-16 && (at - 0.5).abs() <= 4e-16, "{least} at {at}");
        assert!(calls.get() < 20, "{} evaluations", calls.get());
    }

    #[test]
    fn snapping_zeroes_only_the_fold_node() {
        let path = planar(|s| [0.5 - s, 0.0]);
        let mut points: Vec<PathPoint> = [0.0, 0.25, 0.5, 0.75, 1.0].iter().map(|&x| path.eval(x).unwrap()).collect();
        // Rounding at the fold, as a located root leaves it.
        points[2].dpos.x = 1e-17;
        assert!(snap(&mut points, &[]).is_empty());
        assert_eq!(points[2].dpos, Vec3::zeros());
        assert!(points.iter().enumerate().all(|(i, p)| i == 2 || p.dpos.x != 0.0));
    }

    #[test]
    fn a_bracket_around_a_fold_is_snapped_and_skipped_and_others_are_not() {
        let e = 1e-6 * 0.25;
        let s = [0.0, 0.25, 0.5 - e, 0.5 + e, 0.75, 1.0];
        let fold = planar(|s| [0.5 - s, 0.0]);
        let mut points: Vec<PathPoint> = s.iter().map(|&x| fold.eval(x).unwrap()).collect();
        // Located inside the bracket unless the bracket is known.
        assert_eq!(locate(&fold, &s, &points, &[]).len(), 1);
        assert!(locate(&fold, &s, &points, &[(s[2], s[3])]).is_empty());
        assert_eq!(snap(&mut points, &[2]), vec![2]);
        assert!(points.iter().enumerate().all(|(i, p)| (p.dpos.x == 0.0) == (i == 2 || i == 3)));
        // A bracket where the velocity keeps its direction (a joint reversal on a
        // straight path) or turns a little (a curvature break) is no fold's.
        let turn = planar(|s| if s < 0.5 { [1.0, 0.0] } else { [1.0, 0.3 * (s - 0.5)] });
        let straight = planar(|_| [1.0, 0.0]);
        for path in [&turn as &dyn ObjectPath, &straight] {
            let mut points: Vec<PathPoint> = s.iter().map(|&x| path.eval(x).unwrap()).collect();
            assert!(snap(&mut points, &[2]).is_empty());
            assert!(points.iter().all(|p| p.dpos.x != 0.0));
        }
    }
}
