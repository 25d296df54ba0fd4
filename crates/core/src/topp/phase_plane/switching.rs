//! Switching points on the MVC: the sign changes of g(s), their kinds, and the
//! bridge that passes a zero-inertia point along its singular arc.

use super::*;

/// Half-width of a singular bridge, in grid steps. The bridge is a straight line in
/// the phase plane where the singular arc curves: the torque at its bound departs
/// from it by O(width²) inside (1 % over a whole step, campaign path 28), and the
/// curves that start at its ends take the field's stiffness next to the singular
/// point in halved steps.
const BRIDGE: f64 = 0.125;

impl Solver<'_> {
    /// g(s) = 2·u(s, x_mvc(s)) − x_mvc'(s): positive where backward curves from the
    /// MVC go under it, negative where forward ones do.
    pub(super) fn g(&mut self, s: f64) -> f64 {
        let c = self.c;
        let h = 1e-4 * (c.s[c.interval(s) + 1] - c.s[c.interval(s)]);
        let lo = (s - h).max(c.s[0]);
        let hi = (s + h).min(*c.s.last().unwrap());
        let slope = (self.mvc_at(hi) - self.mvc_at(lo)) / (hi - lo);
        let x = self.mvc_at(s);
        let u = 0.5 * (self.field_at(CurveKind::Accel, s, x) + self.field_at(CurveKind::Decel, s, x));
        2.0 * u - slope
    }

    /// Where to start a switching point's curves: the lowest MVC value nearby
    /// (at a discontinuity, the lower side).
    pub(super) fn switch_height(&mut self, s: f64) -> f64 {
        let c = self.c;
        let i = c.interval(s);
        let e = 1e-6 * (c.s[i + 1] - c.s[i]);
        let lo = (s - e).max(c.s[0]);
        let hi = (s + e).min(*c.s.last().unwrap());
        self.mvc_at(lo).min(self.mvc_at(s)).min(self.mvc_at(hi))
    }

    /// Candidate switching points in nodes [from, to]: first the refined sign changes
    /// of g, then every node (a slower but complete fallback).
    pub(super) fn candidates(&mut self, from: usize, to: usize) -> Vec<(f64, SwitchKind)> {
        let c = self.c;
        let mut out = Vec::new();
        let node_g = |sv: &Self, i: usize| -> f64 {
            *sv.g_node[i].get_or_init(|| {
                let (beta, alpha) = accel_bounds(&c.node(i), sv.mvc[i]);
                (alpha + beta) - sv.node_slope(i)
            })
        };
        let mut prev = node_g(self, from);
        for i in from + 1..=to {
            let gi = node_g(self, i);
            if prev > 0.0 && gi <= 0.0 && self.mvc[i - 1].is_finite() && self.mvc[i].is_finite() {
                let key = (i, i < to, i >= 2 && i - 2 >= from);
                let found = match self.sign_changes.get(&key) {
                    Some(&found) => found,
                    None => {
                        let found = self.sign_change(key);
                        self.sign_changes.insert(key, found);
                        found
                    }
                };
                out.push(found);
            }
            prev = gi;
        }
        // Folds: the profile passes them at their own MVC, along a singular arc.
        for i in from..=to {
            if self.is_fold(i) && self.mvc[i].is_finite() {
                out.push((c.s[i], SwitchKind::Singular));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        for i in from..=to {
            out.push((c.s[i], SwitchKind::Tangent));
        }
        out
    }

    /// The sign change of g between nodes i − 1 and i, located and classified: the
    /// node values of g see the MVC's slope over half an interval each side, so a kink
    /// of the MVC just past node i (where the active pair of constraints changes) shows
    /// between i − 1 and i. The bracket of g itself is found one interval either way,
    /// as far as `right` and `left` allow.
    fn sign_change(&mut self, (i, right, left): (usize, bool, bool)) -> (f64, SwitchKind) {
        let c = self.c;
        let (mut a, mut b) = (c.s[i - 1], c.s[i]);
        if self.g(b) > 0.0 && right {
            (a, b) = (c.s[i], c.s[i + 1]);
        } else if self.g(a) <= 0.0 && left {
            (a, b) = (c.s[i - 2], c.s[i - 1]);
        }
        for _ in 0..40 {
            let m = 0.5 * (a + b);
            if self.g(m) > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        // Classified on the interval that holds it (the bracket may have moved).
        let sigma = 0.5 * (a + b);
        let at = c.interval(sigma);
        (sigma, self.classify(at, at + 1))
    }

    /// A zero-inertia point first (the MVC kinks there, which on a coarse grid can
    /// look like a jump between the nodes), then a jump of the MVC, else a tangent.
    pub(super) fn classify(&self, i: usize, j: usize) -> SwitchKind {
        let c = self.c;
        let (xi, xj) = (self.mvc[i], self.mvc[j]);
        let jump = (xi - xj).abs() > 0.1 * xi.max(xj);
        let (vi, vj) = (c.node(i), c.node(j));
        let x = xi.min(xj);
        for k in 0..c.k {
            if vi.a[k] * vj.a[k] <= 0.0 {
                // A sign change of a_k matters when constraint k is near its bound here.
                let rest = vi.b[k] * x + vi.d[k] * x.sqrt() + vi.c[k];
                let span = vi.hi[k] - vi.lo[k];
                if (rest - vi.hi[k]).abs() < 0.05 * span || (rest - vi.lo[k]).abs() < 0.05 * span {
                    return SwitchKind::Singular;
                }
            }
        }
        if jump { SwitchKind::Discontinuity } else { SwitchKind::Tangent }
    }

    /// The singular arc through a zero-inertia point (σ, x*): the constraint k whose
    /// inertia a_k changes sign there stays at its bound, so differentiating
    /// a·u + b·x + c + d·√x along x' = 2u at a = 0 gives the only admissible s̈:
    /// u* = −(b′x + c′ + d′√x) / (a′ + 2b + d/√x). Returned as a three-point curve
    /// (σ − h, σ, σ + h), h = [`BRIDGE`] of the grid step (within the smooth segment
    /// that holds σ), with constant u*, when the
    /// torques allow u* at both ends; at
    /// an end of the grid (a fold there) only its inner half, two points.
    pub(super) fn singular_bridge(&mut self, sigma: f64, x_star: f64) -> Option<Curve> {
        let c = self.c;
        let i = c.interval(sigma);
        // Within the smooth segment that holds σ: across a break's bracket beside it
        // (a joint reversal 0.02 of a step away) the line would meet the other side's
        // field (tests/phase_plane.rs, a_singular_point_beside_a_reversal_keeps_to_its_side).
        let (lo, hi) = c.segment(i);
        let room = [sigma - c.s[lo], c.s[hi] - sigma].into_iter().filter(|&d| d > 0.0).fold(f64::INFINITY, f64::min);
        let h = (BRIDGE * (c.s[i + 1] - c.s[i])).min(room);
        let (first, last) = (c.s[0], *c.s.last().unwrap());
        let (s_b, s_f) = (sigma - h, sigma + h);
        let inside = |v: f64| v >= first && v <= last;
        if !(inside(s_b) || inside(s_f)) || (!inside(s_b) && sigma != first) || (!inside(s_f) && sigma != last) {
            return None;
        }
        let e = 1e-3 * h;
        let (mut p, mut pl, mut pr) = (Point::default(), Point::default(), Point::default());
        c.interpolate(sigma, &mut p);
        c.interpolate(sigma - e, &mut pl);
        c.interpolate(sigma + e, &mut pr);
        let y = x_star.sqrt();
        // The row nearest zero inertia among those at a bound here.
        let k = (0..c.k)
            .filter(|&k| {
                let rest = p.b[k] * x_star + p.c[k] + p.d[k] * y;
                let span = p.hi[k] - p.lo[k];
                (rest - p.hi[k]).abs() < 1e-3 * span || (rest - p.lo[k]).abs() < 1e-3 * span
            })
            // Distance (in s) to where a_k vanishes: |a| / |a′| up to a common factor.
            .min_by(|&j, &k| {
                let gap = |k: usize| p.a[k].abs() / (pr.a[k] - pl.a[k]).abs().max(1e-300);
                gap(j).total_cmp(&gap(k))
            })?;
        let der = |l: &[f64], r: &[f64]| (r[k] - l[k]) / (2.0 * e);
        let (da, db, dc, dd) = (der(&pl.a, &pr.a), der(&pl.b, &pr.b), der(&pl.c, &pr.c), der(&pl.d, &pr.d));
        let den = da + 2.0 * p.b[k] + if y > 0.0 { p.d[k] / y } else { 0.0 };
        let u = -(db * x_star + dc + dd * y) / den;
        if !u.is_finite() {
            return None;
        }
        let (x_b, x_f) = (x_star - 2.0 * u * h, x_star + 2.0 * u * h);
        // The bridge's ends must keep every row within its bounds. Judged on the rows
        // themselves, to a millionth of each one's range: next to the singular point
        // a_k is small, so a u* a little outside [β, α] there (the line misses the
        // curving arc by O(h²)) moves the torque by almost nothing.
        for (sv, xv) in [(s_b, x_b), (s_f, x_f)].into_iter().filter(|p| inside(p.0)) {
            if !(xv > 0.0) {
                return None;
            }
            c.interpolate(sv, &mut p);
            let yv = xv.sqrt();
            let within = (0..c.k).all(|j| {
                let v = p.a[j] * u + p.b[j] * xv + p.c[j] + p.d[j] * yv;
                let tol = 1e-6 * (p.hi[j] - p.lo[j]);
                v <= p.hi[j] + tol && v >= p.lo[j] - tol
            });
            if !within {
                return None;
            }
        }
        let pts: Vec<(f64, f64)> =
            [(s_b, x_b), (sigma, x_star), (s_f, x_f)].into_iter().filter(|p| inside(p.0)).collect();
        Some(Curve {
            kind: CurveKind::Slide,
            s: pts.iter().map(|p| p.0).collect(),
            x: pts.iter().map(|p| p.1).collect(),
            u: vec![u; pts.len()],
            origin: Some(SwitchKind::Singular),
        })
    }

    /// s̈ of a curve at s: its own field, or along the MVC the slope of its Hermite.
    pub(super) fn curve_rate(&mut self, cv: &Curve, s: f64, x: f64) -> f64 {
        if let Ok(i) = cv.s.binary_search_by(|v| v.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)) {
            return cv.u[i];
        }
        match cv.kind {
            CurveKind::Slide => match cv.s.iter().position(|&v| v == s) {
                Some(i) => cv.u[i],
                None => {
                    let e = 1e-7 * (cv.s[cv.s.len() - 1] - cv.s[0]);
                    let (a, b) = ((s - e).max(cv.s[0]), (s + e).min(cv.s[cv.s.len() - 1]));
                    0.5 * (cv.value(b) - cv.value(a)) / (b - a)
                }
            },
            kind => self.field_at(kind, s, x),
        }
    }
}
