//! Pointwise facts of the constraint set at one s: the acceleration bounds
//! β(s, x) ≤ s̈ ≤ α(s, x) (paper eqs. 23, 25–26 as corrected: α is the *minimum*
//! of the upper bounds H, β the *maximum* of the lower bounds L) and the maximum
//! velocity curve (the paper's LBC, eq. 24).

use super::constraints::View;

/// (β, α) at x = ṡ²; constraints with a = 0 bound x only and are left to the MVC.
#[inline]
pub fn accel_bounds(v: &View, x: f64) -> (f64, f64) {
    let (beta, _, alpha, _) = accel_bounds_active(v, x);
    (beta, alpha)
}

/// (β, index of the constraint giving β, α, index giving α) at x = ṡ² (the first
/// index of an equal bound).
pub fn accel_bounds_active(v: &View, x: f64) -> (f64, usize, f64, usize) {
    // √x whether or not a row is viscous: d·√x is then ±0, as d·0 would be.
    let y = x.max(0.0).sqrt();
    let (mut alpha, mut ka, mut beta, mut kb) = (f64::INFINITY, usize::MAX, f64::NEG_INFINITY, usize::MAX);
    // In lanes of LANES rows with selects, not a branch per row (scalar code on
    // baseline x86-64 still, but fewer instructions); a lane's best is
    // compared with the best so far, and only a better one looks up its row.
    let k = v.a.len();
    let whole = k - k % LANES;
    for start in (0..whole).step_by(LANES) {
        let (up, low) = lane_bounds(v, start, x, y);
        let u = up.iter().fold(f64::INFINITY, |m, &u| if u < m { u } else { m });
        let l = low.iter().fold(f64::NEG_INFINITY, |m, &l| if l > m { l } else { m });
        if u < alpha {
            let t = up.iter().position(|&w| w == u).unwrap_or(0);
            (alpha, ka) = (up[t], start + t);
        }
        if l > beta {
            let t = low.iter().position(|&w| w == l).unwrap_or(0);
            (beta, kb) = (low[t], start + t);
        }
    }
    for j in whole..k {
        if v.a[j] == 0.0 {
            continue;
        }
        let (up, low) = row_bounds(v.a[j], v.b[j], v.c[j], v.d[j], v.lo[j], v.hi[j], x, y);
        if up < alpha {
            alpha = up;
            ka = j;
        }
        if low > beta {
            beta = low;
            kb = j;
        }
    }
    (beta, kb, alpha, ka)
}

/// Rows per lane of [`accel_bounds_active`].
const LANES: usize = 8;

/// The upper and lower s̈ bounds of rows start.. start + LANES at x (y = √x); ±∞ for
/// a row without inertia (it bounds x only: the MVC's).
#[inline]
fn lane_bounds(v: &View, start: usize, x: f64, y: f64) -> ([f64; LANES], [f64; LANES]) {
    let r = start..start + LANES;
    let (a, b, c, d, lo, hi) =
        (&v.a[r.clone()], &v.b[r.clone()], &v.c[r.clone()], &v.d[r.clone()], &v.lo[r.clone()], &v.hi[r]);
    let (mut up, mut low) = ([0.0; LANES], [0.0; LANES]);
    for t in 0..LANES {
        let (u, l) = row_bounds(a[t], b[t], c[t], d[t], lo[t], hi[t], x, y);
        let zero = a[t] == 0.0;
        up[t] = if zero { f64::INFINITY } else { u };
        low[t] = if zero { f64::NEG_INFINITY } else { l };
    }
    (up, low)
}

/// One row's upper and lower s̈ bound at x (y = √x), a ≠ 0; which of lo, hi gives the
/// upper one (a > 0: hi) as selects, not branches.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_bounds(a: f64, b: f64, c: f64, d: f64, lo: f64, hi: f64, x: f64, y: f64) -> (f64, f64) {
    let rest = b * x + d * y + c;
    let inv = 1.0 / a;
    let positive = a > 0.0;
    let (top, bottom) = (if positive { hi } else { lo }, if positive { lo } else { hi });
    ((top - rest) * inv, (bottom - rest) * inv)
}

