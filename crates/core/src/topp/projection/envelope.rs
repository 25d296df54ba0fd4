//! Which rows of one node bound s̈ anywhere below its maximum velocity curve: the
//! envelopes α (least upper bound) and β (greatest lower bound), walked exactly.

use crate::topp::bounds::first_violation;
use crate::topp::constraints::View;

/// The rows that bound s̈ anywhere from rest up to the node's maximum velocity curve,
/// and those that end it. In y = ṡ each side of a row bounds s̈ by P + R·y + Q·y²
/// (R from viscous friction); α is the least of the upper sides, β the greatest of
/// the lower. Without viscous terms both are envelopes of lines in x ([`linear`]);
/// with them each is swept exactly from rest to the curve (`Sides::sweep`).
pub fn bounding(v: &View) -> Vec<usize> {
    let mut out = Vec::new();
    // Zero-inertia rows bound x alone.
    let mut y_zero = f64::INFINITY;
    for j in 0..v.a.len() {
        if v.a[j] != 0.0 {
            continue;
        }
        for (q2, q1, q0) in [(v.b[j], v.d[j], v.c[j] - v.hi[j]), (-v.b[j], -v.d[j], v.lo[j] - v.c[j])] {
            if q0 > 0.0 {
                out.push(j);
                return out;
            }
            let y = first_violation(q2, q1, q0).sqrt();
            if y < y_zero {
                (y_zero, out) = (y, vec![j]);
            }
        }
    }
    let sides = Sides::of(v);
    if v.d.iter().all(|&d| d == 0.0) {
        return linear(&sides, y_zero * y_zero, out);
    }
    // The curve's top, exactly (first violation over the pairs), then each envelope
    // swept from rest to it.
    let y_top = match crate::topp::max_velocity(v) {
        Ok(x) => x.sqrt(),
        Err(_) => {
            let (_, kb, _, ka) = sides.bounds(0.0);
            out.extend([kb, ka].into_iter().filter(|&q| q != usize::MAX));
            return out;
        }
    };
    if sides.rows.is_empty() {
        return out;
    }
    // Unbounded speed: sweep far out (there is no curve to end).
    let y_end = if y_top.is_finite() { y_top } else { 1e3 };
    for upper in [true, false] {
        sides.sweep(upper, y_end, &mut out);
    }
    if y_top.is_finite() && y_top < y_zero {
        let (_, kb, _, ka) = sides.bounds(y_top * (1.0 + 1e-9));
        out.extend([kb, ka].into_iter().filter(|&q| q != usize::MAX));
    }
    out
}

/// [`bounding`] without viscous terms, where every side is a line in x = ṡ²: α is the
/// lower envelope of the upper sides and β the upper envelope of the lower ones, each
/// built whole by the convex-hull sweep (sort by slope, keep a stack), and the curve
/// ends where they cross or at `x_zero`. Exact, and K log K instead of a pass over
/// the rows for every piece.
fn linear(sides: &Sides, x_zero: f64, mut out: Vec<usize>) -> Vec<usize> {
    if sides.rows.is_empty() {
        return out;
    }
    // Lines (slope, intercept, row): u ≤ P + Q·x above, u ≥ P + Q·x below.
    let lines = |up: bool| -> Vec<(f64, f64, usize)> {
        let f = if up { &sides.up } else { &sides.down };
        f.iter().zip(&sides.rows).map(|(s, &r)| (s[2], s[0], r)).collect()
    };
    // β = −(lower envelope of the negated lower sides).
    let (mut up, mut down) = (lines(true), lines(false).into_iter().map(|(q, p, r)| (-q, -p, r)).collect());
    prune(&mut up, &mut down, x_zero);
    let alpha = lower_envelope(up);
    let beta = lower_envelope(down);
    let value = |env: &[Piece], x: f64| {
        let k = env.partition_point(|pc| pc.from <= x).saturating_sub(1);
        (env[k].slope * x + env[k].cut, env[k].row)
    };
    let gap = |x: f64| value(&alpha, x).0 + value(&beta, x).0;
    if gap(0.0) < 0.0 {
        out.extend([value(&alpha, 0.0).1, value(&beta, 0.0).1]);
        return out;
    }
    // The first crossing at or after 0: α − β is concave, so scan the breakpoints of
    // both in order and solve on the first stretch where it turns negative.
    let mut cuts: Vec<f64> = alpha.iter().chain(&beta).map(|pc| pc.from).filter(|&x| x > 0.0 && x < x_zero).collect();
    cuts.sort_by(f64::total_cmp);
    cuts.push(x_zero);
    let (mut top, mut lo) = (x_zero, 0.0);
    for &hi in &cuts {
        if !hi.is_finite() || gap(hi) < 0.0 {
            // On (lo, hi) both envelopes are one line each: their crossing.
            let mid = if hi.is_finite() { 0.5 * (lo + hi) } else { lo + 1.0 };
            let a = alpha[alpha.partition_point(|pc| pc.from <= mid).saturating_sub(1)];
            let b = beta[beta.partition_point(|pc| pc.from <= mid).saturating_sub(1)];
            let (slope, cut) = (a.slope + b.slope, a.cut + b.cut);
            top = if slope < 0.0 { (-cut / slope).clamp(lo, hi) } else { hi };
            if top.is_finite() && top < x_zero {
                out.extend([a.row, b.row]);
            }
            break;
        }
        lo = hi;
    }
    if !top.is_finite() {
        // No velocity limit at all: every piece bounds somewhere.
        out.extend(alpha.iter().chain(&beta).map(|pc| pc.row));
        return out;
    }
    for env in [&alpha, &beta] {
        for (k, pc) in env.iter().enumerate() {
            let end = env.get(k + 1).map_or(f64::INFINITY, |n| n.from);
            if end >= 0.0 && pc.from <= top {
                out.push(pc.row);
            }
        }
    }
    out
}

