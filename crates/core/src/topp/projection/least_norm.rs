//! The internal forces a plan writes with several of them: the least-norm λ ∈ Rᵐ with
//! every row `lo_j ≤ τ_j + e_jᵀλ ≤ hi_j`, a strictly convex QP (unique, and so
//! continuous along the motion: no jumps between LP vertices). Solved by the dual
//! active-set method of Goldfarb & Idnani (1983), which with the identity Hessian
//! starts at λ = 0 and adds the most violated side until none is: exact in a few
//! steps for the dozen rows of two arms, and it needs no feasible start. Hand-written
//! because it runs at every output sample and check point (thousands per plan), where a
//! general QP or LP crate's set-up alone costs more than the solve.

/// A vector of the m internal forces, on the stack up to 12 (three arms, rigid grasps):
/// the solve runs at every check point and allocates nothing.
type Small = smallvec::SmallVec<[f64; 12]>;

/// One value per row, on the stack up to 64 rows.
type Rows = smallvec::SmallVec<[f64; 64]>;

/// The most active-set changes before giving up (each adds or drops one side).
const MAX_STEPS: usize = 200;

/// The sides active at the last solution, where the next solve starts (its nearby
/// problem usually has the same): along a motion a solve then takes one step, not one
/// per active side. Only a start: the QP's solution is unique, and the same from any.
#[derive(Clone, Debug, Default)]
pub struct WarmStart(smallvec::SmallVec<[usize; 16]>);

/// λ of least Euclidean norm with `lo ≤ τ + E·λ ≤ hi` (E row-major, k × m) into `out`;
/// `false` (and `out` unspecified) when there is none.
pub fn least_norm(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64], out: &mut [f64]) -> bool {
    least_norm_from(tau, e, lo, hi, out, &mut WarmStart::default())
}

/// [`least_norm`] started from the sides `warm` holds where they still make a start
/// of the dual method (independent normals, multipliers ≥ 0), else from λ = 0; `warm`
/// is left holding this solution's sides (as it was where there is none).
pub fn least_norm_from(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64], out: &mut [f64], warm: &mut WarmStart) -> bool {
    match out.len() {
        3 => solve::<3>(tau, e, lo, hi, out, warm),
        6 => solve::<6>(tau, e, lo, hi, out, warm),
        _ => solve::<0>(tau, e, lo, hi, out, warm),
    }
}

