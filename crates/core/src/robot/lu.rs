//! LU factors with partial pivoting of the small square systems the inverse
//! kinematics and the path derivatives solve at every node (n ≤ 7: a task Jacobian,
//! with a redundant arm's rule rows below it). Hand-written because it is hot: with
//! nalgebra's `LU` on a 7×7 `SMatrix` the factor and two solves per node of the two
//! Pandas' plan (N = 1 000) took 7.9 M instructions, with these fixed-size loops 6.2 M.

use crate::math::MAX_JOINTS;

// The size dispatch of `factor` and `solve` lists every size up to seven.
const _: () = assert!(MAX_JOINTS == 7);

/// A matrix of up to [`MAX_JOINTS`] rows, row by row.
pub type Rows = [[f64; MAX_JOINTS]; MAX_JOINTS];

/// P·A = L·U of an n×n matrix: U on and above the diagonal of `lu`, L's multipliers
/// below the diagonal of `l` (its unit diagonal implied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmallLu {
    lu: Rows,
    l: Rows,
    /// Row r of P·A is row `perm[r]` of A.
    perm: [usize; MAX_JOINTS],
    n: usize,
    det: f64,
}

impl SmallLu {
    /// The factors of the n×n matrix in the first n rows and columns of `a`
    /// (n ≤ [`MAX_JOINTS`]). The pivot of each column is its largest entry in
    /// magnitude (the first of equal ones); a zero pivot leaves the factors singular:
    /// the determinant is then 0 and [`SmallLu::solve`] refuses.
    pub fn new(n: usize, a: &Rows) -> Self {
        let zero = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        let mut lu = Self { lu: zero, l: zero, perm: [0; MAX_JOINTS], n: 0, det: 1.0 };
        lu.factor(n, a);
        lu
    }

    /// [`SmallLu::new`] in place.
    pub fn factor(&mut self, n: usize, a: &Rows) {
        assert!(n <= MAX_JOINTS, "SmallLu holds at most {MAX_JOINTS} rows");
        self.lu = *a;
        self.n = n;
        // The size as a constant, so that every loop below has fixed bounds.
        match n {
            0 => self.det = 1.0,
            1 => self.eliminate::<1>(),
            2 => self.eliminate::<2>(),
            3 => self.eliminate::<3>(),
            4 => self.eliminate::<4>(),
            5 => self.eliminate::<5>(),
            6 => self.eliminate::<6>(),
            _ => self.eliminate::<7>(),
        }
    }

    fn eliminate<const N: usize>(&mut self) {
        let (u, l) = (&mut self.lu, &mut self.l);
        *l = [[0.0; MAX_JOINTS]; MAX_JOINTS];
        self.perm = std::array::from_fn(|r| r);
        let mut det = 1.0;
        for k in 0..N {
            let mut p = k;
            for r in k + 1..N {
                if u[r][k].abs() > u[p][k].abs() {
                    p = r;
                }
            }
            if p != k {
                u.swap(p, k);
                l.swap(p, k);
                self.perm.swap(p, k);
                det = -det;
            }
            let pivot = u[k][k];
            det *= pivot;
            if pivot == 0.0 {
                continue; // the whole column below is zero: nothing to eliminate
            }
            let inv = 1.0 / pivot;
            let top = u[k];
            for r in k + 1..N {
                let f = u[r][k] * inv;
                l[r][k] = f;
                // The whole row, a fixed width the compiler unrolls: only the columns
                // past k are read again (those before hold what elimination left).
                for c in 0..N {
                    u[r][c] -= f * top[c];
                }
            }
        }
        self.det = det;
    }

    /// The identity on n rows.
    pub fn identity(n: usize) -> Self {
        Self::new(n, &std::array::from_fn(|r| std::array::from_fn(|c| f64::from(u8::from(r == c)))))
    }

    /// det A.
    pub fn determinant(&self) -> f64 {
        self.det
    }