/// One piece of an envelope: the line slope·x + cut of `row`, from x = `from` on.
#[derive(Clone, Copy, Debug)]
struct Piece {
    from: f64,
    slope: f64,
    cut: f64,
    row: usize,
}

/// Drops the lines that cannot be on their lower envelope anywhere from 0 to the end
/// of the curve, before the sweep sorts them (most of them, on the six-joint tasks).
/// The curve ends by `x_zero`, and by X where the least upper line at rest first meets
/// a lower one, or the greatest lower line at rest an upper one (α − β is below
/// their difference). On [0, X] each envelope is
/// below the least of two lines, the least at 0 and the least at X: a line above both
/// at 0, at X and where they cross is above the envelope all along, and the envelope
/// on [0, X], which is all that is read of it, is that of the others.
fn prune(up: &mut Vec<(f64, f64, usize)>, down: &mut Vec<(f64, f64, usize)>, x_zero: f64) {
    let at = |l: &(f64, f64, usize), x: f64| l.0 * x + l.1;
    let least = |ls: &[(f64, f64, usize)], x: f64| ls.iter().copied().min_by(|a, b| at(a, x).total_cmp(&at(b, x)));
    let (Some(a), Some(b)) = (least(up, 0.0), least(down, 0.0)) else { return };
    // Upper minus lower (the lower negated): α − β ≤ a + l for every lower l, and
    // ≤ u + b for every upper u; the first root of any of them bounds the curve.
    let root = |p: &(f64, f64, usize), q: &(f64, f64, usize)| {
        let (slope, cut) = (p.0 + q.0, p.1 + q.1);
        if slope < 0.0 && cut >= 0.0 { -cut / slope } else { f64::INFINITY }
    };
    let x_end = down.iter().map(|l| root(&a, l)).chain(up.iter().map(|u| root(u, &b))).fold(x_zero, f64::min);
    if !x_end.is_finite() {
        return;
    }
    for ls in [up, down] {
        let (Some(l0), Some(l1)) = (least(ls, 0.0), least(ls, x_end)) else { continue };
        let bound = |x: f64| at(&l0, x).min(at(&l1, x));
        let cross = if l0.0 != l1.0 { ((l1.1 - l0.1) / (l0.0 - l1.0)).clamp(0.0, x_end) } else { 0.0 };
        // Kept within rounding of the bound, on the safe side.
        let keeps = |l: &(f64, f64, usize), x: f64| at(l, x) <= bound(x) + 1e-12 * (1.0 + bound(x).abs());
        ls.retain(|l| keeps(l, 0.0) || keeps(l, x_end) || keeps(l, cross));
    }
}

