//! Grasps and the grasp map W (paper eqs. 13–15, corrected as in docs/reference-task.md).
//!
//! F_o = W·F with F = [f_1; (n_1); f_2; (n_2); …] the wrenches the arms apply at their
//! grasp points and W's block for arm i = [I; S(r_i)] (force) and [0; I] (moment, rigid
//! grasps only), r_i = Rot·P_oi. The reference split is the minimum-norm F = W⁺·F_o.

use crate::math::{Mat3, Vec3, Vec6, skew};
use nalgebra::DMatrix;

/// How an arm holds the object; positions and rotations in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grasp {
    /// Holds a point: can push with a force, no moment (3 task coordinates).
    Point(Vec3),
    /// Holds rigidly with the tool frame at this pose: force and moment (6).
    Rigid(Vec3, Mat3),
}

impl Grasp {
    /// The grasp point in the object frame.
    pub fn position(&self) -> Vec3 {
        match self {
            Grasp::Point(p) | Grasp::Rigid(p, _) => *p,
        }
    }

    /// Number of wrench components the arm applies (3 or 6).
    pub fn dim(&self) -> usize {
        match self {
            Grasp::Point(_) => 3,
            Grasp::Rigid(..) => 6,
        }
    }
}

/// Moore–Penrose pseudo-inverse of a wide matrix as W⁺ = Wᵀ·(W·Wᵀ)⁺, the 6×6 Gram
/// matrix inverted through its symmetric eigendecomposition (eigenvalues below
/// 1e-12 of the largest count as zero). Returns W⁺, the rank of W and an orthonormal
/// basis (columns) of the object wrenches W cannot make (the eigenvectors dropped).
/// (A general SVD of W loses ~1e-6 here: W's singular values come in equal pairs.)
fn pseudo_inverse(w: &DMatrix<f64>) -> (DMatrix<f64>, usize, DMatrix<f64>) {
    let gram = w * w.transpose();
    let eig = gram.symmetric_eigen();
    let top = eig.eigenvalues.max().max(f64::MIN_POSITIVE);
    let mut inv_vals = eig.eigenvalues.clone();
    let mut rank = 0;
    for v in inv_vals.iter_mut() {
        if *v > 1e-12 * top {
            *v = 1.0 / *v;
            rank += 1;
        } else {
            *v = 0.0;
        }
    }
    let q = &eig.eigenvectors;
    let gram_pinv = q * DMatrix::from_diagonal(&inv_vals) * q.transpose();
    let dropped: Vec<_> = (0..q.ncols()).filter(|&i| inv_vals[i] == 0.0).map(|i| q.column(i).into_owned()).collect();
    let unreachable = if dropped.is_empty() { DMatrix::zeros(q.nrows(), 0) } else { DMatrix::from_columns(&dropped) };
    (w.transpose() * gram_pinv, rank, unreachable)
}

/// Orthonormal null space of W (eigenvectors of WᵀW with zero eigenvalue). With one
/// internal force between two grasps its sign is fixed so that λ > 0 squeezes the
/// object (arm 1 pushes towards arm 2's grasp).
fn null_space(w: &DMatrix<f64>, grasps: &[Grasp]) -> DMatrix<f64> {
    let eig = (w.transpose() * w).symmetric_eigen();
    let top = eig.eigenvalues.max().max(f64::MIN_POSITIVE);
    let cols: Vec<_> = (0..w.ncols())
        .filter(|&i| eig.eigenvalues[i] <= 1e-12 * top)
        .map(|i| eig.eigenvectors.column(i).into_owned())
        .collect();
    if cols.is_empty() {
        return DMatrix::zeros(w.ncols(), 0);
    }
    let mut n = DMatrix::from_columns(&cols);
    if n.ncols() == 1 && grasps.len() == 2 {
        let d = grasps[1].position() - grasps[0].position();
        if Vec3::new(n[(0, 0)], n[(1, 0)], n[(2, 0)]).dot(&d) < 0.0 {
            n.neg_mut();
        }
    }
    n
}

/// W in the object frame and its pseudo-inverse. Since r_i = Rot·P_oi,
/// W(s) = T·W_o·Uᵀ with T, U block-diagonal copies of Rot, hence W⁺(s) = U·W_o⁺·Tᵀ:
/// one pseudo-inverse for the whole path.
#[derive(Clone, Debug)]
pub struct GraspMap {
    grasps: Vec<Grasp>,
    w: DMatrix<f64>,
    /// Orthonormal basis of W's null space in the object frame (columns): the
    /// internal forces, wrenches that squeeze or twist the object and move nothing.
    null: DMatrix<f64>,
    /// Rank of W (5 for two point grasps: no moment about the grasp line).
    pub rank: usize,
    /// W⁺ (cols × 6) row-major, for the split at every node.
    w_pinv_rows: Vec<f64>,
    /// Orthonormal directions (rows of 6, object frame) of the wrenches W cannot make:
    /// W·W⁺ − I = −Σ n·nᵀ over them (none for rigid grasps; the moment about the
    /// grasp line for two point grasps).
    unreachable_rows: Vec<f64>,
}