/// [`least_norm_from`] for m = M forces, or any m with M = 0 (as [`Basis::build_n`]).
fn solve<const M: usize>(
    tau: &[f64],
    e: &[f64],
    lo: &[f64],
    hi: &[f64],
    out: &mut [f64],
    warm: &mut WarmStart,
) -> bool {
    let (k, m) = (tau.len(), if M == 0 { out.len() } else { M });
    // Sides nᵀλ ≥ b with unit n: the lower side of row j is (e_j, lo_j − τ_j), the
    // upper (−e_j, τ_j − hi_j), both divided by |e_j|. Rows λ does not enter are skipped.
    let mut norm = Rows::new();
    let mut scale = 0.0f64;
    for j in 0..k {
        let ej = &e[j * m..(j + 1) * m];
        norm.push(ej.iter().map(|v| v * v).sum::<f64>().sqrt());
        scale = scale.max((hi[j] - tau[j]).abs()).max((lo[j] - tau[j]).abs());
    }
    let norm = &norm[..];
    let tol = 1e-13 * scale.max(f64::MIN_POSITIVE);
    // Side p is row p / 2's lower side when p is even, its upper side when odd.
    let lower = |p: usize| p.is_multiple_of(2);
    let normal = |p: usize, out: &mut [f64]| {
        let j = p / 2;
        let f = if lower(p) { 1.0 } else { -1.0 } / norm[j];
        for t in 0..m {
            out[t] = f * e[j * m + t];
        }
    };
    let bound = |p: usize| {
        let j = p / 2;
        if lower(p) { (lo[j] - tau[j]) / norm[j] } else { (tau[j] - hi[j]) / norm[j] }
    };
    let slack = |p: usize, x: &[f64]| {
        let j = p / 2;
        let ex: f64 = (0..m).map(|t| e[j * m + t] * x[t]).sum::<f64>() / norm[j];
        (if lower(p) { ex } else { -ex }) - bound(p)
    };
    let x = out;
    x.iter_mut().for_each(|v| *v = 0.0);
    let mut active: smallvec::SmallVec<[usize; 16]> = smallvec::SmallVec::new();
    let mut mult: smallvec::SmallVec<[f64; 16]> = smallvec::SmallVec::new();
    let mut np = Small::from_elem(0.0, m);
    let mut z = Small::from_elem(0.0, m);
    let mut basis = Basis::new(m);
    // Kept where this solve fails: the widened problems that follow start from it.
    let sides = warm.0.clone();
    if !sides.is_empty() && sides.len() <= m && sides.iter().all(|&p| p < 2 * k && norm[p / 2] > 0.0) {
        basis.build(&sides, &normal);
        let b: smallvec::SmallVec<[f64; 16]> = sides.iter().map(|&p| bound(p)).collect();
        if let Some(u) = basis.least_norm_on(&b, x) {
            if u.iter().all(|&v| v >= 0.0) {
                (active, mult) = (sides, u);
            } else {
                x.iter_mut().for_each(|v| *v = 0.0);
            }
        }
    }
    for _ in 0..MAX_STEPS {
        // The most violated side (each row's value once for both its sides).
        let (mut p, mut worst) = (usize::MAX, -tol);
        for j in (0..k).filter(|&j| norm[j] > 0.0) {
            let ex: f64 = (0..m).map(|t| e[j * m + t] * x[t]).sum::<f64>() / norm[j];
            for (side, sl) in [(2 * j, ex - bound(2 * j)), (2 * j + 1, -ex - bound(2 * j + 1))] {
                if sl < worst {
                    (p, worst) = (side, sl);
                }
            }
        }
        if p == usize::MAX {
            warm.0 = active;
            return true;
        }
        normal(p, &mut np);
        let mut u_p = 0.0;
        loop {
            basis.build(&active, &normal);
            // Primal step direction z (n_p without its part in the active normals) and
            // the change r of the active multipliers.
            let r = basis.split(&np, &mut z);
            let zn: f64 = z.iter().zip(&np).map(|(a, b)| a * b).sum();
            let full = if zn > 1e-12 { -slack(p, x) / zn } else { f64::INFINITY };
            let (mut part, mut drop) = (f64::INFINITY, usize::MAX);
            for (q, &rq) in r.iter().enumerate() {
                if rq > 1e-14 && mult[q] / rq < part {
                    (part, drop) = (mult[q] / rq, q);
                }
            }
            let t = full.min(part);
            if !t.is_finite() {
                return false;
            }
            if full.is_finite() {
                for (xi, zi) in x.iter_mut().zip(&z) {
                    *xi += t * zi;
                }
            }
            for (mq, rq) in mult.iter_mut().zip(&r) {
                *mq -= t * rq;
            }
            u_p += t;
            if t == full {
                active.push(p);
                mult.push(u_p);
                break;
            }
            active.remove(drop);
            mult.remove(drop);
        }
    }
    false
}

/// An orthonormal basis Q of the active sides' normals N = Q·R (modified Gram–Schmidt,
/// twice for accuracy), rebuilt at each change: m ≤ 12, so cheaper than updating it.
struct Basis {
    m: usize,
    q: smallvec::SmallVec<[f64; 144]>,
    r: smallvec::SmallVec<[f64; 144]>,
    cols: usize,
}

impl Basis {
    fn new(m: usize) -> Self {
        Self { m, q: smallvec::SmallVec::from_elem(0.0, m * m), r: smallvec::SmallVec::from_elem(0.0, m * m), cols: 0 }
    }

    fn build(&mut self, active: &[usize], normal: &impl Fn(usize, &mut [f64])) {
        match self.m {
            3 => self.build_n::<3>(active, normal),
            6 => self.build_n::<6>(active, normal),
            _ => self.build_n::<0>(active, normal),
        }
    }