/// The lower envelope (pointwise least) of the lines (slope, intercept, row), left to
/// right, by the convex-hull sweep.
fn lower_envelope(mut lines: Vec<(f64, f64, usize)>) -> Vec<Piece> {
    // Left of all crossings the steepest line is least.
    lines.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    let mut hull: Vec<Piece> = Vec::with_capacity(lines.len());
    for (slope, cut, row) in lines {
        loop {
            let Some(last) = hull.last() else {
                hull.push(Piece { from: f64::NEG_INFINITY, slope, cut, row });
                break;
            };
            if slope == last.slope {
                // Parallel: the lower one only.
                if cut < last.cut {
                    hull.pop();
                    continue;
                }
                break;
            }
            // Where the new (shallower) line comes below the last one.
            let x = (cut - last.cut) / (last.slope - slope);
            if x <= last.from {
                hull.pop();
                continue;
            }
            hull.push(Piece { from: x, slope, cut, row });
            break;
        }
    }
    hull
}

/// Each row's two sides at one node (rows with a ≠ 0), divided through once.
struct Sides {
    rows: Vec<usize>,
    up: Vec<[f64; 3]>,
    down: Vec<[f64; 3]>,
    k: usize,
}

impl Sides {
    fn of(v: &View) -> Self {
        let k = v.a.len();
        let rows: Vec<usize> = (0..k).filter(|&j| v.a[j] != 0.0).collect();
        let up = rows.iter().map(|&j| side(v, j, true)).collect();
        let down = rows.iter().map(|&j| side(v, j, false)).collect();
        Self { rows, up, down, k }
    }

    /// (α, its row, β, its row) at speed y.
    fn bounds(&self, y: f64) -> (f64, usize, f64, usize) {
        let (mut alpha, mut ka, mut beta, mut kb) = (f64::INFINITY, usize::MAX, f64::NEG_INFINITY, usize::MAX);
        for (p, (u, d)) in self.up.iter().zip(&self.down).enumerate() {
            let (vu, vd) = (eval(*u, y), eval(*d, y));
            if vu < alpha {
                (alpha, ka) = (vu, p);
            }
            if vd > beta {
                (beta, kb) = (vd, p);
            }
        }
        let row = |p: usize| if p == usize::MAX { usize::MAX } else { self.rows[p] };
        debug_assert!(self.rows.len() <= self.k);
        (alpha, row(ka), beta, row(kb))
    }

    /// The rows on one envelope over [0, y_end] (α when `upper`, else β), by a
    /// kinetic sweep: from the row that bounds at rest, the next is the one whose side
    /// first crosses the current one's (the earliest root of their difference, a
    /// quadratic in y, after which it is lower), and so on to y_end. Exact for any
    /// sides; each step is one pass over the rows.
    fn sweep(&self, upper: bool, y_end: f64, out: &mut Vec<usize>) {
        let f = if upper { &self.up } else { &self.down };
        // Both envelopes as a least: β = −(least of the negated lower sides).
        let sgn = if upper { 1.0 } else { -1.0 };
        let g = |p: usize| f[p].map(|c| c * sgn);
        // At rest: least value, then least slope, then least curvature.
        let key = |p: usize| {
            let c = g(p);
            (c[0], c[1], c[2])
        };
        let mut cur = (0..f.len())
            .min_by(|&a, &b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal))
            .expect("a row with inertia");
        let mut y = 0.0;
        for _ in 0..4 * f.len() + 4 {
            out.push(self.rows[cur]);
            let gc = g(cur);
            let (mut best, mut next) = (y_end, usize::MAX);
            for p in 0..f.len() {
                if p == cur {
                    continue;
                }
                let gp = g(p);
                let h = [gp[0] - gc[0], gp[1] - gc[1], gp[2] - gc[2]];
                if let Some(r) = first_descent(h, y, best) {
                    (best, next) = (r, p);
                }
            }
            if next == usize::MAX {
                return;
            }
            (y, cur) = (best, next);
        }
    }
}