    /// x with A·x = b (the first n entries of `b` and of the result; the rest zero),
    /// or None where a pivot is zero.
    pub fn solve(&self, b: &[f64; MAX_JOINTS]) -> Option<[f64; MAX_JOINTS]> {
        match self.n {
            0 => Some([0.0; MAX_JOINTS]),
            1 => self.substitute::<1>(b),
            2 => self.substitute::<2>(b),
            3 => self.substitute::<3>(b),
            4 => self.substitute::<4>(b),
            5 => self.substitute::<5>(b),
            6 => self.substitute::<6>(b),
            _ => self.substitute::<7>(b),
        }
    }

    fn substitute<const N: usize>(&self, b: &[f64; MAX_JOINTS]) -> Option<[f64; MAX_JOINTS]> {
        let mut x = [0.0; MAX_JOINTS];
        // L·y = P·b, then U·x = y.
        for r in 0..N {
            let row = &self.l[r];
            let mut v = b[self.perm[r]];
            for c in 0..r {
                v -= row[c] * x[c];
            }
            x[r] = v;
        }
        for r in (0..N).rev() {
            let row = &self.lu[r];
            if row[r] == 0.0 {
                return None;
            }
            let mut v = x[r];
            for c in r + 1..N {
                v -= row[c] * x[c];
            }
            x[r] = v / row[r];
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random n×n matrix (entries in [−1, 1]).
    fn random(n: usize, rnd: &mut impl FnMut() -> f64) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(n, n, |_, _| rnd())
    }

    /// The rows of the n×n matrix with entries `entry(row, col)` (zero beyond).
    fn rows(n: usize, entry: impl Fn(usize, usize) -> f64) -> Rows {
        std::array::from_fn(|r| std::array::from_fn(|c| if r < n && c < n { entry(r, c) } else { 0.0 }))
    }

    #[test]
    fn solves_and_determines_as_nalgebra_does() {
        let mut rnd = crate::testing::uniform(0x5eed1u64);
        for case in 0..300 {
            let n = 1 + case % MAX_JOINTS;
            let a = random(n, &mut rnd);
            let lu = SmallLu::new(n, &rows(n, |r, c| a[(r, c)]));
            let reference = a.clone().lu();
            let det = reference.determinant();
            assert!((lu.determinant() - det).abs() <= 1e-12 * det.abs().max(1e-3), "case {case}: det");
            let b: [f64; MAX_JOINTS] = std::array::from_fn(|r| if r < n { rnd() } else { 0.0 });
            let x = lu.solve(&b).expect("a random matrix is regular");
            // The residual of the solve itself, relative to the sizes involved.
            let xv = nalgebra::DVector::from_fn(n, |r, _| x[r]);
            let bv = nalgebra::DVector::from_fn(n, |r, _| b[r]);
            let residual = (&a * &xv - &bv).amax();
            assert!(residual <= 1e-12 * (1.0 + a.amax() * xv.amax()), "case {case}: residual {residual:e}");
            assert!(x[n..].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn pivots_on_the_largest_entry() {
        // Without the row swap, the zero pivot at (0, 0) stops the elimination.
        let a = [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 9.0]];
        let lu = SmallLu::new(3, &rows(3, |r, c| a[r][c]));
        assert!((lu.determinant() - (-3.0)).abs() < 1e-14, "{}", lu.determinant());
        let x = lu.solve(&[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        for (r, row) in a.iter().enumerate() {
            let v: f64 = row.iter().zip(&x).map(|(a, x)| a * x).sum();
            assert!((v - [1.0, 2.0, 3.0][r]).abs() < 1e-14);
        }
    }

    #[test]
    fn a_singular_matrix_has_no_solve() {
        // Third row = first + second: the last pivot is exactly zero.
        let a = [[1.0, 2.0, 0.0], [0.0, 1.0, 1.0], [1.0, 3.0, 1.0]];
        let lu = SmallLu::new(3, &rows(3, |r, c| a[r][c]));
        assert_eq!(lu.determinant(), 0.0);
        assert!(lu.solve(&[1.0; MAX_JOINTS]).is_none());
        // A zero column: zero pivot at once.
        let z = SmallLu::new(2, &rows(2, |r, c| if c == 0 { 0.0 } else { 1.0 + r as f64 }));
        assert_eq!(z.determinant(), 0.0);
        assert!(z.solve(&[1.0; MAX_JOINTS]).is_none());
        assert_eq!(SmallLu::identity(4).determinant(), 1.0);
    }
}