/// The bound on s̈ that constraint j alone gives at x: its upper bound when
/// `upper`, else its lower one (NaN for a zero-inertia constraint).
pub fn single_bound(v: &View, x: f64, j: usize, upper: bool) -> f64 {
    let a = v.a[j];
    let y = if v.d[j] != 0.0 { x.max(0.0).sqrt() } else { 0.0 };
    let rest = v.b[j] * x + v.d[j] * y + v.c[j];
    let (p, q) = ((v.hi[j] - rest) / a, (v.lo[j] - rest) / a);
    if (a > 0.0) == upper { p } else { q }
}

/// Constraints that no s̈ meets together at ṡ = 0: one without inertia (a = 0) whose
/// static term lies outside its bounds, or a pair whose bounds ask for s̈ on opposite
/// sides of a gap (each alone could be met by some s̈).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtRest {
    /// A constraint that fails.
    pub row: usize,
    /// The one it fails together with, if any.
    pub with: Option<usize>,
}

/// The maximum velocity curve at one s, as x_max = ṡ²_max: the first x > 0 where
/// some pair of bounds crosses (upper < lower) or a zero-inertia constraint breaks.
/// `Err` when even x = 0 is infeasible, naming the constraints that fail ([`AtRest`]).
///
/// Every constraint k gives one upper side `a_k u + (b_k x + d_k y + c_k − hi_k) ≤ 0` and
/// one lower side `−a_k u − (b_k x + d_k y + c_k − lo_k) ≤ 0`. For an upper side p
/// (A_p > 0) and a lower side q (A_q < 0) feasibility is, without dividing by a (so
/// zero-inertia points are exact), `A_p·R_q − A_q·R_p ≤ 0` with R = B x + D y + C:
/// a quadratic in y = ṡ, or linear in x when neither has a viscous term.
pub fn max_velocity(v: &View) -> Result<f64, AtRest> {
    max_velocity_near(v, &mut None)
}

/// [`max_velocity`] where the pair of sides that crosses first at a nearby s is
/// known: `hint` (updated to this s's pair where the walk of [`first_crossing`] ran)
/// is where that walk starts, most often its answer at once. The answer is the one
/// [`max_velocity`] gives.
pub fn max_velocity_near(v: &View, hint: &mut Option<Pair>) -> Result<f64, AtRest> {
    let x = if v.d.iter().all(|&d| d == 0.0) { max_velocity_linear(v, hint) } else { max_velocity_viscous(v) };
    // The first failure found names whichever pair came first: name the worst.
    x.map_err(|first| worst_at_rest(v).unwrap_or(first))
}

/// The constraints that fail worst at ṡ = 0: a row without inertia whose static term
/// lies outside its bounds, else the pair of rows whose bounds on s̈ leave the widest
/// gap (the lowest upper bound and the highest lower one); None if none fails.
fn worst_at_rest(v: &View) -> Option<AtRest> {
    let (mut up, mut down) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
    for p in 0..v.a.len() {
        let (a, c) = (v.a[p], v.c[p]);
        if a == 0.0 {
            if c > v.hi[p] || c < v.lo[p] {
                return Some(AtRest { row: p, with: None });
            }
            continue;
        }
        let (l, h) = ((v.lo[p] - c) / a, (v.hi[p] - c) / a);
        let (lo, hi) = if a > 0.0 { (l, h) } else { (h, l) };
        if hi < up.0 {
            up = (hi, p);
        }
        if lo > down.0 {
            down = (lo, p);
        }
    }
    (down.0 > up.0 && up.1 != down.1).then_some(AtRest { row: up.1, with: Some(down.1) })
}

/// [`max_velocity_near`] with viscous terms.
fn max_velocity_viscous(v: &View) -> Result<f64, AtRest> {
    let k = v.a.len();
    if k > VISCOUS_PAIRWISE_UP_TO
        && let Some(x) = screened_crossing(v)
    {
        return Ok(x);
    }
    let mut x_max = f64::INFINITY;
    // Condition q2·x + q1·y + q0 ≤ 0 (y = √x) must hold on [0, x_max].
    let mut check = |q2: f64, q1: f64, q0: f64, mag: f64, who: AtRest| -> Result<(), AtRest> {
        // "Feasible at rest" allows for the rounding of the terms in q0, nothing more.
        if q0 > 1e-12 * mag {
            return Err(who);
        }
        let x = first_violation(q2, q1, q0);
        if x < x_max {
            x_max = x;
        }
        Ok(())
    };
    for p in 0..k {
        let ap = v.a[p];
        if ap == 0.0 {
            // Zero inertia: the constraint bounds x directly, from both sides.
            let mag = v.c[p].abs() + v.lo[p].abs().max(v.hi[p].abs());
            let alone = AtRest { row: p, with: None };
            check(v.b[p], v.d[p], v.c[p] - v.hi[p], mag, alone)?;
            check(-v.b[p], -v.d[p], v.lo[p] - v.c[p], mag, alone)?;
            continue;
        }
        for q in 0..k {
            if q == p || v.a[q] == 0.0 {
                continue; // a bound and its own mirror never cross (lo ≤ hi)
            }
            let (q2, q1, q0, mag) = pair(v, p, q);
            check(q2, q1, q0, mag, AtRest { row: p, with: Some(q) })?;
        }
    }
    Ok(x_max)
}