    /// [`Basis::build`] for m = M, or for any m with M = 0: a constant M makes every
    /// loop's length one (the compiler unrolls them), the same sums in the same order.
    fn build_n<const M: usize>(&mut self, active: &[usize], normal: &impl Fn(usize, &mut [f64])) {
        let m = if M == 0 { self.m } else { M };
        self.cols = active.len();
        // Plain slices in the loops (a SmallVec checks where its data is at every index).
        let (q, r) = (&mut self.q[..], &mut self.r[..]);
        r.iter_mut().for_each(|v| *v = 0.0);
        // On the stack up to 12 forces (three arms, rigid grasps).
        let (mut buf, mut heap) = ([0.0; 12], Vec::new());
        let v: &mut [f64] = if m <= buf.len() {
            &mut buf[..m]
        } else {
            heap.resize(m, 0.0);
            &mut heap
        };
        for (c, &p) in active.iter().enumerate() {
            normal(p, v);
            for _ in 0..2 {
                for prev in 0..c {
                    let qp = &q[prev * m..(prev + 1) * m];
                    let h: f64 = qp.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                    r[prev * m + c] += h;
                    for t in 0..m {
                        v[t] -= h * qp[t];
                    }
                }
            }
            let len = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            r[c * m + c] = len;
            for t in 0..m {
                q[c * m + t] = if len > 0.0 { v[t] / len } else { 0.0 };
            }
        }
    }

    /// The least-norm x with Nᵀx = b (N = Q·R: x = Q·w, Rᵀw = b) into `x`, and its
    /// multipliers u (x = N·u, R·u = w); `None` (x untouched) if N is rank-deficient.
    fn least_norm_on(&self, b: &[f64], x: &mut [f64]) -> Option<smallvec::SmallVec<[f64; 16]>> {
        let (m, n) = (self.m, self.cols);
        let (q, r) = (&self.q[..], &self.r[..]);
        let diag = |c: usize| r[c * m + c];
        let big = (0..n).map(diag).fold(0.0f64, f64::max);
        if (0..n).any(|c| !(diag(c) > 1e-9 * big)) {
            return None;
        }
        let mut w = smallvec::SmallVec::<[f64; 16]>::from_elem(0.0, n);
        for c in 0..n {
            let acc: f64 = b[c] - (0..c).map(|c2| r[c2 * m + c] * w[c2]).sum::<f64>();
            w[c] = acc / diag(c);
        }
        let u = self.back_substitute(&w);
        x.iter_mut().for_each(|v| *v = 0.0);
        for (c, wc) in w.iter().enumerate() {
            for t in 0..m {
                x[t] += wc * q[c * m + t];
            }
        }
        Some(u)
    }

    /// z = n − Q·Qᵀn (the part of n no active normal holds) and r with N·r = Q·Qᵀn.
    fn split(&self, n: &[f64], z: &mut [f64]) -> smallvec::SmallVec<[f64; 16]> {
        let (m, q) = (self.m, &self.q[..]);
        z.copy_from_slice(n);
        let mut d = smallvec::SmallVec::<[f64; 16]>::from_elem(0.0, self.cols);
        for _ in 0..2 {
            for c in 0..self.cols {
                let qc = &q[c * m..(c + 1) * m];
                let h: f64 = qc.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
                d[c] += h;
                for t in 0..m {
                    z[t] -= h * qc[t];
                }
            }
        }
        self.back_substitute(&d)
    }

    /// r with R·r = d (R upper triangular), by back-substitution; 0 where R's diagonal
    /// is (a dependent normal).
    fn back_substitute(&self, d: &[f64]) -> smallvec::SmallVec<[f64; 16]> {
        let (m, rr) = (self.m, &self.r[..]);
        let mut r = smallvec::SmallVec::<[f64; 16]>::from_slice(d);
        for c in (0..self.cols).rev() {
            let mut acc = d[c];
            for c2 in c + 1..self.cols {
                acc -= rr[c * m + c2] * r[c2];
            }
            let diag = rr[c * m + c];
            r[c] = if diag > 0.0 { acc / diag } else { 0.0 };
        }
        r
    }
}

