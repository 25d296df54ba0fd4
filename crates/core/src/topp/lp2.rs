//! Two-variable linear programs, max c·v subject to half-planes g·v ≤ h, by Seidel's
//! incremental algorithm (deterministic order: O(n²) worst case, O(n) in practice
//! here, where the previous optimum rarely violates a new constraint).
//!
//! Hand-written because the reachability solver needs thousands of them per plan
//! in well under a millisecond; a general LP crate (microlp 0.7) takes ~86 µs for
//! one of these (measured), a hundred times the budget. toppra does the same.

/// One half-plane `g·v ≤ h` in v = (u, x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    pub g: [f64; 2],
    pub h: f64,
}

impl HalfPlane {
    /// Scaled to |g| = 1 (so the feasibility tolerance is a distance). When g
    /// vanishes, `Err(holds)`: 0·v ≤ h is always true or never.
    pub fn normalised(g: [f64; 2], h: f64) -> Result<Self, bool> {
        // (Not hypot: these numbers are far from overflow, and hypot is slow.)
        let n = (g[0] * g[0] + g[1] * g[1]).sqrt();
        if n > 1e-300 && n.is_finite() {
            Ok(Self { g: [g[0] / n, g[1] / n], h: h / n })
        } else {
            // 0·v ≤ h: always true or never.
            Err(h >= 0.0)
        }
    }

    #[inline]
    pub fn slack(&self, v: [f64; 2]) -> f64 {
        self.h - self.g[0] * v[0] - self.g[1] * v[1]
    }
}

/// Violation (constraints are normalised: a distance) below which the current optimum
/// counts as meeting a constraint: rounding only. Re-solving on a line is harmless,
/// keeping a point that misses by more is not: in the reachability solver an error
/// δ in x becomes δ/(2Δ) in s̈.
#[inline]
fn tol(h: f64, v: [f64; 2]) -> f64 {
    1e-14 * (1.0 + h.abs() + v[0].abs() + v[1].abs())
}

