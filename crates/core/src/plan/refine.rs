//! Adaptive grid. The solver interpolates each torque's coefficients between grid
//! points (cubic, O(h⁴)); where they curve on a scale shorter than the grid step —
//! an arm close to a singular configuration, a tight corner — the torque between
//! nodes departs from the true one. The error is estimated at every interval's
//! midpoint by the disagreement of two interpolation stencils, weighted by the
//! profile's ṡ² and |s̈| there; intervals above the tolerance are halved and the
//! task is sampled again.

use super::PlanError;
use crate::task::path_check::joint_badness;
use crate::task::{PathDynamics, Task, TaskError};
use crate::topp::Profile;
use crate::topp::lagrange_weights;

/// Estimated torque error per limit above which an interval is refined.
pub const TOLERANCE: f64 = 2e-6;

/// Most rounds of nodes added at the kinks of projected rows.
pub const KINK_ROUNDS: usize = 2;

/// Most rounds of refinement by the torque error estimate.
pub const ROUNDS: usize = 6;

/// Joint paths: badness (the Taylor residual of q between two nodes over
/// [`crate::task::path_check::TOLERANCE`] of the motion its jets predict) above which
/// an interval is halved, and above which, after [`JOINT_ROUNDS`], the plan is refused.
/// Smooth tasks sit below 1 at N = 1000; where a line meets an arc (q'' jumps inside
/// an interval) it shrinks with every halving; next to a singular configuration
/// (|q'| → ∞) it does not.
pub const JOINT_REFINE: f64 = 100.0;
pub const JOINT_REFUSE: f64 = 1000.0;
pub const JOINT_ROUNDS: usize = 12;

/// Every interval where an arm's joint path is not resolved: (arm index, interval,
/// badness above `limit`).
fn unresolved(d: &PathDynamics, limit: f64) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for (a, jp) in d.joints.iter().enumerate() {
        // A break's bracket is not followed by the joint path (at a fold both its
        // nodes are at rest, a millionth of a step apart) and is never halved. Nor is
        // an interval beside a bracket where the path stops: its node's q′ is zero by
        // the snap (off by the bracket's width times q″), and halving the interval
        // only makes that its larger share (at N = 10 legs eased to rest at a corner
        // were refused as a singular configuration). Next to rest |q′| is small: no
        // singularity hides there.
        let c = &d.constraints;
        let at_rest_bracket =
            |k: usize| jp.dq[k].iter().all(|&v| v == 0.0) && (c.is_break(k) || (k > 0 && c.is_break(k - 1)));
        let followed = |i: usize| !c.is_break(i) && !at_rest_bracket(i) && !at_rest_bracket(i + 1);
        for i in (0..d.s.len() - 1).filter(|&i| followed(i)) {
            let node = |k: usize| (&jp.q[k], &jp.dq[k], &jp.ddq[k]);
            let bad = joint_badness(d.s[i + 1] - d.s[i], node(i), node(i + 1));
            if bad > limit {
                out.push((a, i, bad));
            }
        }
    }
    out
}

/// Halves the intervals where a joint path changes faster than the grid follows
/// (locally, up to [`JOINT_ROUNDS`] times), then refuses a path that still does:
/// its derivatives grow without bound (a singular configuration).
pub fn resolve_joint_paths(task: &Task, mut d: PathDynamics, torque_scale: f64) -> Result<PathDynamics, PlanError> {
    for _ in 0..JOINT_ROUNDS {
        let rough = unresolved(&d, JOINT_REFINE);
        if rough.is_empty() {
            return Ok(d);
        }
        let intervals: Vec<usize> = rough.iter().map(|r| r.1).collect();
        d = halved(task, &d, &intervals, torque_scale)?;
    }
    match unresolved(&d, JOINT_REFUSE).into_iter().max_by(|x, y| x.2.total_cmp(&y.2)) {
        None => Ok(d),
        Some((a, i, _)) => {
            let jp = &d.joints[a];
            // The end of the interval nearer the trouble: the larger |q'|.
            let k = if jp.dq[i + 1].amax() > jp.dq[i].amax() { i + 1 } else { i };
            Err(PlanError::Singular { arm: a + 1, s: d.s[k], dq: jp.dq[k].amax(), conditioning: jp.conditioning[k] })
        }
    }
}