/// [`max_velocity`] without viscous terms: each pair condition is linear in x. With
/// every side divided by |a| (exact at a = 0 in the limit; a = 0 itself is handled
/// apart), pair (p up, q down) reads (B⁺_p + B⁻_q)·x + (C⁺_p + C⁻_q) ≤ 0.
fn max_velocity_linear(v: &View, hint: &mut Option<Pair>) -> Result<f64, AtRest> {
    let k = v.a.len();
    // Sides divided by |a|: (B, C) of the upper side with A > 0 and of the lower with A < 0.
    let mut sides: smallvec::SmallVec<[(f64, f64, f64, f64); 64]> = smallvec::smallvec![(0.0, 0.0, 0.0, 0.0); k];
    let mut x_max = f64::INFINITY;
    for p in 0..k {
        let (a, b, c) = (v.a[p], v.b[p], v.c[p]);
        if a == 0.0 {
            // Zero inertia: the constraint bounds x directly, from both sides.
            let mag = c.abs() + v.lo[p].abs().max(v.hi[p].abs());
            for (q2, q0) in [(b, c - v.hi[p]), (-b, v.lo[p] - c)] {
                if q0 > 1e-12 * mag {
                    return Err(AtRest { row: p, with: None });
                }
                if q2 > 0.0 {
                    x_max = x_max.min(-q0.min(0.0) / q2);
                }
            }
            continue;
        }
        let inv = 1.0 / a.abs();
        let (up, dn) =
            if a > 0.0 { ((b, c - v.hi[p]), (-b, v.lo[p] - c)) } else { ((-b, v.lo[p] - c), (b, c - v.hi[p])) };
        sides[p] = (up.0 * inv, up.1 * inv, dn.0 * inv, dn.1 * inv);
    }
    let (num, den) = if k > PAIRWISE_UP_TO {
        match first_crossing(v, &sides, *hint) {
            Some((f, pair)) => {
                *hint = pair;
                f
            }
            None => pairwise_crossing(v, &sides)?,
        }
    } else {
        pairwise_crossing(v, &sides)?
    };
    if den > 0.0 {
        x_max = x_max.min(num / den);
    }
    Ok(x_max)
}

/// The feasibility condition q2·x + q1·y + q0 ≤ 0 of the upper side of p with A > 0
/// (its upper side if a_p > 0, else its lower side) and the side of q with A < 0, as
/// [`max_velocity`] describes it, and the magnitude its rest test scales by.
fn pair(v: &View, p: usize, q: usize) -> (f64, f64, f64, f64) {
    let (ap, aq) = (v.a[p], v.a[q]);
    let (bp, dp, cp) = if ap > 0.0 { (v.b[p], v.d[p], v.c[p] - v.hi[p]) } else { (-v.b[p], -v.d[p], v.lo[p] - v.c[p]) };
    let (bq, dq, cq) = if aq > 0.0 { (-v.b[q], -v.d[q], v.lo[q] - v.c[q]) } else { (v.b[q], v.d[q], v.c[q] - v.hi[q]) };
    let (a_up, a_dn) = (ap.abs(), -aq.abs());
    (a_up * bq - a_dn * bp, a_up * dq - a_dn * dp, a_up * cq - a_dn * cp, (a_up * cq).abs() + (a_dn * cp).abs())
}

/// Rows up to which [`max_velocity_linear`] compares every pair of sides (K² work); beyond,
/// [`first_crossing`] walks the envelopes (K work per step, a few steps).
const PAIRWISE_UP_TO: usize = 32;

/// Rows up to which [`max_velocity`] with viscous terms compares every pair of sides
/// (K² quadratics, each with a square root); beyond, [`screened_crossing`] solves only
/// the pairs that can fail first.
const VISCOUS_PAIRWISE_UP_TO: usize = 8;

