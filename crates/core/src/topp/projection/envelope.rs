//! Which rows of one node bound s̈ anywhere below its maximum velocity curve: the
//! envelopes α (least upper bound) and β (greatest lower bound), walked exactly.

use crate::topp::bounds::first_violation;
use crate::topp::constraints::View;

/// Speeds per node (x from 0 to the MVC, evenly) from which the envelopes are walked
/// when rows have viscous terms (without, the two ends suffice).
pub const LEVELS: usize = 8;

/// The rows that bound s̈ anywhere from rest up to the node's maximum velocity curve,
/// and those that end it. In y = ṡ each side of a row bounds s̈ by P + R·y + Q·y²
/// (R from viscous friction); α is the least of the upper sides, β the greatest of
/// the lower. Each envelope is walked exactly: between two speeds where different
/// rows bound it, where those two cross, either they bound it (done) or a third row
/// is lower, which is kept and both halves walked again. Without viscous terms α is
/// concave in x, so a row bounding at two speeds bounds all between and the walk
/// misses nothing; with them it starts from [`LEVELS`] + 1 speeds.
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
    let gap = |y: f64| {
        let (alpha, ka, beta, kb) = sides.bounds(y);
        (alpha - beta, kb, ka)
    };
    let (g0, kb, ka) = gap(0.0);
    if g0 < 0.0 {
        out.extend([kb, ka].into_iter().filter(|&q| q != usize::MAX));
        return out;
    }
    // The top of the curve: where α and β cross (Newton on the crossing of the rows
    // bounding at the current speed, from above; exact without viscous terms), unless
    // a zero-inertia row ends it first.
    let mut y = if y_zero.is_finite() { y_zero } else { 1.0 };
    while !y_zero.is_finite() && gap(y).0 >= 0.0 && y < 1e6 {
        y *= 2.0;
    }
    let mut ending = [usize::MAX; 2];
    for _ in 0..60 {
        let (g, kb, ka) = gap(y);
        if g >= 0.0 || ka == usize::MAX || kb == usize::MAX {
            break;
        }
        ending = [ka, kb];
        match crossing(sides.side(ka, true), sides.side(kb, false), 0.0, y) {
            Some(next) if next < y * (1.0 - 1e-15) => y = next,
            _ => break,
        }
    }
    out.extend(ending);
    let top = y * (1.0 - 1e-12);
    // Concave α (convex β) needs only the ends; with viscous terms start from more.
    let n = if v.d.iter().all(|&d| d == 0.0) { 1 } else { LEVELS };
    let levels: Vec<(f64, usize, usize)> = (0..=n)
        .map(|l| {
            let y = top * (l as f64 / n as f64).sqrt();
            let (_, ka, _, kb) = sides.bounds(y);
            (y, ka, kb)
        })
        .collect();
    for upper in [true, false] {
        let pick = |l: &(f64, usize, usize)| (l.0, if upper { l.1 } else { l.2 });
        for w in levels.windows(2) {
            sides.walk(upper, pick(&w[0]), pick(&w[1]), &mut out, 0);
        }
        out.push(pick(&levels[n]).1);
    }
    out.retain(|&q| q != usize::MAX);
    out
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

    /// Row j's side (it must have a ≠ 0).
    fn side(&self, j: usize, upper: bool) -> [f64; 3] {
        let p = self.rows.binary_search(&j).expect("a row with inertia");
        if upper { self.up[p] } else { self.down[p] }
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

    /// One stretch of an envelope walk (see [`bounding`]): rows `l.1` at speed `l.0`
    /// and `r.1` at `r.0`.
    fn walk(&self, upper: bool, l: (f64, usize), r: (f64, usize), out: &mut Vec<usize>, depth: usize) {
        out.push(l.1);
        // Each split finds a new row; rounding at near-ties must not split forever.
        if l.1 == r.1 || l.1 == usize::MAX || r.1 == usize::MAX || depth > 24 || r.0 - l.0 <= 1e-12 * r.0 {
            return;
        }
        let fl = self.side(l.1, upper);
        let Some(y) = crossing(fl, self.side(r.1, upper), l.0, r.0) else { return };
        let (alpha, ka, beta, kb) = self.bounds(y);
        let (best, k) = if upper { (alpha, ka) } else { (beta, kb) };
        let own = eval(fl, y);
        let beyond =
            if upper { best < own - 1e-12 * (1.0 + own.abs()) } else { best > own + 1e-12 * (1.0 + own.abs()) };
        if beyond && k != l.1 && k != r.1 {
            self.walk(upper, l, (y, k), out, depth + 1);
            self.walk(upper, (y, k), r, out, depth + 1);
        }
    }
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

/// The largest y in (lo, hi) where sides f and g meet, if any.
fn crossing(f: [f64; 3], g: [f64; 3], lo: f64, hi: f64) -> Option<f64> {
    let (c0, c1, c2) = (f[0] - g[0], f[1] - g[1], f[2] - g[2]);
    let roots: smallvec::SmallVec<[f64; 2]> = if c2.abs() <= 1e-14 * (c1.abs() + c0.abs()) {
        if c1 == 0.0 { smallvec::SmallVec::new() } else { smallvec::smallvec![-c0 / c1] }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            smallvec::SmallVec::new()
        } else {
            // The stable pair of roots.
            let t = -0.5 * (c1 + c1.signum() * disc.sqrt());
            if t == 0.0 { smallvec::smallvec![0.0] } else { smallvec::smallvec![t / c2, c0 / t] }
        }
    };
    roots.into_iter().filter(|&y| y > lo && y < hi).reduce(f64::max)
}