/// Most parts a rough interval is split into in one round.
const MOST_PARTS: usize = 16;

/// Intervals whose estimated midpoint torque error exceeds `tol` of the limit, each
/// with the parts to split it into: the error over `tol`, rounded up to a power of
/// two (at most [`MOST_PARTS`]). That meets `tol` in one round where the error
/// falls at least as fast as the step (it falls as h⁴ where the coefficients are
/// smooth, as h across a kink), where halving took a round per factor of two.
pub fn rough_intervals(d: &PathDynamics, profile: &Profile, tol: f64) -> Vec<(usize, usize)> {
    let c = &d.constraints;
    let s = &c.s;
    let n = s.len();
    if n < 6 {
        // Too few nodes for the solver's stencil to mean anything: refine throughout.
        return (0..n - 1).map(|i| (i, 2)).collect();
    }
    let knots = &profile.knots;
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0, 0);
    let mut err = vec![0.0; c.k];
    // Without viscous terms d is zero and needs no estimate.
    let viscous = c.d.iter().any(|&v| v != 0.0);
    for i in 0..n - 1 {
        let mid = 0.5 * (s[i] + s[i + 1]);
        // The stencil the solver uses, and its neighbour within the same smooth segment
        // (between curvature breaks). A segment of fewer than five nodes has no
        // neighbour to compare with: refine it, unless this is a break's own bracket
        // (a smooth segment of two nodes, from the start to a reversal's bracket say,
        // is interpolated linearly and must be split too).
        let (lo_node, hi_node) = c.segment(i);
        let (i0, m, w0) = c.weights_in(i, mid);
        let i1 = if i0 > lo_node { i0 - 1 } else { i0 + 1 };
        if m < 4 || i1 + 3 > hi_node {
            if !c.is_break(i) {
                out.push((i, 2));
            }
            continue;
        }
        let w1 = lagrange_weights(&s[i1..i1 + 4], mid);
        // The profile over the interval: largest ṡ² and |s̈| (knots from s_i, or just
        // before it if none is there, to the first past s_{i+1}; both ends only move on).
        while lo < knots.len() && knots[lo].s < s[i] {
            lo += 1;
        }
        while hi < knots.len() && knots[hi].s <= s[i + 1] {
            hi += 1;
        }
        // Only the s̈ a knot has towards the interval: at a break's bracket beside it
        // the other side's is the bracket's own (at a fold, a jump of ṡ²).
        let (mut x, mut u) = (0.0f64, 0.0f64);
        let from = if knots.get(lo).is_some_and(|k| k.s == s[i]) { lo } else { lo.saturating_sub(1) };
        for k in &knots[from..hi.min(knots.len())] {
            x = x.max(k.x);
            if k.s < s[i + 1] {
                u = u.max(k.u_right.abs());
            }
            if k.s > s[i] {
                u = u.max(k.u_left.abs());
            }
        }
        let y = x.sqrt();
        // The two stencils' difference as one set of weights over five nodes.
        let j0 = i0.min(i1);
        let mut delta = [0.0; 5];
        for p in 0..4 {
            delta[i0 - j0 + p] += w0[p];
            delta[i1 - j0 + p] -= w1[p];
        }
        err.fill(0.0);
        for (arr, scale) in [(&c.a, u), (&c.b, x), (&c.c, 1.0), (&c.d, y)].into_iter().take(if viscous { 4 } else { 3 })
        {
            // The five nodes' rows side by side: one pass over the rows, which vectorises.
            let [r0, r1, r2, r3, r4]: [&[f64]; 5] = std::array::from_fn(|q| &arr[c.range(j0 + q, 0..c.k)]);
            for (j, e) in err.iter_mut().enumerate() {
                let gap = delta[0] * r0[j] + delta[1] * r1[j] + delta[2] * r2[j] + delta[3] * r3[j] + delta[4] * r4[j];
                *e += gap.abs() * scale;
            }
        }
        let (his, los) = (&c.hi[c.range(i, 0..c.k)], &c.lo[c.range(i, 0..c.k)]);
        let rows = || err.iter().zip(his.iter().zip(los)).map(|(&e, (hi, lo))| (e, hi.abs().max(lo.abs())));
        let bounded = |limit: f64| limit.is_finite() && limit > 0.0;
        // e ≤ tol·limit on every row gives every ratio ≤ 1: the divisions only where
        // some row is over (most intervals are not).
        if !rows().any(|(e, limit)| bounded(limit) && e > tol * limit) {
            continue;
        }
        let ratio = rows().fold(0.0f64, |r, (e, limit)| if bounded(limit) { r.max(e / (tol * limit)) } else { r });
        if ratio > 1.0 {
            out.push((i, (ratio.ceil() as usize).next_power_of_two().clamp(2, MOST_PARTS)));
        }
    }
    out
}