/// Each row's sides divided by |a|: (B, C) of the upper side with A > 0, then of the
/// lower with A < 0.
type Sides = [(f64, f64, f64, f64)];

/// The smallest crossing −q0/q2 over the pairs of sides (up side of p, down side of
/// q), as a fraction (num, den) compared by cross-multiplication: one division at
/// the end, not one per pair. `Err` names a pair infeasible at rest.
fn pairwise_crossing(v: &View, sides: &Sides) -> Result<(f64, f64), AtRest> {
    let k = v.a.len();
    let (mut num, mut den) = (1.0, 0.0);
    for p in 0..k {
        if v.a[p] == 0.0 {
            continue;
        }
        let (bp, cp, _, _) = sides[p];
        for q in 0..k {
            if q == p || v.a[q] == 0.0 {
                continue; // a bound and its own mirror never cross (lo ≤ hi)
            }
            let (_, _, bq, cq) = sides[q];
            let (q2, q0) = (bp + bq, cp + cq);
            if q0 > 1e-12 * (cp.abs() + cq.abs()) {
                return Err(AtRest { row: p, with: Some(q) });
            }
            let n = -q0.min(0.0);
            if q2 > 0.0 && n * den < num * q2 {
                (num, den) = (n, q2);
            }
        }
    }
    Ok((num, den))
}

/// [`max_velocity`] with viscous terms, many rows: the same pairs, but only those that
/// can fail below a speed Y where some pair already fails (so x̄ ≤ Y²). With each side
/// divided by |a|, pair (p, q) is f_p(y) + g_q(y) ≤ 0, and it holds on [0, Y] if
/// max f_p + max g_q ≤ 0 there: a bound per side, so sorting the sides by it leaves
/// the few pairs that need their exact first violation (computed as the pairwise loop
/// does, so the answer is the same). `None` where rest is infeasible (the pairwise
/// loop names the side) or no such Y is found.
fn screened_crossing(v: &View) -> Option<f64> {
    let k = v.a.len();
    let mut x_max = f64::INFINITY;
    // Sides with A > 0 (upper) and A < 0 (lower) of the rows with inertia, each as
    // (B, D, C) of B y² + D y + C, divided by |a|.
    let (mut up, mut down, mut rows) = (Vec::with_capacity(k), Vec::with_capacity(k), Vec::with_capacity(k));
    for p in 0..k {
        let (a, b, d, c) = (v.a[p], v.b[p], v.d[p], v.c[p]);
        if a == 0.0 {
            let mag = c.abs() + v.lo[p].abs().max(v.hi[p].abs());
            for (q2, q1, q0) in [(b, d, c - v.hi[p]), (-b, -d, v.lo[p] - c)] {
                if q0 > 1e-12 * mag {
                    return None;
                }
                x_max = x_max.min(first_violation(q2, q1, q0));
            }
            continue;
        }
        let inv = 1.0 / a.abs();
        let (hi_side, lo_side) = ([b, d, c - v.hi[p]], [-b, -d, v.lo[p] - c]);
        let (u, l) = if a > 0.0 { (hi_side, lo_side) } else { (lo_side, hi_side) };
        up.push(u.map(|t| t * inv));
        down.push(l.map(|t| t * inv));
        rows.push(p);
    }
    if rows.is_empty() {
        return Some(x_max);
    }
    let val = |f: &[f64; 3], y: f64| (f[0] * y + f[1]) * y + f[2];
    let worst = |y: f64| {
        let (mut fu, mut pu, mut fd, mut pd) = (f64::NEG_INFINITY, 0, f64::NEG_INFINITY, 0);
        for (i, (u, d)) in up.iter().zip(&down).enumerate() {
            let (a, b) = (val(u, y), val(d, y));
            if a > fu {
                (fu, pu) = (a, i);
            }
            if b > fd {
                (fd, pd) = (b, i);
            }
        }
        (fu + fd, pu, pd)
    };
    // A speed where some pair fails, as low as Newton's steps on the failing pair get it.
    let mut y = x_max.sqrt().min(1.0);
    while worst(y).0 <= 0.0 {
        y *= 2.0;
        if y > 1e9 {
            return None;
        }
    }
    for _ in 0..16 {
        let (_, pu, pd) = worst(y);
        let f = [up[pu][0] + down[pd][0], up[pu][1] + down[pd][1], up[pu][2] + down[pd][2]];
        let Some(r) = largest_root_below(f, y) else { break };
        let next = r * (1.0 + 1e-9);
        if next >= y || worst(next).0 <= 0.0 {
            break;
        }
        y = next;
    }
    let top = |f: &[f64; 3]| {
        let mut m = val(f, 0.0).max(val(f, y));
        if f[0] < 0.0 {
            let vertex = -f[1] / (2.0 * f[0]);
            if vertex > 0.0 && vertex < y {
                m = m.max(val(f, vertex));
            }
        }
        m
    };
    let mu: Vec<f64> = up.iter().map(top).collect();
    let md: Vec<f64> = down.iter().map(top).collect();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&i, &j| md[j].total_cmp(&md[i]));
    for (i, &p) in rows.iter().enumerate() {
        for &jq in &order {
            // The bound is exact to rounding; a margin keeps borderline pairs in.
            if mu[i] + md[jq] <= -1e-9 * (mu[i].abs() + md[jq].abs()) {
                break;
            }
            let q = rows[jq];
            if q == p {
                continue;
            }
            let (q2, q1, q0, mag) = pair(v, p, q);
            if q0 > 1e-12 * mag {
                return None;
            }
            x_max = x_max.min(first_violation(q2, q1, q0));
        }
    }
    Some(x_max)
}

