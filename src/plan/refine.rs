//! Adaptive grid. The solver interpolates each torque's coefficients between grid
//! points (cubic, O(h⁴)); where they curve on a scale shorter than the grid step —
//! an arm close to a singular configuration, a tight corner — the torque between
//! nodes departs from the true one. The error is estimated at every interval's
//! midpoint by the disagreement of two interpolation stencils, weighted by the
//! profile's ṡ² and |s̈| there; intervals above the tolerance are halved and the
//! task is sampled again.

use crate::task::PathDynamics;
use crate::topp::Profile;

/// Estimated torque error per limit above which an interval is refined.
pub const TOLERANCE: f64 = 2e-6;

/// Cubic Lagrange weights over nodes `i0..i0 + 4` at s.
fn weights(s: &[f64], i0: usize, at: f64) -> [f64; 4] {
    let mut w = [1.0; 4];
    for p in 0..4 {
        for q in 0..4 {
            if p != q {
                w[p] *= (at - s[i0 + q]) / (s[i0 + p] - s[i0 + q]);
            }
        }
    }
    w
}

/// Intervals whose estimated midpoint torque error exceeds `tol` of the limit.
pub fn rough_intervals(d: &PathDynamics, profile: &Profile, tol: f64) -> Vec<usize> {
    let c = &d.constraints;
    let s = &c.s;
    let n = s.len();
    if n < 6 {
        return Vec::new();
    }
    let knots = &profile.knots;
    let mut out = Vec::new();
    for i in 0..n - 1 {
        let mid = 0.5 * (s[i] + s[i + 1]);
        // The stencil the solver uses, and its neighbour.
        let i0 = i.saturating_sub(1).min(n - 4);
        let i1 = if i0 > 0 { i0 - 1 } else { i0 + 1 };
        let (w0, w1) = (weights(s, i0, mid), weights(s, i1, mid));
        // The profile over the interval: largest ṡ² and |s̈|.
        let lo = knots.partition_point(|k| k.s < s[i]);
        let hi = knots.partition_point(|k| k.s <= s[i + 1]);
        let (mut x, mut u) = (0.0f64, 0.0f64);
        for k in &knots[lo.saturating_sub(1)..hi.min(knots.len())] {
            x = x.max(k.x);
            u = u.max(k.u_left.abs()).max(k.u_right.abs());
        }
        let y = x.sqrt();
        let gap = |arr: &[f64], k: usize| -> f64 {
            let v0: f64 = (0..4).map(|p| w0[p] * arr[(i0 + p) * c.k + k]).sum();
            let v1: f64 = (0..4).map(|p| w1[p] * arr[(i1 + p) * c.k + k]).sum();
            (v0 - v1).abs()
        };
        let rough = (0..c.k).any(|k| {
            let limit = c.hi[i * c.k + k].abs().max(c.lo[i * c.k + k].abs());
            let err = gap(&c.a, k) * u + gap(&c.b, k) * x + gap(&c.c, k) + gap(&c.d, k) * y;
            limit.is_finite() && limit > 0.0 && err > tol * limit
        });
        if rough {
            out.push(i);
        }
    }
    out
}

/// The grid with every flagged interval, and its neighbours, halved.
pub fn refined_grid(s: &[f64], flagged: &[usize]) -> Vec<f64> {
    let mut halve = vec![false; s.len() - 1];
    for &i in flagged {
        for j in i.saturating_sub(1)..=(i + 1).min(s.len() - 2) {
            halve[j] = true;
        }
    }
    let mut out = Vec::with_capacity(s.len() + 3 * flagged.len());
    for i in 0..s.len() - 1 {
        out.push(s[i]);
        if halve[i] {
            out.push(0.5 * (s[i] + s[i + 1]));
        }
    }
    out.push(*s.last().unwrap());
    out
}
