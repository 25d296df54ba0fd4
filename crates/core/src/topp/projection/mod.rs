//! One free variable projected out of the constraint set, exactly (Fourier–Motzkin).
//!
//! With rows `lo_j ≤ r_j + e_j·λ ≤ hi_j` (r_j = a_j s̈ + b_j ṡ² + c_j + d_j ṡ), some
//! λ meets them all iff every row with e_j = 0 holds and, for every pair j < l,
//! eliminating λ from τ_j = r_j + e_j λ and τ_l = r_l + e_l λ leaves
//!
//! ```text
//!   e_j·r_l − e_l·r_j  ∈  e_j·[lo_l, hi_l] − e_l·[lo_j, hi_j]
//! ```
//!
//! (interval arithmetic). The pair's coefficients are smooth in s; its bounds are the
//! centre C = e_j·mid_l − e_l·mid_j and the half-width W = |e_j|·rad_l + |e_l|·rad_j.
//! Each pair row is written as (e_j r_l − e_l r_j − C)/W ∈ [−1, 1]: constant bounds,
//! so interpolating the row between nodes is as exact as interpolating a torque
//! (only the kink of |e| where e changes sign is not smooth). The result is an
//! ordinary constraint set without free variables: any solver takes it, the phase
//! plane with all its handling of singular points and switching.

pub mod circuits;
mod envelope;
pub mod least_norm;
mod null_vectors;
mod second_pass;

pub use circuits::{Budget, ROW_BYTES, project_many, project_many_from};
pub use least_norm::{WarmStart, least_norm, least_norm_from, least_norm_widened};

use super::ToppError;
use super::constraints::Constraints;

/// The rows of the projected set, each made of one or more original rows.
#[derive(Clone, Debug)]
pub struct Projected {
    /// The constraints without free variables.
    pub constraints: Constraints,
    /// Original rows behind each projected row, increasing: one for a row λ never
    /// enters, two for a pair (m = 1), the subset of a circuit row (m ≥ 2).
    pub rows: Vec<Vec<usize>>,
    /// Where a row's bound has a kink inside an interval, which interpolation rounds
    /// off (several free variables; empty for one): a node there, a stencil boundary
    /// ([`Constraints::kinks`]) once the kink is next to it, makes the set exact.
    pub kinks: Vec<f64>,
    /// Where a circuit row's null vector changes sign between two nodes side by side,
    /// as (the node before, s): what a projection of a refined grid keeps for the
    /// intervals it does not split (empty for one free variable).
    pub found: Vec<(usize, f64)>,
}

impl Projected {
    /// A solver error on the projected rows, in terms of the original ones: the rows
    /// behind a combination that cannot be met at rest, the first row behind one
    /// that is linear in ṡ.
    pub fn named(&self, e: ToppError) -> ToppError {
        match e {
            ToppError::InfeasibleAtRest { s, constraint, with } => {
                let other = with.map_or(&[][..], |q| self.rows[q].as_slice());
                match (self.rows[constraint].as_slice(), other) {
                    (&[only], []) => ToppError::InfeasibleAtRest { s, constraint: only, with: None },
                    (&[only], &[q]) if q != only => ToppError::InfeasibleAtRest { s, constraint: only, with: Some(q) },
                    (rows, other) => {
                        let mut all: Vec<usize> = rows.iter().chain(other).copied().collect();
                        all.sort_unstable();
                        all.dedup();
                        ToppError::InfeasibleTogether { s, constraints: all }
                    }
                }
            }
            ToppError::LinearInSpeed { s, constraint } => {
                ToppError::LinearInSpeed { s, constraint: self.rows[constraint][0] }
            }
            ToppError::NonFinite { s, constraint } => ToppError::NonFinite { s, constraint: self.rows[constraint][0] },
            other => other,
        }
    }
}