/// The largest root in (0, below) of f[0] y² + f[1] y + f[2].
fn largest_root_below(f: [f64; 3], below: f64) -> Option<f64> {
    let (a, b, c) = (f[0], f[1], f[2]);
    let roots: [f64; 2] = if a.abs() <= 1e-14 * (b.abs() + c.abs()) {
        if b == 0.0 { return None } else { [-c / b, f64::NAN] }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let t = -0.5 * (b + b.signum() * disc.sqrt());
        if t == 0.0 { [0.0, f64::NAN] } else { [t / a, c / t] }
    };
    roots.into_iter().filter(|&r| r > 0.0 && r < below).reduce(f64::max)
}

/// An upper side p and a lower side q (row indices), as [`first_crossing`] pairs them.
pub type Pair = (usize, usize);

/// [`pairwise_crossing`] by Newton's method on F(x) = max_p (B⁺_p x + C⁺_p) +
/// max_q (B⁻_q x + C⁻_q), the worst pair at x (convex, so the pairs are feasible on
/// [0, x̄] and nowhere beyond). From a pair's crossing, which is never below x̄ (every
/// pair's is at least x̄), each step goes to the crossing of the pair worst at the
/// current x: falling, and exact once the pair repeats. The walk starts from `hint`
/// where that pair crosses at all, else from the pair worst as x → ∞. Also returns
/// the pair it ended on (None if no pair crosses). `None` where rest is infeasible
/// (the pairwise pass names the side) or the walk does not settle.
fn first_crossing(v: &View, sides: &Sides, hint: Option<Pair>) -> Option<((f64, f64), Option<Pair>)> {
    // The rows with inertia (the others bound x alone: max_velocity_linear's).
    let rows: smallvec::SmallVec<[usize; 64]> = (0..v.a.len()).filter(|&p| v.a[p] != 0.0).collect();
    // The worst upper and lower sides at rest and at x, in one pass (ties at x = ∞ to
    // the larger C).
    let worst_both = |x: f64| {
        let none = (f64::NEG_INFINITY, usize::MAX);
        let (mut up0, mut dn0, mut up, mut dn) = (none, none, none, none);
        let infinite = x.is_infinite();
        for &p in &rows {
            let (bu, cu, bd, cd) = sides[p];
            if cu > up0.0 {
                up0 = (cu, p);
            }
            if cd > dn0.0 {
                dn0 = (cd, p);
            }
            let (vu, vd) = if infinite { (bu, bd) } else { (bu * x + cu, bd * x + cd) };
            if vu > up.0 || (infinite && vu == up.0 && up.1 != usize::MAX && cu > sides[up.1].1) {
                up = (vu, p);
            }
            if vd > dn.0 || (infinite && vd == dn.0 && dn.1 != usize::MAX && cd > sides[dn.1].3) {
                dn = (vd, p);
            }
        }
        ((up0.1, dn0.1), (up.1, dn.1))
    };
    let crossing = |(p, q): Pair| {
        let (q2, q0) = (sides[p].0 + sides[q].2, sides[p].1 + sides[q].3);
        (-q0.min(0.0), q2)
    };
    let hint = hint.filter(|&(p, q)| p < v.a.len() && q < v.a.len() && v.a[p] != 0.0 && v.a[q] != 0.0);
    let start = hint.map(crossing).filter(|&(_, den)| den > 0.0);
    let ((p0, q0), worst) = worst_both(match start {
        Some((num, den)) => num / den,
        None => f64::INFINITY,
    });
    if p0 == usize::MAX {
        return Some(((1.0, 0.0), None));
    }
    let (cp, cq) = (sides[p0].1, sides[q0].3);
    if cp + cq > 1e-12 * (cp.abs() + cq.abs()) {
        return None;
    }
    let (mut pair, (mut num, mut den)) = match (hint, start) {
        (Some(h), Some(f)) => (h, f),
        _ => {
            let f = crossing(worst);
            if f.1 <= 0.0 {
                return Some(((1.0, 0.0), None));
            }
            (worst, f)
        }
    };
    // From a hint the pass above has the worst pair at its crossing already.
    let mut next = start.map(|_| worst);
    for _ in 0..64 {
        let at = next.take().unwrap_or_else(|| worst_both(num / den).1);
        if at == pair {
            return Some(((num, den), Some(pair)));
        }
        let (n2, d2) = crossing(at);
        // Not lower (rounding at a tie): x is the crossing.
        if d2 <= 0.0 || n2 * den >= num * d2 {
            return Some(((num, den), Some(pair)));
        }
        (pair, num, den) = (at, n2, d2);
    }
    None
}

