//! The profile: the lower envelope of every curve the search produced, crossings
//! between breakpoints located.

use super::*;

impl Solver<'_> {
    /// Lower envelope of all curves, with crossings between breakpoints located.
    pub(super) fn envelope(&mut self, curves: Vec<Curve>) -> Result<Profile, ToppError> {
        let mut br: Vec<f64> = curves.iter().flat_map(|c| c.s.iter().copied()).collect();
        br.sort_by(f64::total_cmp);
        br.dedup_by(|a, b| (*a - *b).abs() <= 1e-13 * (1.0 + b.abs()));
        let argmin = |s: f64, a: f64, b: f64| -> Option<usize> {
            curves
                .iter()
                .enumerate()
                .filter(|(_, c)| c.covers(a, b))
                .map(|(i, c)| (i, c.value(s)))
                // A non-finite curve value is no candidate for the profile.
                .filter(|p| p.1.is_finite())
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .map(|p| p.0)
        };
        // Pieces: (s_start, s_end, curve index).
        let mut pieces: Vec<(f64, f64, usize)> = Vec::new();
        let mut switches = Vec::new();
        for w in br.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (Some(l), Some(r)) = (argmin(a, a, b), argmin(b, a, b)) else {
                return Err(ToppError::NoSwitchPoint { from: a, to: b });
            };
            if l == r {
                pieces.push((a, b, l));
                continue;
            }
            // The two curves cross inside (a, b).
            let diff = |s: f64| curves[l].value(s) - curves[r].value(s);
            // Bisected to the last bit of s: next to rest (x = 0) a curve may be as
            // steep as 2·s̈, and 60 halvings of the window left x off there by 1e-7 of
            // the curve it meets at s̈ = 1e15.
            let (mut lo, mut hi) = (a, b);
            for _ in 0..1100 {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if diff(m) <= 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let eps = 1e-12 * (1.0 + b.abs());
            // A piece shorter than eps is dropped, except at the path's ends: there it
            // holds the boundary speed (limits that take the motion from rest within
            // 1e-13 of s, s̈ of 1e18 and more, left the plan starting on the MVC), at
            // least one ulp of s long where the ramp is shorter still.
            let (first, last) = (a == br[0], b == br[br.len() - 1]);
            let m = match 0.5 * (lo + hi) {
                // Past the crossing, where the start's curve is above the other: the
                // joint takes the lower value (below).
                m if first && m <= a => hi,
                m if last && m >= b => lo,
                m => m,
            };
            if m - a > eps || (first && m > a) {
                pieces.push((a, m, l));
            }
            let right = b - m > eps || (last && b > m);
            pieces.push((if right { m } else { a }, b, if right { r } else { l }));
        }
        // Merge runs of the same curve; record where the profile changes curve.
        let mut merged: Vec<(f64, f64, usize)> = Vec::new();
        for p in pieces {
            match merged.last_mut() {
                Some(last) if last.2 == p.2 => last.1 = p.1,
                _ => merged.push(p),
            }
        }
        let mut knots = Vec::new();
        for (idx, &(a, b, ci)) in merged.iter().enumerate() {
            let cv = &curves[ci];
            let mut ss: Vec<f64> = vec![a];
            ss.extend(cv.s.iter().copied().filter(|&s| s > a && s < b));
            ss.push(b);
            for (j, &s) in ss.iter().enumerate() {
                let x = cv.value(s).max(0.0);
                let u = self.curve_rate(cv, s, x);
                if j == 0 && idx > 0 {
                    // Joint with the previous piece: keep its left-hand acceleration
                    // (and, after a start ramp one ulp long, the lower curve's value:
                    // the ramp's own, a ulp past their crossing, is above it).
                    let k: &mut Knot = knots.last_mut().unwrap();
                    k.u_right = u;
                    if idx == 1 && s <= merged[0].0.next_up() {
                        k.x = k.x.min(x);
                    }
                    let prev = &curves[merged[idx - 1].2];
                    // A singular arc is one switching point, at its middle.
                    if prev.kind == CurveKind::Slide && prev.origin == Some(SwitchKind::Singular) {
                        continue;
                    }
                    if cv.kind == CurveKind::Slide && cv.origin == Some(SwitchKind::Singular) && cv.s.len() == 3 {
                        switches.push(SwitchPoint { s: cv.s[1], sd: cv.x[1].sqrt(), kind: SwitchKind::Singular });
                        continue;
                    }
                    let kind = if cv.kind == CurveKind::Slide || prev.kind == CurveKind::Slide {
                        SwitchKind::MvcArc
                    } else if let Some(o) =
                        cv.origin.filter(|_| (cv.s[0] - s).abs() < 1e-12 && prev.kind == CurveKind::Decel)
                    {
                        o
                    } else if let Some(o) = prev
                        .origin
                        .filter(|_| (prev.s.last().unwrap() - s).abs() < 1e-12 && cv.kind == CurveKind::Accel)
                    {
                        o
                    } else {
                        SwitchKind::Intersection
                    };
                    switches.push(SwitchPoint { s, sd: k.x.sqrt(), kind });
                    continue;
                }
                knots.push(Knot { s, x, u_left: u, u_right: u });
            }
        }
        // Across a break's bracket (a millionth of a step where the coefficients are the
        // blend of two sides) the field can jump inside, from one side's to the other's
        // (the friction of a reversing joint). Where the two nodes' s̈ then contradict
        // the change of x across the bracket (the integrator's trapezoid test), the
        // profile's s̈ there is its mean: a timing law through the nodes' own would bend
        // s̈ far outside both to cover the bracket.
        // So across a ramp at an end of the path shorter than s resolves, where the
        // curve's own s̈ would overshoot rest within its one ulp.
        let c = self.c;
        let mut brackets = Vec::new();
        for &b in &c.breaks {
            let k = knots.partition_point(|k| k.s < c.s[b]);
            if k + 1 < knots.len() && knots[k].s == c.s[b] && knots[k + 1].s == c.s[b + 1] {
                brackets.push(k);
            }
        }
        let n = knots.len();
        if n >= 2 {
            brackets.extend([0, n - 2].into_iter().filter(|&k| knots[k + 1].s <= knots[k].s.next_up()));
        }
        for k in brackets {
            let (l, r) = (&knots[k], &knots[k + 1]);
            let (dx, trap) = (r.x - l.x, (r.s - l.s) * (l.u_right + r.u_left));
            if (dx - trap).abs() > 0.25 * (dx.abs() + trap.abs()) {
                let mean = 0.5 * dx / (r.s - l.s);
                knots[k].u_right = mean;
                knots[k + 1].u_left = mean;
            }
        }
        // Honesty check: the envelope never rises above the MVC beyond the tolerance.
        for (i, &s) in c.s.iter().enumerate() {
            let k = knots.partition_point(|k| k.s < s - 1e-13);
            if let Some(kn) = knots.get(k)
                && (kn.s - s).abs() < 1e-12
                && kn.x > self.mvc[i] * (1.0 + 10.0 * self.opt.mvc_tolerance) + 1e-12
            {
                return Err(ToppError::NoSwitchPoint { from: s, to: s });
            }
        }
        Ok(Profile {
            knots,
            switches,
            mvc: self.mvc.clone(),
            method: Method::PhasePlane { curves, viscous: self.viscous },
        })
    }
}