/// Projects every free variable out of `c` (m ≥ 1): [`project_one`] for one,
/// [`project_many`] for more; an error naming where it cannot.
pub fn project(c: &Constraints) -> Result<Projected, ToppError> {
    if c.m >= 2 {
        return project_many(c);
    }
    project_one(c).ok_or_else(|| {
        // Some node where the free variable enters no constraint at all.
        let i = (0..c.nodes()).find(|&i| c.e[i * c.k..(i + 1) * c.k].iter().all(|&e| e == 0.0));
        ToppError::CannotProject(format!("it enters no constraint at s = {:.6}", i.map_or(f64::NAN, |i| c.s[i])))
    })
}

/// Projects the single free variable (m = 1) out of `c`; `None` unless m = 1, and
/// `None` where λ enters some rows but, at one node, none of them (there the pair
/// rows are 0/0 and cannot stand for the rows themselves).
pub fn project_one(c: &Constraints) -> Option<Projected> {
    if c.m != 1 {
        return None;
    }
    let (k, n) = (c.k, c.nodes());
    let free = |i: usize, j: usize| c.e[i * k + j];
    let moves: Vec<bool> = (0..k).map(|j| (0..n).any(|i| free(i, j) != 0.0)).collect();
    if moves.iter().any(|&m| m) && (0..n).any(|i| (0..k).all(|j| free(i, j) == 0.0)) {
        return None;
    }
    let mut rows = Vec::new();
    for j in 0..k {
        if !moves[j] {
            rows.push((j, None));
        }
    }
    for j in 0..k {
        for l in j + 1..k {
            if moves[j] && moves[l] {
                rows.push((j, Some(l)));
            }
        }
    }
    let kp = rows.len();
    let behind = rows.iter().map(|&(j, l)| std::iter::once(j).chain(l).collect()).collect();
    let mut out = Constraints::new(c.s.clone(), vec![-1.0; kp], vec![1.0; kp]);
    (out.breaks, out.kinks, out.rough) = (c.breaks.clone(), c.kinks.clone(), true);
    for i in 0..n {
        let v = c.node(i);
        let mid = |j: usize| 0.5 * (v.hi[j] + v.lo[j]);
        let rad = |j: usize| 0.5 * (v.hi[j] - v.lo[j]);
        for (p, &(j, other)) in rows.iter().enumerate() {
            // Row j alone when λ never enters it. Where neither row of a pair feels λ
            // (another row does, and its pairs with these two stand for them), the
            // pair repeats row j.
            let (ej, el, l) = match other {
                Some(l) if free(i, j) != 0.0 || free(i, l) != 0.0 => (free(i, j), free(i, l), l),
                _ => {
                    let at = out.index(i, p);
                    out.a[at] = v.a[j];
                    out.b[at] = v.b[j];
                    out.c[at] = v.c[j];
                    out.d[at] = v.d[j];
                    out.lo[at] = v.lo[j];
                    out.hi[at] = v.hi[j];
                    continue;
                }
            };
            let w = ej.abs() * rad(l) + el.abs() * rad(j);
            let centre = ej * mid(l) - el * mid(j);
            let at = out.index(i, p);
            let comb = |x: &[f64]| (ej * x[l] - el * x[j]) / w;
            out.a[at] = comb(v.a);
            out.b[at] = comb(v.b);
            out.c[at] = comb(v.c) - centre / w;
            out.d[at] = comb(v.d);
        }
    }
    Some(Projected { constraints: out, rows: behind, kinks: Vec::new(), found: Vec::new() })
}

/// The interval of λ that keeps every row `τ_j + e_j·λ` within [lo_j, hi_j] (rows
/// with e_j = 0 ignored), given the rows' values τ without λ: (lowest, highest);
/// lowest > highest when no λ does.
pub fn free_interval(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64]) -> (f64, f64) {
    let (mut bot, mut top) = (f64::NEG_INFINITY, f64::INFINITY);
    for j in 0..tau.len() {
        if e[j] == 0.0 {
            continue;
        }
        let (p, q) = ((hi[j] - tau[j]) / e[j], (lo[j] - tau[j]) / e[j]);
        let (up, down) = if e[j] > 0.0 { (p, q) } else { (q, p) };
        top = top.min(up);
        bot = bot.max(down);
    }
    (bot, top)
}