/// `d` on [`refined_grid`] of its grid, its breaks kept (the new nodes sampled).
pub fn halved(task: &Task, d: &PathDynamics, flagged: &[usize], torque_scale: f64) -> Result<PathDynamics, TaskError> {
    let parts: Vec<(usize, usize)> = flagged.iter().map(|&i| (i, 2)).collect();
    split(task, d, &parts, torque_scale)
}

/// `d` on [`refined_grid`] of its grid, each flagged interval split into its parts.
pub fn split(
    task: &Task,
    d: &PathDynamics,
    flagged: &[(usize, usize)],
    torque_scale: f64,
) -> Result<PathDynamics, TaskError> {
    task.refine(d, refined_grid(&d.s, flagged, &d.constraints.breaks), torque_scale)
}

/// `d` with nodes added at `at` (the kinks of projected rows,
/// [`crate::topp::projection::Projected::kinks`]), except inside a break's bracket;
/// `None` when none is added.
pub fn with_nodes(
    task: &Task,
    d: &PathDynamics,
    at: &[f64],
    torque_scale: f64,
) -> Option<Result<PathDynamics, TaskError>> {
    let c = &d.constraints;
    let mut grid = d.s.clone();
    grid.extend(at.iter().copied().filter(|&x| !c.is_break(c.interval(x))));
    if grid.len() == d.s.len() {
        return None;
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    Some(task.refine(d, grid, torque_scale))
}

/// The grid with every flagged interval split into its parts (equal ones) and its
/// neighbours halved at least; never the intervals in `breaks` (a curvature break's
/// bracket: the jump stays whatever its width).
pub fn refined_grid(s: &[f64], flagged: &[(usize, usize)], breaks: &[usize]) -> Vec<f64> {
    let mut parts = vec![1usize; s.len() - 1];
    for &(i, p) in flagged {
        for j in i.saturating_sub(1)..=(i + 1).min(s.len() - 2) {
            parts[j] = parts[j].max(if j == i { p } else { 2 });
        }
    }
    for &b in breaks {
        parts[b] = 1;
    }
    let mut out = Vec::with_capacity(s.len() + parts.iter().map(|p| p - 1).sum::<usize>());
    for i in 0..s.len() - 1 {
        let n = parts[i] as f64;
        out.extend((0..parts[i]).map(|p| (s[i] * (n - p as f64) + s[i + 1] * p as f64) / n));
    }
    out.push(*s.last().unwrap());
    out
}

#[cfg(test)]
mod tests {
    use super::refined_grid;

    #[test]
    fn a_flagged_interval_is_split_into_its_parts_and_its_neighbours_halved() {
        let s: Vec<f64> = (0..=8).map(f64::from).collect();
        // Interval 3 into 4, its neighbours 2 and 4 in halves; interval 6 is a break's
        // bracket: left whole, its neighbours 5 and 7 halved.
        let out = refined_grid(&s, &[(3, 4), (6, 2)], &[6]);
        let want = [0.0, 1.0, 2.0, 2.5, 3.0, 3.25, 3.5, 3.75, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 7.5, 8.0];
        assert_eq!(out, want);
    }
}