/// The first y in (after, before) where h = h[0] + h[1] y + h[2] y² crosses zero going
/// negative (the other side comes below the current one).
fn first_descent(h: [f64; 3], after: f64, before: f64) -> Option<f64> {
    let (c0, c1, c2) = (h[0], h[1], h[2]);
    let slope = |y: f64| c1 + 2.0 * c2 * y;
    let mut roots: smallvec::SmallVec<[f64; 2]> = smallvec::SmallVec::new();
    if c2.abs() <= 1e-14 * (c1.abs() + c0.abs()) {
        if c1 != 0.0 {
            roots.push(-c0 / c1);
        }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc > 0.0 {
            let t = -0.5 * (c1 + c1.signum() * disc.sqrt());
            roots.push(t / c2);
            if t != 0.0 {
                roots.push(c0 / t);
            }
        }
    }
    // A hair past `after`: the crossing the sweep stands on is not a new one.
    let floor = after + 1e-12 * (1.0 + after.abs());
    roots.into_iter().filter(|&r| r > floor && r < before && slope(r) < 0.0).reduce(f64::min)
}

/// Row j's bound on s̈ as (P, R, Q) of P + R·y + Q·y² in y = ṡ: its upper side when
/// `upper`, else its lower one (a ≠ 0).
fn side(v: &View, j: usize, upper: bool) -> [f64; 3] {
    let a = v.a[j];
    let lim = if (a > 0.0) == upper { v.hi[j] } else { v.lo[j] };
    [(lim - v.c[j]) / a, -v.d[j] / a, -v.b[j] / a]
}

fn eval(f: [f64; 3], y: f64) -> f64 {
    f[0] + y * (f[1] + y * f[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_is_the_least_line_everywhere() {
        let mut rnd = crate::testing::uniform(0x8cb92ba72f3d8dd7u64);
        for case in 0..200 {
            let n = 1 + (rnd().abs() * 60.0) as usize;
            // Some parallel lines (slopes from a small set) and some equal ones.
            let lines: Vec<(f64, f64, usize)> =
                (0..n).map(|r| (if case % 2 == 0 { (rnd() * 4.0).round() } else { rnd() * 3.0 }, rnd(), r)).collect();
            let hull = lower_envelope(lines.clone());
            assert!(hull.windows(2).all(|w| w[0].from < w[1].from), "case {case}: pieces out of order");
            for t in 0..200 {
                let x = -5.0 + 10.0 * t as f64 / 199.0;
                let least = lines.iter().map(|l| l.0 * x + l.1).fold(f64::INFINITY, f64::min);
                let k = hull.partition_point(|pc| pc.from <= x).saturating_sub(1);
                let got = hull[k].slope * x + hull[k].cut;
                assert!((got - least).abs() < 1e-12, "case {case} x = {x}: hull {got} vs least {least}");
            }
        }
    }

    #[test]
    fn every_row_that_bounds_below_the_curve_is_found() {
        let mut rnd = crate::testing::uniform(0x1d8e4e27c47d124fu64);
        let mut checked = 0;
        for case in 0..300 {
            let k = 2 + (rnd().abs() * 80.0) as usize;
            let viscous = case % 3 == 0;
            let mut r = vec![vec![0.0; k]; 6];
            for j in 0..k {
                r[0][j] = if rnd() > 0.95 { 0.0 } else { rnd() };
                r[1][j] = rnd().abs() + 0.2 * rnd();
                r[2][j] = 0.3 * rnd();
                r[3][j] = if viscous { 0.3 * rnd() } else { 0.0 };
                r[4][j] = -1.0 - rnd().abs();
                r[5][j] = 1.0 + rnd().abs();
            }
            let v = View { a: &r[0], b: &r[1], c: &r[2], d: &r[3], lo: &r[4], hi: &r[5] };
            let Ok(top) = crate::topp::max_velocity(&v) else { continue };
            if !top.is_finite() {
                continue;
            }
            let found = bounding(&v);
            for t in 0..=400 {
                let x = top * t as f64 / 400.0 * (1.0 - 1e-9);
                let (_, kb, _, ka) = crate::topp::bounds::accel_bounds_active(&v, x);
                for q in [ka, kb] {
                    assert!(
                        q == usize::MAX || found.contains(&q),
                        "case {case} (viscous {viscous}) x = {x}: row {q} bounds, not found"
                    );
                }
            }
            checked += 1;
        }
        assert!(checked > 150, "{checked} checked");
    }
}