/// Smallest x > 0 with q2·x + q1·√x + q0 > 0, given q0 ≤ 0 (∞ if none).
pub(crate) fn first_violation(q2: f64, q1: f64, q0: f64) -> f64 {
    let q0 = q0.min(0.0);
    if q1 == 0.0 {
        // No viscous term: linear in x.
        return if q2 > 0.0 { -q0 / q2 } else { f64::INFINITY };
    }
    let y = if q2 == 0.0 {
        if q1 > 0.0 { -q0 / q1 } else { f64::INFINITY }
    } else {
        let disc = q1 * q1 - 4.0 * q2 * q0;
        if q2 > 0.0 {
            // One non-negative root; the stable form avoids cancellation.
            let sq = disc.max(0.0).sqrt();
            if q1 >= 0.0 { if q1 + sq > 0.0 { -2.0 * q0 / (q1 + sq) } else { 0.0 } } else { (-q1 + sq) / (2.0 * q2) }
        } else if disc <= 0.0 || q1 <= 0.0 {
            // Concave in y: positive somewhere only if both roots are positive.
            f64::INFINITY
        } else {
            let t = -(q1 + disc.sqrt()) / 2.0;
            (q0 / t).min(t / q2).max(0.0)
        }
    };
    y * y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screening_finds_the_pairwise_crossing_with_viscous_terms() {
        let mut rnd = crate::testing::uniform(0x9e3779b97f4a7c15u64);
        let mut screened = 0;
        for case in 0..400 {
            let k = 33 + (rnd().abs() * 90.0) as usize;
            let mut rows = vec![vec![0.0; k]; 6];
            for j in 0..k {
                rows[0][j] = if rnd() > 0.95 { 0.0 } else { rnd() };
                rows[1][j] = if case % 3 == 0 { rnd().abs() } else { rnd() };
                rows[2][j] = 0.3 * rnd();
                rows[3][j] = 0.5 * rnd();
                rows[4][j] = -1.0 - rnd().abs();
                rows[5][j] = 1.0 + rnd().abs();
            }
            let v = View { a: &rows[0], b: &rows[1], c: &rows[2], d: &rows[3], lo: &rows[4], hi: &rows[5] };
            // Every pair on its own (two rows: below the screening), the least crossing.
            let pairwise = {
                let mut x = f64::INFINITY;
                for p in 0..k {
                    for q in 0..k {
                        let idx = [p, q];
                        let sub: Vec<Vec<f64>> = rows.iter().map(|r| idx.iter().map(|&i| r[i]).collect()).collect();
                        let w = View { a: &sub[0], b: &sub[1], c: &sub[2], d: &sub[3], lo: &sub[4], hi: &sub[5] };
                        if let Ok(xx) = max_velocity(&w) {
                            x = x.min(xx);
                        }
                    }
                }
                x
            };
            let Some(x) = screened_crossing(&v) else { continue };
            screened += 1;
            assert!(x == pairwise || (x - pairwise).abs() <= 1e-12 * pairwise, "case {case}: {x} vs {pairwise}");
        }
        assert!(screened > 300, "{screened} screened");
    }

    #[test]
    fn the_envelope_walk_finds_the_pairwise_crossing() {
        let mut rnd = crate::testing::uniform(0x853c49e6748fea9bu64);
        let (mut finite, mut walked, mut hinted, mut last_pair) = (0, 0, 0, None);
        for case in 0..500 {
            let k = 33 + (rnd().abs() * 90.0) as usize;
            let mut rows = vec![vec![0.0; k]; 6];
            for j in 0..k {
                rows[0][j] = if rnd() > 0.9 { 0.0 } else { rnd() };
                rows[1][j] = if case % 3 == 0 { rnd().abs() } else { rnd() };
                rows[2][j] = 0.3 * rnd();
                rows[4][j] = -1.0 - rnd().abs();
                rows[5][j] = 1.0 + rnd().abs();
            }
            let v = View { a: &rows[0], b: &rows[1], c: &rows[2], d: &rows[3], lo: &rows[4], hi: &rows[5] };
            let mut sides = vec![(0.0, 0.0, 0.0, 0.0); k];
            for p in 0..k {
                let (a, b, c) = (v.a[p], v.b[p], v.c[p]);
                if a != 0.0 {
                    let inv = 1.0 / a.abs();
                    let (up, dn) = if a > 0.0 {
                        ((b, c - v.hi[p]), (-b, v.lo[p] - c))
                    } else {
                        ((-b, v.lo[p] - c), (b, c - v.hi[p]))
                    };
                    sides[p] = (up.0 * inv, up.1 * inv, dn.0 * inv, dn.1 * inv);
                }
            }
            let (n1, d1) = pairwise_crossing(&v, &sides).unwrap();
            let Some(((n2, d2), pair)) = first_crossing(&v, &sides, None) else { continue };
            walked += 1;
            let (x1, x2) = (n1 / d1, n2 / d2);
            assert!(x1 == x2 || (x1 - x2).abs() <= 1e-12 * x1.abs(), "case {case}: {x1} vs {x2}");
            finite += x1.is_finite() as usize;
            // Started from the answer's own pair, from any pair, from another case's
            // (whose rows may not exist here): the same crossing.
            let any = |r: f64| (r.abs() * k as f64) as usize % k;
            for hint in [pair, Some((any(rnd()), any(rnd()))), last_pair] {
                let ((n3, d3), _) = first_crossing(&v, &sides, hint).expect("the walk settles from any start");
                assert_eq!(n3 / d3, x2, "case {case}: from {hint:?}");
            }
            hinted += usize::from(pair.is_some());
            last_pair = pair;
        }
        assert!(walked == 500 && finite > 300 && hinted > 300, "{walked} walked, {finite} finite, {hinted} hinted");
    }

    #[test]
    fn lanes_give_the_bounds_and_rows_of_one_row_at_a_time() {
        // The plain loop: the first row of the least upper / greatest lower bound.
        let plain = |v: &View, x: f64| {
            let y = x.max(0.0).sqrt();
            let (mut alpha, mut ka, mut beta, mut kb) = (f64::INFINITY, usize::MAX, f64::NEG_INFINITY, usize::MAX);
            for j in 0..v.a.len() {
                if v.a[j] == 0.0 {
                    continue;
                }
                let rest = v.b[j] * x + v.d[j] * y + v.c[j];
                let (p, q) = ((v.hi[j] - rest) / v.a[j], (v.lo[j] - rest) / v.a[j]);
                let (up, low) = if v.a[j] > 0.0 { (p, q) } else { (q, p) };
                if up < alpha {
                    (alpha, ka) = (up, j);
                }
                if low > beta {
                    (beta, kb) = (low, j);
                }
            }
            (beta, kb, alpha, ka)
        };
        let mut rnd = crate::testing::uniform(0x2545f4914f6cdd1du64);
        for case in 0..2000 {
            let k = 1 + case % 41;
            let mut rows = vec![vec![0.0; k]; 6];
            for j in 0..k {
                // Powers of two make a/inverse exact, as the plain loop's division is.
                rows[0][j] = if rnd() > 0.8 { 0.0 } else { [0.5, -0.5, 1.0, -2.0, 4.0][(j + case) % 5] };
                rows[1][j] = rnd();
                rows[2][j] = 0.3 * rnd();
                rows[3][j] = if case % 2 == 0 { 0.0 } else { 0.1 * rnd() };
                rows[4][j] = -1.0 - rnd().abs();
                rows[5][j] = 1.0 + rnd().abs();
            }
            // Equal rows: ties go to the first.
            if k > 10 && case % 3 == 0 {
                for r in rows.iter_mut() {
                    r[k - 1] = r[2];
                    r[9] = r[2];
                }
            }
            let v = View { a: &rows[0], b: &rows[1], c: &rows[2], d: &rows[3], lo: &rows[4], hi: &rows[5] };
            for x in [0.0, 0.3, 2.0] {
                let (got, want) = (accel_bounds_active(&v, x), plain(&v, x));
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "case {case} (k = {k}), x = {x}");
            }
        }
    }

    #[test]
    fn first_violation_matches_brute_force() {
        let cases = [
            (1.0, 0.0, -4.0),
            (0.0, 2.0, -1.0),
            (-1.0, 5.0, -4.0),
            (-1.0, -1.0, -1.0),
            (2.0, -3.0, -1.0),
            (1.0, 3.0, 0.0),
        ];
        for (q2, q1, q0) in cases {
            let r = first_violation(q2, q1, q0).sqrt();
            let f = |y: f64| q2 * y * y + q1 * y + q0;
            // Brute force: the first y on a fine grid where f > 0.
            let mut brute = f64::INFINITY;
            let mut y = 0.0;
            while y < 20.0 {
                if f(y) > 1e-9 {
                    brute = y;
                    break;
                }
                y += 1e-4;
            }
            if brute.is_infinite() {
                assert!(r.is_infinite() || r > 20.0, "{q2} {q1} {q0}: {r}");
            } else {
                assert!((r - brute).abs() < 2e-4, "{q2} {q1} {q0}: {r} vs {brute}");
            }
        }
    }

    #[test]
    fn mvc_of_point_mass_with_drag_is_exact() {
        // |u + y| ≤ 1 and |x| ≤ 4 (a zero-inertia bound): x_max = 4.
        let (a, b, c, d) = ([1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]);
        let v = View { a: &a, b: &b, c: &c, d: &d, lo: &[-1.0, -4.0], hi: &[1.0, 4.0] };
        let x = max_velocity(&v).unwrap();
        assert!((x - 4.0).abs() < 1e-12);
        let (beta, alpha) = accel_bounds(&v, 1.0);
        assert_eq!((beta, alpha), (-2.0, 0.0));
    }

    #[test]
    fn rest_infeasible_names_the_pair_with_the_widest_gap_in_acceleration() {
        // At rest each row bounds s̈ = u: row 0 to [−1, 1], row 1 to [−4, −2], row 2
        // (a < 0) to [−11, −9]. Rows 0 and 1 already conflict (the first pair any
        // loop meets), but the widest gap is row 2's upper bound −9 below row 0's
        // lower −1; the same with viscous terms, and with as many rows again (the
        // pairwise loops' other branches).
        for (viscous, copies) in [(false, 1), (true, 1), (false, 12), (true, 4)] {
            let base = [(1.0, 0.0), (1.0, 3.0), (-1.0, -10.0)];
            let rows: Vec<(f64, f64)> = (0..copies).flat_map(|_| base).collect();
            let k = rows.len();
            let a: Vec<f64> = rows.iter().map(|r| r.0).collect();
            let c: Vec<f64> = rows.iter().map(|r| r.1).collect();
            let (b, d) = (vec![0.5; k], vec![if viscous { 0.1 } else { 0.0 }; k]);
            let (lo, hi) = (vec![-1.0; k], vec![1.0; k]);
            let v = View { a: &a, b: &b, c: &c, d: &d, lo: &lo, hi: &hi };
            let e = max_velocity(&v).unwrap_err();
            assert_eq!((e.row % 3, e.with.map(|q| q % 3)), (2, Some(0)), "viscous {viscous}, {k} rows: {e:?}");
        }
        // A row without inertia outside its bounds fails alone, whatever else fails.
        let (a, b, c, d) = ([1.0, 1.0, 0.0], [0.0; 3], [0.0, 5.0, 2.0], [0.0; 3]);
        let v = View { a: &a, b: &b, c: &c, d: &d, lo: &[-1.0; 3], hi: &[1.0; 3] };
        assert_eq!(max_velocity(&v), Err(AtRest { row: 2, with: None }));
    }
}