/// The λ a plan writes: the least |λ| within [`free_interval`] (least squeezing of the
/// object); where the interval is empty (rounding between nodes), the λ whose worst
/// excess of any row, relative to the row's half-range, is least
/// (`least_excess`): the midpoint of the interval's ends would be a wild λ
/// next to where a row's e changes sign (its end there is (hi − τ)/e, e → 0).
pub fn least_free(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let (bot, top) = free_interval(tau, e, lo, hi);
    if bot <= top { 0.0f64.clamp(bot, top) } else { least_excess(tau, e, lo, hi).unwrap_or(0.5 * (bot + top)) }
}

/// The λ minimising max_j |e_j|·dist(λ, I_j)/rad_j, I_j row j's interval of λ, where
/// they have no common point. The excess of the rows a λ is above rises with λ and
/// that of the rows it is below falls: the minimum is where the two meet, at the
/// crossing of the pair (j above, l below) whose crossing is highest.
fn least_excess(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64]) -> Option<f64> {
    // Each row with λ: its interval's ends and its excess per unit λ (computed in
    // place: the plan's outputs are written without allocating).
    let row = |j: usize| {
        let (p, q) = ((hi[j] - tau[j]) / e[j], (lo[j] - tau[j]) / e[j]);
        (p.min(q), p.max(q), 2.0 * e[j].abs() / (hi[j] - lo[j]))
    };
    let with_lambda = || (0..tau.len()).filter(|&j| e[j] != 0.0 && hi[j] > lo[j]).map(row);
    let mut best: Option<(f64, f64)> = None;
    for (_, up, wu) in with_lambda() {
        for (down, _, wd) in with_lambda() {
            if down > up {
                let excess = wu * wd * (down - up) / (wu + wd);
                if best.is_none_or(|(v, _)| excess > v) {
                    best = Some((excess, (wu * up + wd * down) / (wu + wd)));
                }
            }
        }
    }
    best.map(|(_, lambda)| lambda).filter(|l| l.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topp::{accel_bounds, max_velocity};

    /// Two rows sharing λ: u + λ ∈ [−1, 1] and u − λ + x ∈ [−2, 3], plus x ≤ 4 alone.
    fn two_rows() -> Constraints {
        let mut c = Constraints::new(vec![0.0, 0.5, 1.0], vec![-1.0, -2.0, -4.0], vec![1.0, 3.0, 4.0]);
        c.m = 1;
        c.e = vec![0.0; 9];
        for i in 0..3 {
            c.a[i * 3] = 1.0;
            c.e[i * 3] = 1.0;
            c.a[i * 3 + 1] = 1.0;
            c.b[i * 3 + 1] = 1.0;
            c.e[i * 3 + 1] = -1.0;
            c.b[i * 3 + 2] = 1.0;
        }
        c
    }

    #[test]
    fn projection_gives_the_bounds_of_the_lp_over_lambda() {
        let p = project_one(&two_rows()).unwrap();
        assert_eq!(p.rows, vec![vec![2], vec![0, 1]]);
        // By hand: adding the rows eliminates λ: 2u + x ∈ [−3, 4], so at x = 1
        // u ∈ [−2, 1.5]; and the MVC is x = 4 (the third row).
        let v = p.constraints.node(1);
        let (lo, hi) = accel_bounds(&v, 1.0);
        assert!((lo + 2.0).abs() < 1e-12 && (hi - 1.5).abs() < 1e-12, "{lo} {hi}");
        assert!((max_velocity(&v).unwrap() - 4.0).abs() < 1e-12);
        // λ exists at the bounds and not beyond them.
        let (e, lo, hi) = ([1.0, -1.0], [-1.0, -2.0], [1.0, 3.0]);
        for (u, ok) in [(1.5, true), (1.5 + 1e-9, false), (-2.0, true), (-2.0 - 1e-9, false)] {
            let (bot, top) = free_interval(&[u, u + 1.0], &e, &lo, &hi);
            assert_eq!(bot <= top + 1e-15, ok, "u = {u}: [{bot}, {top}]");
        }
    }

    #[test]
    fn a_node_where_lambda_enters_no_row_is_refused_by_name() {
        use crate::topp::{PhasePlane, TimeOptimal, ToppError};
        let mut c = two_rows();
        c.e[3] = 0.0;
        c.e[4] = 0.0;
        assert!(project_one(&c).is_none());
        match PhasePlane::default().solve(&c, 0.0, 0.0) {
            Err(e @ ToppError::CannotProject(_)) => {
                let m = e.to_string();
                assert!(m.contains("at s = 0.500000") && m.contains("reachability"), "{m}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn least_free_is_zero_when_zero_will_do() {
        let (e, lo, hi) = ([1.0, -1.0], [-1.0, -2.0], [1.0, 3.0]);
        assert_eq!(least_free(&[0.5, 0.0], &e, &lo, &hi), 0.0);
        // u = 1.2 needs λ ≤ −0.2 for row 0, and row 1 (1.2 + 1 − λ ≤ 3) λ ≥ −0.8.
        assert!((least_free(&[1.2, 2.2], &e, &lo, &hi) + 0.2).abs() < 1e-12);
    }

    /// Where rounding leaves no λ at all and a row's e is almost zero (its sign changes
    /// nearby), that row's interval of λ is huge and far off: the midpoint of the
    /// intervals' ends was λ = −5.25, five times row 0's limit. The least worst excess
    /// keeps every row within its limit but the one no λ can help.
    #[test]
    fn no_lambda_left_by_rounding_is_settled_by_the_least_excess_not_a_wild_midpoint() {
        // λ ∈ [−1, 1] (row 0), [−0.5, 1.5] (row 1), and row 2 over its limit by 10⁻⁸
        // whatever λ is (e = 10⁻⁹): its interval is [−2·10⁹, −10].
        let (tau, e, lo, hi) = ([0.0, 0.5, 1.0 + 1e-8], [1.0, -1.0, 1e-9], [-1.0; 3], [1.0; 3]);
        let (bot, top) = free_interval(&tau, &e, &lo, &hi);
        assert!(bot > top, "[{bot}, {top}]");
        let lambda = least_free(&tau, &e, &lo, &hi);
        for j in 0..2 {
            let v = tau[j] + e[j] * lambda;
            assert!(v >= lo[j] - 1e-7 && v <= hi[j] + 1e-7, "λ = {lambda}: row {j} at {v}");
        }
        assert!((tau[2] + e[2] * lambda - 1.0).abs() < 1e-7, "λ = {lambda}");
    }

    /// s̈'s bounds over (u, λ) by brute force, independent of the projection (each
    /// row's x-terms already in `rest`): the
    /// feasible set is a polygon, so its extreme u is at a vertex, where two rows'
    /// bounds meet; try every pair.
    fn brute_bounds(rows: &[[f64; 5]]) -> Option<(f64, f64)> {
        // Row: [a, e, rest at x, lo, hi]: lo ≤ a u + e λ + rest ≤ hi.
        // A box |u|, |λ| ≤ 10⁶ gives an unbounded set vertices too.
        let mut lines: Vec<(f64, f64, f64)> =
            rows.iter().flat_map(|r| [(r[0], r[1], r[3] - r[2]), (r[0], r[1], r[4] - r[2])]).collect();
        lines.extend([(1.0, 0.0, 1e6), (1.0, 0.0, -1e6), (0.0, 1.0, 1e6), (0.0, 1.0, -1e6)]);
        let ok = |u: f64, l: f64| {
            rows.iter().all(|r| {
                let v = r[0] * u + r[1] * l + r[2];
                v >= r[3] - 1e-9 * (1.0 + r[3].abs()) && v <= r[4] + 1e-9 * (1.0 + r[4].abs())
            })
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (p, &(a1, e1, h1)) in lines.iter().enumerate() {
            for &(a2, e2, h2) in &lines[p + 1..] {
                let det = a1 * e2 - a2 * e1;
                if det.abs() < 1e-12 {
                    continue;
                }
                let (u, l) = ((h1 * e2 - h2 * e1) / det, (a1 * h2 - a2 * h1) / det);
                if ok(u, l) && u.abs() <= 1e6 * (1.0 + 1e-12) && l.abs() <= 1e6 * (1.0 + 1e-12) {
                    lo = lo.min(u);
                    hi = hi.max(u);
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    #[test]
    fn projected_bounds_match_brute_force_on_random_rows() {
        let mut rnd = crate::testing::uniform(0x9e3779b97f4a7c15u64);
        let (mut compared, mut empty) = (0, 0);
        for _ in 0..300 {
            let k = 2 + (rnd().abs() * 5.0) as usize;
            let mut c = Constraints::new(vec![0.0, 0.5, 1.0], vec![0.0; k], vec![0.0; k]);
            c.m = 1;
            c.e = vec![0.0; 3 * k];
            for i in 0..3 {
                for j in 0..k {
                    let at = i * k + j;
                    // Some rows without λ, some with zero inertia.
                    c.a[at] = if rnd() > 0.8 { 0.0 } else { rnd() };
                    c.b[at] = rnd();
                    c.c[at] = rnd();
                    c.e[at] = if rnd() > 0.7 { 0.0 } else { rnd() };
                    c.lo[at] = -0.7 + 0.3 * rnd();
                    c.hi[at] = 0.7 + 0.3 * rnd();
                }
            }
            let Some(p) = project_one(&c) else {
                // Refused only where λ enters no row at some node.
                assert!((0..3).any(|i| (0..k).all(|j| c.e[i * k + j] == 0.0)));
                continue;
            };
            let x = 0.5 * (rnd() + 1.0);
            let v = c.node(1);
            let rows: Vec<[f64; 5]> =
                (0..k).map(|j| [v.a[j], c.e[k + j], v.b[j] * x + v.c[j], v.lo[j], v.hi[j]]).collect();
            // Rows with a = 0 bound x alone: the projection leaves them to the MVC.
            let pv = p.constraints.node(1);
            let feasible_x = (0..p.rows.len()).all(|r| {
                pv.a[r] != 0.0 || {
                    let val = pv.b[r] * x + pv.c[r];
                    val >= pv.lo[r] - 1e-12 && val <= pv.hi[r] + 1e-12
                }
            });
            let (lo, hi) = accel_bounds(&pv, x);
            match brute_bounds(&rows) {
                // Beyond 10⁵ the box bounds u (or λ does, through it): unbounded.
                Some((blo, bhi)) if blo.abs() < 1e5 && bhi.abs() < 1e5 => {
                    assert!(feasible_x, "brute force found a point the projection's x-rows exclude");
                    let tol = 1e-7 * (1.0 + blo.abs() + bhi.abs());
                    assert!((lo - blo).abs() < tol && (hi - bhi).abs() < tol, "[{lo}, {hi}] vs [{blo}, {bhi}]");
                    compared += 1;
                }
                Some((blo, bhi)) => {
                    assert!(feasible_x, "brute force found a point the projection's x-rows exclude");
                    assert!(blo > -1e5 || lo == f64::NEG_INFINITY || lo < -1e4, "{lo} vs {blo}");
                    assert!(bhi < 1e5 || hi == f64::INFINITY || hi > 1e4, "{hi} vs {bhi}");
                }
                None => {
                    assert!(!feasible_x || lo > hi + 1e-9, "projection feasible [{lo}, {hi}] where no (u, λ) is");
                    empty += 1;
                }
            }
        }
        assert!(compared > 100 && empty > 20, "{compared} compared, {empty} empty");
    }
}