/// [`least_norm`], and where no λ meets the rows (rounding, or the timing law between
/// knots a hair outside the field), the one of the least uniform widening of every
/// row's bounds (by a fraction of its range) that lets one: first 10⁻⁹ (rounding, the
/// common case), else doubled until one fits and bisected to 1 % of itself. The excess
/// is spread over the rows that cause it.
/// Starts from `warm` ([`least_norm_from`]).
pub fn least_norm_widened(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64], out: &mut [f64], warm: &mut WarmStart) {
    if least_norm_from(tau, e, lo, hi, out, warm) {
        return;
    }
    let (mut l2, mut h2): (Rows, Rows) = (lo.into(), hi.into());
    let mut fits = |grow: f64, out: &mut [f64]| {
        for j in 0..tau.len() {
            let w = (hi[j] - lo[j]).max(f64::MIN_POSITIVE);
            (l2[j], h2[j]) = (lo[j] - grow * w, hi[j] + grow * w);
        }
        least_norm_from(tau, e, &l2, &h2, out, warm)
    };
    let mut top = 1e-9;
    if fits(top, out) {
        return;
    }
    while !fits(top, out) {
        top *= 2.0;
        if top > 1e3 {
            out.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
    }
    let mut bot = 0.5 * top;
    while top - bot > 0.01 * top {
        let mid = 0.5 * (bot + top);
        if fits(mid, out) { top = mid } else { bot = mid }
    }
    fits(top, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::uniform as rng;

    /// The KKT conditions of min ½|λ|² on the sides, checked independently: feasible,
    /// and λ = Σ μ_p n_p with μ ≥ 0 on sides that are tight (found by non-negative
    /// least squares over the tight sides, by brute force over their subsets).
    fn is_optimal(tau: &[f64], e: &[f64], lo: &[f64], hi: &[f64], x: &[f64]) -> bool {
        let (k, m) = (tau.len(), x.len());
        let mut tight = Vec::new();
        for j in 0..k {
            let v = tau[j] + (0..m).map(|t| e[j * m + t] * x[t]).sum::<f64>();
            let tol = 1e-9 * (1.0 + hi[j].abs() + lo[j].abs());
            if v < lo[j] - tol || v > hi[j] + tol {
                return false;
            }
            if (v - lo[j]).abs() < tol {
                tight.push((j, 1.0));
            }
            if (v - hi[j]).abs() < tol {
                tight.push((j, -1.0));
            }
        }
        // Some subset of the tight sides, with μ ≥ 0, gives λ exactly.
        let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        (0..1u32 << tight.len()).any(|mask| {
            let cols: Vec<_> = tight.iter().enumerate().filter(|(b, _)| mask >> b & 1 == 1).map(|(_, t)| *t).collect();
            let a = nalgebra::DMatrix::from_fn(m, cols.len(), |t, c| cols[c].1 * e[cols[c].0 * m + t]);
            let b = nalgebra::DVector::from_column_slice(x);
            if cols.is_empty() {
                return xn < 1e-9;
            }
            let svd = a.clone().svd(true, true);
            let Ok(mu) = svd.solve(&b, 1e-12) else { return false };
            mu.iter().all(|&v| v >= -1e-9) && (a * mu - b).norm() < 1e-7 * (1.0 + xn)
        })
    }

    #[test]
    fn least_norm_meets_the_optimality_conditions_on_random_rows() {
        let mut rnd = rng(0x2545f4914f6cdd1d);
        let (mut solved, mut none) = (0, 0);
        for case in 0..450 {
            // The sizes with their own loops (3, 6), the general ones, and beyond the
            // stack buffers (13).
            let m = [1, 2, 3, 4, 5, 6, 7, 12, 13][case % 9];
            let k = m + 1 + (rnd().abs() * 8.0) as usize;
            let e: Vec<f64> = (0..k * m).map(|_| rnd()).collect();
            let tau: Vec<f64> = (0..k).map(|_| 2.0 * rnd()).collect();
            let lo: Vec<f64> = (0..k).map(|_| -0.5 - rnd().abs()).collect();
            let hi: Vec<f64> = (0..k).map(|_| 0.5 + rnd().abs()).collect();
            let mut x = vec![0.0; m];
            if least_norm(&tau, &e, &lo, &hi, &mut x) {
                assert!(is_optimal(&tau, &e, &lo, &hi, &x), "case {case}: {x:?}");
                solved += 1;
            } else {
                // Infeasible: an LP (microlp) finds no λ either.
                let mut lp = microlp::Problem::new(microlp::OptimizationDirection::Minimize);
                let vars: Vec<_> = (0..m).map(|_| lp.add_var(0.0, (-1e6, 1e6))).collect();
                for j in 0..k {
                    let row: Vec<_> = (0..m).map(|t| (vars[t], e[j * m + t])).collect();
                    lp.add_constraint(&row[..], microlp::ComparisonOp::Le, hi[j] - tau[j] + 1e-9);
                    lp.add_constraint(&row[..], microlp::ComparisonOp::Ge, lo[j] - tau[j] - 1e-9);
                }
                assert!(lp.solve().is_err(), "case {case}: an LP finds a λ");
                none += 1;
            }
        }
        assert!(solved > 100 && none > 20, "{solved} solved, {none} infeasible");
    }

    #[test]
    fn a_warm_start_gives_the_cold_solution_along_a_drifting_problem() {
        // τ drifting in small steps, as along a motion, and now and then jumping (a
        // start whose multipliers turn negative, or sides no longer feasible): from
        // the last sides the solve finds what it finds from λ = 0. Where there is no λ,
        // the sides stay for the next (the widened retries start from them).
        let mut rnd = rng(0x94d049bb133111eb);
        let (mut warm_used, mut compared, mut kept) = (0, 0, 0);
        for case in 0..40 {
            let m = 2 + case % 5;
            let k = m + 3 + case % 4;
            let e: Vec<f64> = (0..k * m).map(|_| rnd()).collect();
            let lo: Vec<f64> = (0..k).map(|_| -0.5 - rnd().abs()).collect();
            let hi: Vec<f64> = (0..k).map(|_| 0.5 + rnd().abs()).collect();
            let mut tau: Vec<f64> = (0..k).map(|_| 1.5 * rnd()).collect();
            let mut warm = WarmStart::default();
            for step in 0..60 {
                let jump = if step % 20 == 19 { 1.0 } else { 0.02 };
                tau.iter_mut().for_each(|t| *t += jump * rnd());
                let (mut cold, mut hot) = (vec![0.0; m], vec![0.0; m]);
                warm_used += usize::from(!warm.0.is_empty());
                let ok = least_norm(&tau, &e, &lo, &hi, &mut cold);
                let before = warm.0.clone();
                assert_eq!(least_norm_from(&tau, &e, &lo, &hi, &mut hot, &mut warm), ok, "case {case} step {step}");
                if !ok && !before.is_empty() {
                    assert_eq!(warm.0, before, "case {case} step {step}: the sides of a failed solve");
                    kept += 1;
                }
                if ok {
                    let d = cold.iter().zip(&hot).fold(0.0f64, |s, (a, b)| s.max((a - b).abs()));
                    assert!(d < 1e-10, "case {case} step {step}: {cold:?} vs {hot:?}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 500 && warm_used > 500 && kept > 20, "{compared} compared, {warm_used} warm, {kept} kept");
    }

    #[test]
    fn a_point_polytope_is_found() {
        // λ₁ + λ₂ ∈ [1, 1], λ₁ − λ₂ ∈ [0, 3], λ₁ ∈ [0.5, 2], 2λ₁ − λ₂ ∈ [0.5, 0.5]: only (0.5, 0.5).
        let e = [1.0, 1.0, 1.0, -1.0, 1.0, 0.0, 2.0, -1.0];
        let mut x = [0.0; 2];
        assert!(least_norm(&[0.0; 4], &e, &[1.0, 0.0, 0.5, 0.5], &[1.0, 3.0, 2.0, 0.5], &mut x));
        assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12, "{x:?}");
    }
}