impl GraspMap {
    /// The grasp map of these grasps (W, its pseudo-inverse and null space).
    pub fn new(grasps: &[Grasp]) -> Self {
        let cols: usize = grasps.iter().map(|g| g.dim()).sum();
        let mut w = DMatrix::zeros(6, cols);
        let mut c = 0;
        for g in grasps {
            w.view_mut((0, c), (3, 3)).copy_from(&Mat3::identity());
            w.view_mut((3, c), (3, 3)).copy_from(&skew(&g.position()));
            if g.dim() == 6 {
                w.view_mut((3, c + 3), (3, 3)).copy_from(&Mat3::identity());
            }
            c += g.dim();
        }
        let (w_pinv, rank, unreachable) = pseudo_inverse(&w);
        let null = null_space(&w, grasps);
        let rows =
            |m: &DMatrix<f64>| (0..m.nrows()).flat_map(|r| m.row(r).iter().copied().collect::<Vec<_>>()).collect();
        let (w_pinv_rows, unreachable_rows) = (rows(&w_pinv), rows(&unreachable.transpose()));
        Self { grasps: grasps.to_vec(), w, null, rank, w_pinv_rows, unreachable_rows }
    }

    /// Number m of independent internal forces (columns of W minus its rank).
    pub fn internal_dim(&self) -> usize {
        self.null.ncols()
    }

    /// Internal force `j` at orientation `rot`: the wrench each arm applies (world frame).
    pub fn internal(&self, rot: &Mat3, j: usize, out: &mut [Vec6]) {
        let col = self.null.column(j);
        let mut c = 0;
        for (g, o) in self.grasps.iter().zip(out.iter_mut()) {
            *o = Vec6::zeros();
            o.fixed_rows_mut::<3>(0).copy_from(&(rot * Vec3::new(col[c], col[c + 1], col[c + 2])));
            if g.dim() == 6 {
                o.fixed_rows_mut::<3>(3).copy_from(&(rot * Vec3::new(col[c + 3], col[c + 4], col[c + 5])));
            }
            c += g.dim();
        }
    }

    /// W at orientation `rot` (world frame).
    pub fn matrix(&self, rot: &Mat3) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(6, self.w.ncols());
        let mut c = 0;
        for g in &self.grasps {
            let r = rot * g.position();
            m.view_mut((0, c), (3, 3)).copy_from(&Mat3::identity());
            m.view_mut((3, c), (3, 3)).copy_from(&skew(&r));
            if g.dim() == 6 {
                m.view_mut((3, c + 3), (3, 3)).copy_from(&Mat3::identity());
            }
            c += g.dim();
        }
        m
    }

    /// Minimum-norm split of the object wrench `f_o` (world frame, about the centre of
    /// mass) into one wrench per arm (force, then moment; moment zero for point grasps),
    /// and the part of f_o the grasps cannot produce (zero when W·W⁺·f_o = f_o).
    pub fn distribute(&self, rot: &Mat3, f_o: &Vec6, out: &mut [Vec6]) -> Vec6 {
        let [miss] = self.distribute_each(rot, [f_o], [out]);
        miss
    }

    /// [`GraspMap::distribute`] of several wrenches at one orientation (one pass over W⁺).
    pub fn distribute_each<const N: usize>(&self, rot: &Mat3, f_o: [&Vec6; N], out: [&mut [Vec6]; N]) -> [Vec6; N] {
        let rt = rot.transpose();
        let turn = |r: &Mat3, v: &Vec6| {
            let mut w = Vec6::zeros();
            w.fixed_rows_mut::<3>(0).copy_from(&(r * v.fixed_rows::<3>(0)));
            w.fixed_rows_mut::<3>(3).copy_from(&(r * v.fixed_rows::<3>(3)));
            w
        };
        let local = f_o.map(|f| turn(&rt, f));
        let cols = self.w.ncols();
        // f = W⁺·local (object frame), one column per wrench.
        let mut f: smallvec::SmallVec<[[f64; N]; 12]> = smallvec::smallvec![[0.0; N]; cols];
        for (fr, row) in f.iter_mut().zip(self.w_pinv_rows.chunks_exact(6)) {
            for (v, l) in fr.iter_mut().zip(&local) {
                *v = row.iter().zip(l.iter()).map(|(a, b)| a * b).sum();
            }
        }
        let mut miss = [Vec6::zeros(); N];
        for (n, (o, l)) in out.into_iter().zip(&local).enumerate() {
            let mut back = Vec6::zeros();
            for dir in self.unreachable_rows.chunks_exact(6) {
                let along: f64 = dir.iter().zip(l.iter()).map(|(a, b)| a * b).sum();
                for (b, d) in back.iter_mut().zip(dir) {
                    *b -= along * d;
                }
            }
            miss[n] = turn(rot, &back);
            let mut c = 0;
            for (g, w) in self.grasps.iter().zip(o.iter_mut()) {
                *w = Vec6::zeros();
                w.fixed_rows_mut::<3>(0).copy_from(&(rot * Vec3::new(f[c][n], f[c + 1][n], f[c + 2][n])));
                if g.dim() == 6 {
                    w.fixed_rows_mut::<3>(3).copy_from(&(rot * Vec3::new(f[c + 3][n], f[c + 4][n], f[c + 5][n])));
                }
                c += g.dim();
            }
        }
        miss
    }
}