/// Reusable state of a sequence of similar LPs: the two constraints that defined the
/// last optimum go first next time. Neighbouring stages' LPs are nearly the same, so
/// the optimum is then found at once and every other constraint is a single check
/// (Seidel's algorithm in a fixed order is O(n²) otherwise).
#[derive(Clone, Debug, Default)]
pub struct Warm {
    active: [u32; 2],
    order: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Warm {
    pub fn new() -> Self {
        Self { active: [NONE, NONE], order: Vec::new() }
    }
}

/// Maximises `c·v` over `box_` (|u| ≤ box_[0], 0 ≤ x ≤ box_[1]) and the half-planes
/// of every slice in `sets`. Returns the optimal v, or `None` when infeasible.
/// Ties are broken towards the previous optimum, so the answer is stable.
pub fn maximise(c: [f64; 2], box_: [f64; 2], sets: &[&[HalfPlane]], warm: &mut Warm) -> Option<[f64; 2]> {
    let total: usize = sets.iter().map(|s| s.len()).sum();
    let get = |mut i: usize| -> &HalfPlane {
        for s in sets {
            if i < s.len() {
                return &s[i];
            }
            i -= s.len();
        }
        unreachable!("constraint index within the sets")
    };
    let order = &mut warm.order;
    order.clear();
    for a in warm.active {
        if (a as usize) < total && !order.contains(&a) {
            order.push(a);
        }
    }
    let hinted = order.len();
    for i in 0..total as u32 {
        if !order[..hinted].contains(&i) {
            order.push(i);
        }
    }
    let pick = |lo: f64, hi: f64, cd: f64| {
        if cd > 0.0 {
            hi
        } else if cd < 0.0 {
            lo
        } else {
            0.0f64.clamp(lo, hi)
        }
    };
    let mut v = [pick(-box_[0], box_[0], c[0]), pick(0.0, box_[1], c[1])];
    let mut active = [NONE, NONE];
    for pos in 0..order.len() {
        let hp = get(order[pos] as usize);
        if hp.slack(v) < -tol(hp.h, v) {
            let (nv, bound) = on_line(c, box_, hp, v, order[..pos].iter().map(|&i| get(i as usize)))?;
            v = nv;
            active = [order[pos], bound.map_or(NONE, |b| order[b])];
        }
    }
    warm.active = active;
    Some(v)
}

/// The best point on the line `hp.g·v = hp.h` within the box and the `earlier`
/// half-planes, and which of those (by position) bounds it.
fn on_line<'a>(
    c: [f64; 2],
    box_: [f64; 2],
    hp: &HalfPlane,
    prev: [f64; 2],
    earlier: impl Iterator<Item = &'a HalfPlane>,
) -> Option<([f64; 2], Option<usize>)> {
    // The line's point nearest the origin (not the foot of `prev`, which may sit at
    // the 1e9 box and would cost ~1e-7 in every coordinate), direction along it.
    let p0 = [hp.g[0] * hp.h, hp.g[1] * hp.h];
    let d = [-hp.g[1], hp.g[0]];
    let t_prev = d[0] * prev[0] + d[1] * prev[1];
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut lo_by, mut hi_by) = (None, None);
    let mut clip = |g: [f64; 2], h: f64, by: Option<usize>| -> bool {
        let gd = g[0] * d[0] + g[1] * d[1];
        let r = h - g[0] * p0[0] - g[1] * p0[1];
        // Slack r − gd·t along the line. Nearly parallel to it, a constraint is judged
        // at the ends of the segment kept so far (finite once the box is clipped): met
        // at both, it clips nothing; missed at both, nothing is left; else it crosses
        // the segment. (Judged at the origin's foot alone, two near-duplicates of a
        // projected row 1e-13 apart in angle and 1e-11 in h, crossing within the box,
        // made a feasible stage infeasible: three arms, grasp-force limits, optimal
        // sharing.)
        if gd.abs() < 1e-13 {
            let ends = [lo, hi];
            if ends.iter().all(|t| t.is_finite()) {
                let met = ends.map(|t| r - gd * t >= -tol(h, p0));
                if met[0] == met[1] {
                    return met[0];
                }
            } else {
                return r >= -tol(h, p0);
            }
        }
        let t = r / gd;
        if gd > 0.0 {
            if t < hi {
                hi = t;
                hi_by = by;
            }
        } else if t > lo {
            lo = t;
            lo_by = by;
        }
        true
    };
    let boxes = [([1.0, 0.0], box_[0]), ([-1.0, 0.0], box_[0]), ([0.0, 1.0], box_[1]), ([0.0, -1.0], 0.0)];
    for (g, h) in boxes {
        if !clip(g, h, None) {
            return None;
        }
    }
    for (k, q) in earlier.enumerate() {
        if !clip(q.g, q.h, Some(k)) {
            return None;
        }
    }
    let scale = 1.0 + p0[0].abs() + p0[1].abs();
    let at = |t: f64| [p0[0] + t * d[0], p0[1] + t * d[1]];
    if lo > hi {
        // Empty by more than rounding: infeasible. Within rounding: the crossing point.
        if lo - hi > 1e-9 * scale {
            return None;
        }
        return Some((at(0.5 * (lo + hi)), hi_by));
    }
    let cd = c[0] * d[0] + c[1] * d[1];
    Some(if cd > 1e-15 {
        (at(hi), hi_by)
    } else if cd < -1e-15 {
        (at(lo), lo_by)
    } else {
        (at(t_prev.clamp(lo, hi)), None)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hp(g0: f64, g1: f64, h: f64) -> HalfPlane {
        HalfPlane::normalised([g0, g1], h).unwrap()
    }

    /// Brute force over the vertices of all line pairs.
    fn brute(c: [f64; 2], box_: [f64; 2], hs: &[HalfPlane]) -> Option<f64> {
        let mut all = hs.to_vec();
        all.extend([hp(1.0, 0.0, box_[0]), hp(-1.0, 0.0, box_[0]), hp(0.0, 1.0, box_[1]), hp(0.0, -1.0, 0.0)]);
        let mut best: Option<f64> = None;
        for i in 0..all.len() {
            for j in i + 1..all.len() {
                let (a, b) = (all[i], all[j]);
                let det = a.g[0] * b.g[1] - a.g[1] * b.g[0];
                if det.abs() < 1e-12 {
                    continue;
                }
                let v = [(a.h * b.g[1] - a.g[1] * b.h) / det, (a.g[0] * b.h - a.h * b.g[0]) / det];
                if all.iter().all(|q| q.slack(v) >= -1e-7) {
                    let val = c[0] * v[0] + c[1] * v[1];
                    best = Some(best.map_or(val, |b: f64| b.max(val)));
                }
            }
        }
        best
    }

    #[test]
    fn matches_brute_force_on_random_polygons() {
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % 2_000_001) as f64 / 1_000_000.0 - 1.0
        };
        let (mut feasible, mut infeasible) = (0, 0);
        // One warm state across unrelated problems: the hints must never change answers.
        let mut warm = Warm::new();
        for _ in 0..3000 {
            let n = 1 + (rnd().abs() * 12.0) as usize;
            let hs: Vec<HalfPlane> = (0..n).map(|_| hp(rnd(), rnd(), rnd() * 3.0 + 0.5)).collect();
            let c = [rnd(), rnd()];
            let box_ = [10.0, 10.0];
            let got = maximise(c, box_, &[&hs], &mut warm);
            match (got, brute(c, box_, &hs)) {
                (Some(v), Some(b)) => {
                    feasible += 1;
                    assert!(hs.iter().all(|q| q.slack(v) >= -1e-8), "optimum is infeasible");
                    assert!(
                        (c[0] * v[0] + c[1] * v[1] - b).abs() < 1e-7,
                        "value {} vs brute force {b}",
                        c[0] * v[0] + c[1] * v[1]
                    );
                }
                (None, None) => infeasible += 1,
                (g, b) => panic!("feasibility disagrees: seidel {g:?}, brute force {b:?}"),
            }
        }
        assert!(feasible > 500 && infeasible > 50, "{feasible} feasible, {infeasible} infeasible cases");
    }

    #[test]
    fn degenerate_segment_and_split_sets() {
        // x pinned to 2 by two opposite half-planes; maximise u under u + x ≤ 5.
        let a = [hp(0.0, 1.0, 2.0), hp(0.0, -1.0, -2.0)];
        let b = [hp(1.0, 1.0, 5.0)];
        let v = maximise([1.0, 0.0], [100.0, 100.0], &[&a, &b], &mut Warm::new()).unwrap();
        assert!((v[0] - 3.0).abs() < 1e-9 && (v[1] - 2.0).abs() < 1e-9, "{v:?}");
        assert!(maximise([0.0, 1.0], [100.0, 100.0], &[&a, &[hp(0.0, 1.0, 1.0)]], &mut Warm::new()).is_none());
    }
}
