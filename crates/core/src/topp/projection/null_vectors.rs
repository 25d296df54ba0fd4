//! The null vectors of every (ρ+1)-subset of the free variables' coefficient rows,
//! node after node, from the minors of one matrix.
//!
//! The moving rows are written in the coordinates G of a basis B of ρ of them (row o
//! outside B is e_o = Σ_b G_ob·e_b). A subset S = A ∪ C (A in B, C = c_1 < … < c_r
//! outside it) leaves out D = B∖A = d_1 < … < d_{r−1}, and yᵀE_S = 0 reads
//! Σ_t y_{c_t}·G[c_t, d] = 0 for d ∈ D, with y_a = −Σ_t y_{c_t}·G[c_t, a] for a ∈ A.
//! Its solution is the generalised cross product:
//!
//! ```text
//!   y_{c_t} = (−1)^t · det G[C∖c_t, D],     y_a = −(−1)^{#{d ∈ D : d < a}} · det G[C, D ∪ a]
//! ```
//!
//! (the second by Laplace expansion). Every entry is a minor of G, and there are only
//! C(|M|, ρ) of them (924 for two six-joint arms) against (ρ+1)·C(|M|, ρ+1) entries
//! (5 544): all minors by expansion, each subset's row by look-up. The basis is kept from
//! node to node (so are the subsets' look-ups) until it grows ill-conditioned.

use crate::topp::constraints::Constraints;

/// Relative size below which a pivot counts as zero in the elimination.
const RANK_TOL: f64 = 1e-9;

/// A basis whose coordinates grow beyond this many times their size where it was
/// chosen is ill-conditioned there: chosen afresh. (Their size itself depends on the
/// rows' units, not on conditioning.)
const BASIS_GROWTH: f64 = 1e3;

/// Kink rounding (in units of the row's half-width) above which a kink is reported.
const KINK_TOL: f64 = 1e-7;

/// Where one entry of a subset's null vector comes from: ± the minor at `minor`.
#[derive(Clone, Copy)]
struct Entry {
    minor: u32,
    negative: bool,
}

/// The subsets' rows, node after node, each null vector keeping its sign.
pub struct NullVectors<'a> {
    moving: &'a [usize],
    /// The subsets, as positions in `moving`.
    pub subsets: Vec<Vec<usize>>,
    size: usize,
    /// The last null vector of each subset (zero before the first).
    last: Vec<f64>,
    /// The basis (positions in `moving`) and the rows outside it; each row's place.
    basis: Vec<usize>,
    others: Vec<usize>,
    place: Vec<(bool, usize)>,
    /// Per subset, its entries in the order of its members.
    entries: Vec<Entry>,
    /// Minors of G, indexed (row mask over `others`) · 2^ρ + (column mask over `basis`).
    minors: Vec<f64>,
    /// Row masks over `others` and column masks over the basis, by number of bits.
    row_masks: Vec<Vec<u32>>,
    col_masks: Vec<Vec<u32>>,
    g: Vec<f64>,
    /// This node's a, b, c, d, bound centre and half-width of each moving row.
    vals: Vec<[f64; 6]>,
    /// The node where each subset's `last` was taken.
    last_node: Vec<Option<usize>>,
    /// Where rows' coefficients change sign between nodes (see [`NullVectors::row`]),
    /// when asked for: the node before, and s estimated linearly.
    pub kinks: Option<Vec<(usize, f64)>>,
    /// The largest coordinate where the basis was chosen.
    g_scale: f64,
    node: usize,
}

/// The most moving rows (the minors' table has 2^|M| entries).
pub const MAX_MOVING: usize = 20;

/// The masks of `n` bits, grouped by how many are set.
fn masks_by_count(n: usize) -> Vec<Vec<u32>> {
    let mut out = vec![Vec::new(); n + 1];
    for m in 0u32..1 << n {
        out[m.count_ones() as usize].push(m);
    }
    out
}

impl<'a> NullVectors<'a> {
    /// For the free variables' rows `moving` of rank ρ = `size` − 1.
    pub fn new(moving: &'a [usize], subsets: Vec<Vec<usize>>, size: usize) -> Self {
        let nq = subsets.len();
        Self {
            moving,
            last: vec![0.0; subsets.len() * size],
            entries: vec![Entry { minor: 0, negative: false }; subsets.len() * size],
            subsets,
            size,
            basis: Vec::new(),
            others: Vec::new(),
            place: vec![(false, 0); moving.len()],
            minors: Vec::new(),
            row_masks: Vec::new(),
            col_masks: Vec::new(),
            g: Vec::new(),
            last_node: vec![None; nq],
            vals: vec![[0.0; 6]; moving.len()],
            kinks: None,
            g_scale: f64::INFINITY,
            node: usize::MAX,
        }
    }

    /// Subset q's row at node i, (a, b, c, d) scaled to bounds [−1, 1]; all zero where
    /// its null vector vanishes (the subset holds a smaller circuit, which others hold).
    pub fn row(&mut self, c: &Constraints, i: usize, q: usize) -> [f64; 4] {
        let mut y = [0.0f64; 32];
        let Some(out) = self.signed_row(c, i, q, &mut y[..self.size]) else {
            return [0.0; 4];
        };
        self.accept(c, i, q, &y[..self.size]);
        out
    }

    /// [`NullVectors::row`] without taking its null vector as the last (`y`, signed and
    /// scaled as the row): None where it vanishes. Signed as the last one was, or as it
    /// comes before the first.
    pub fn signed_row(&mut self, c: &Constraints, i: usize, q: usize, y: &mut [f64]) -> Option<[f64; 4]> {
        self.at_node(c, i);
        // Two arms' rigid grasps (six forces: subsets of seven) with their loops'
        // length a constant; any other size as it comes (the same sums either way).
        match self.size {
            7 => self.row_n::<7>(q, y),
            _ => self.row_n::<0>(q, y),
        }
    }

    /// [`NullVectors::signed_row`] at this node for subsets of SIZE rows, or any with
    /// SIZE = 0.
    fn row_n<const SIZE: usize>(&self, q: usize, y: &mut [f64]) -> Option<[f64; 4]> {
        let size = if SIZE == 0 { self.size } else { SIZE };
        let (entries, sub) = (&self.entries[q * size..(q + 1) * size], &self.subsets[q][..size]);
        let (mut w, mut centre, mut out, mut dot) = (0.0, 0.0, [0.0; 4], 0.0);
        let last = &self.last[q * size..(q + 1) * size];
        // Zipped, so that only the look-ups into the minors and the rows are checked.
        for (((entry, &member), &then), yt_out) in entries.iter().zip(sub).zip(last).zip(y.iter_mut()) {
            let m = self.minors[entry.minor as usize];
            let yt = if entry.negative { -m } else { m };
            let [a, b, cc, d, mid, rad] = self.vals[member];
            *yt_out = yt;
            dot += yt * then;
            w += yt.abs() * rad;
            centre += yt * mid;
            out[0] += yt * a;
            out[1] += yt * b;
            out[2] += yt * cc;
            out[3] += yt * d;
        }
        // Zero: the subset holds a smaller circuit here (others hold it); or every row
        // of it pinned (lo = hi), no width to scale by.
        if !(w > 0.0 && w.is_finite()) {
            return None;
        }
        // The sign that keeps the row the same from node to node, and its scale.
        let f = if dot < 0.0 { -1.0 / w } else { 1.0 / w };
        for v in y.iter_mut() {
            *v *= f;
        }
        out[2] -= centre;
        Some(out.map(|x| x * f))
    }

    /// Subset q's null vector at node i, `yhat` (signed and scaled as its row is), as
    /// the one the next node's is compared with: a coefficient that changes sign since
    /// the last node is a kink (see [`NullVectors::kinks`]).
    pub fn accept(&mut self, c: &Constraints, i: usize, q: usize, yhat: &[f64]) {
        let size = self.size;
        if let Some(kinks) = self.kinks.as_mut()
            && let Some(prev) = self.last_node[q]
        {
            let then = &self.last[q * size..(q + 1) * size];
            kinks_between(c, self.moving, &self.subsets[q], (prev, then), (i, yhat), kinks);
        }
        self.last[q * size..(q + 1) * size].copy_from_slice(yhat);
        self.last_node[q] = Some(i);
    }

    /// Forgets every subset's last null vector (and the kinks found), as before the
    /// first node: for a pass that starts anew elsewhere, the basis kept.
    pub fn restart(&mut self) {
        self.last.fill(0.0);
        self.last_node.fill(None);
        if let Some(k) = self.kinks.as_mut() {
            k.clear();
        }
    }

    /// Every subset's last null vector, as [`NullVectors::accept`] keeps them.
    pub fn normals(&self) -> &[f64] {
        &self.last
    }

    /// The node of each subset's last null vector (None before the first).
    pub fn last_nodes(&self) -> &[Option<usize>] {
        &self.last_node
    }

    /// G and its minors at node i; the basis chosen afresh (by pivoting, and the
    /// subsets' look-ups with it) at the first node and wherever it is ill-conditioned.
    fn at_node(&mut self, c: &Constraints, i: usize) {
        if self.node == i {
            return;
        }
        self.node = i;
        if self.basis.is_empty() || !self.coordinates(c, i) {
            self.choose_basis(c, i);
            self.g_scale = f64::INFINITY;
            self.coordinates(c, i);
            self.g_scale = self.g.iter().fold(f64::MIN_POSITIVE, |s, v| s.max(v.abs()));
        }
        self.expand_minors();
        let v = c.node(i);
        for (p, &j) in self.moving.iter().enumerate() {
            self.vals[p] = [v.a[j], v.b[j], v.c[j], v.d[j], 0.5 * (v.hi[j] + v.lo[j]), 0.5 * (v.hi[j] - v.lo[j])];
        }
    }

    /// G at node i in the current basis, by elimination of [E_B; E_O]ᵀ with the basis
    /// columns first; `false` if the basis is singular or ill-conditioned there.
    fn coordinates(&mut self, c: &Constraints, i: usize) -> bool {
        let (m, rho) = (c.m, self.size - 1);
        let order: Vec<usize> = self.basis.iter().chain(&self.others).copied().collect();
        let nm = order.len();
        let rows: Vec<usize> = order.iter().map(|&p| self.moving[p]).collect();
        let mut t = columns(c, i, &rows);
        let (_, pivot_of) = reduce(&mut t, m, nm);
        if (0..rho).any(|b| pivot_of[b] == usize::MAX) {
            return false;
        }
        let no = self.others.len();
        self.g.clear();
        self.g.resize(no * rho, 0.0);
        for o in 0..no {
            for b in 0..rho {
                let v = t[pivot_of[b] * nm + rho + o];
                if v.abs() > BASIS_GROWTH * self.g_scale {
                    return false;
                }
                self.g[o * rho + b] = v;
            }
        }
        true
    }

    /// A basis of ρ moving rows by partial pivoting at node i, and every subset's
    /// look-ups in it.
    fn choose_basis(&mut self, c: &Constraints, i: usize) {
        let (m, nm, rho) = (c.m, self.moving.len(), self.size - 1);
        let mut t = columns(c, i, self.moving);
        let (_, pivot_of) = reduce(&mut t, m, nm);
        self.basis = (0..nm).filter(|&p| pivot_of[p] != usize::MAX).take(rho).collect();
        self.others = (0..nm).filter(|p| !self.basis.contains(p)).collect();
        for (b, &p) in self.basis.iter().enumerate() {
            self.place[p] = (true, b);
        }
        for (o, &p) in self.others.iter().enumerate() {
            self.place[p] = (false, o);
        }
        let size = self.size;
        for (q, sub) in self.subsets.iter().enumerate() {
            let (mut cmask, mut amask) = (0u32, 0u32);
            for &p in sub {
                match self.place[p] {
                    (false, o) => cmask |= 1 << o,
                    (true, b) => amask |= 1 << b,
                }
            }
            let dmask = ((1u32 << rho) - 1) & !amask;
            let mut t = 0usize;
            for (col, &p) in sub.iter().enumerate() {
                let e = &mut self.entries[q * size + col];
                *e = match self.place[p] {
                    (false, o) => {
                        // y_{c_t} = (−1)^t det G[C∖c_t, D], t the rank of o within C.
                        let entry = Entry { minor: (cmask & !(1 << o)) << rho | dmask, negative: !t.is_multiple_of(2) };
                        t += 1;
                        entry
                    }
                    (true, b) => {
                        let below = (dmask & ((1 << b) - 1)).count_ones();
                        Entry { minor: cmask << rho | dmask | 1 << b, negative: below.is_multiple_of(2) }
                    }
                };
            }
        }
        self.minors = vec![0.0; 1 << (self.others.len() + rho)];
        self.row_masks = masks_by_count(self.others.len());
        self.col_masks = masks_by_count(rho);
    }

    /// Every minor det G[R, Q] (|R| = |Q|) by expansion along R's first row, order by order.
    fn expand_minors(&mut self) {
        let (no, rho) = (self.others.len(), self.size - 1);
        let top = no.min(rho);
        self.minors[0] = 1.0;
        for k in 1..=top {
            for &r in &self.row_masks[k] {
                let first = r.trailing_zeros() as usize;
                let rest = r & (r - 1);
                for &q in &self.col_masks[k] {
                    let (mut det, mut sign, mut bits) = (0.0, 1.0, q);
                    while bits != 0 {
                        let b = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        let sub = (rest << rho | (q & !(1 << b))) as usize;
                        det += sign * self.g[first * rho + b] * self.minors[sub];
                        sign = -sign;
                    }
                    self.minors[(r << rho | q) as usize] = det;
                }
            }
        }
    }
}

/// The kinks of a subset's row (its members `sub`, positions in `moving`) between
/// node `prev`, null vector `then`, and node i, `now` (signed alike), into `out`: the
/// row's bound Σ|y_j|·rad_j has one where some y_j changes sign, which interpolation
/// rounds off by up to 2|y_i||y_{i+1}|/(|y_i| + |y_{i+1}|)·rad_j; s estimated linearly.
pub fn kinks_between(
    c: &Constraints,
    moving: &[usize],
    sub: &[usize],
    (prev, then): (usize, &[f64]),
    (i, now): (usize, &[f64]),
    out: &mut Vec<(usize, f64)>,
) {
    // Most rows have no sign change: one branch-free pass to say so first.
    if !now.iter().zip(then).fold(false, |any, (&a, &b)| any | (a * b < 0.0)) {
        return;
    }
    for (t, (&now, &then)) in now.iter().zip(then).enumerate() {
        if now * then < 0.0 {
            let (a, b) = (then.abs(), now.abs());
            let at = c.index(i, moving[sub[t]]);
            if 2.0 * a * b / (a + b) * 0.5 * (c.hi[at] - c.lo[at]) > KINK_TOL {
                out.push((prev, c.s[prev] + (c.s[i] - c.s[prev]) * a / (a + b)));
            }
        }
    }
}

/// The rank of the free variables' rows `moving` at node i.
pub fn rank(c: &Constraints, i: usize, moving: &[usize]) -> usize {
    reduce(&mut columns(c, i, moving), c.m, moving.len()).0
}

/// Node i's free-variable coefficients of `rows` as the columns of an m × |rows|
/// row-major matrix (Eᵀ restricted to them).
fn columns(c: &Constraints, i: usize, rows: &[usize]) -> Vec<f64> {
    let nr = rows.len();
    let mut t = vec![0.0; c.m * nr];
    for (col, &j) in rows.iter().enumerate() {
        for (l, &v) in c.free(i, j).iter().enumerate() {
            t[l * nr + col] = v;
        }
    }
    t
}

/// Gauss–Jordan elimination with partial pivoting of the `rows × cols` row-major
/// matrix `a` in place: (rank, the pivot row of each column or `usize::MAX` for a
/// free column). Pivots below [`RANK_TOL`] of the largest entry count as zero.
fn reduce(a: &mut [f64], rows: usize, cols: usize) -> (usize, Vec<usize>) {
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let mut pivot_of = vec![usize::MAX; cols];
    let mut r = 0;
    for q in 0..cols {
        if r == rows {
            break;
        }
        let (best, size) =
            (r..rows).map(|t| (t, a[t * cols + q].abs())).fold((r, -1.0), |b, x| if x.1 > b.1 { x } else { b });
        if size <= RANK_TOL * scale || size == 0.0 {
            continue;
        }
        for col in 0..cols {
            a.swap(r * cols + col, best * cols + col);
        }
        let inv = 1.0 / a[r * cols + q];
        for col in 0..cols {
            a[r * cols + col] *= inv;
        }
        for t in 0..rows {
            let f = a[t * cols + q];
            if t != r && f != 0.0 {
                for col in 0..cols {
                    a[t * cols + col] -= f * a[r * cols + col];
                }
            }
        }
        pivot_of[q] = r;
        r += 1;
    }
    (r, pivot_of)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_subset_gets_the_null_vector_of_its_rows() {
        // Random E (k × m) at two nodes: y from the minors must satisfy yᵀE_S = 0 for
        // every (m+1)-subset S.
        let mut rnd = crate::testing::uniform(0xda3e39cb94b95bdbu64);
        for (k, m) in [(4, 2), (7, 3), (12, 6), (9, 3)] {
            let mut c = Constraints::new(vec![0.0, 1.0], vec![-1.0; k], vec![1.0; k]);
            c.m = m;
            c.e = (0..2 * k * m).map(|_| rnd()).collect();
            for i in 0..2 {
                for j in 0..k {
                    c.a[i * k + j] = rnd();
                }
            }
            let moving: Vec<usize> = (0..k).collect();
            let subsets = super::super::circuits::tests_subsets(k, m + 1);
            let mut nv = NullVectors::new(&moving, subsets.clone(), m + 1);
            for i in 0..2 {
                for (q, sub) in subsets.iter().enumerate() {
                    nv.row(&c, i, q);
                    let y = &nv.last[q * (m + 1)..(q + 1) * (m + 1)];
                    let big = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                    assert!(big > 0.0, "k {k} m {m} subset {sub:?}: no null vector");
                    for l in 0..m {
                        let r: f64 = sub.iter().zip(y).map(|(&j, yj)| yj * c.free(i, j)[l]).sum();
                        let scale: f64 = sub.iter().zip(y).map(|(&j, yj)| (yj * c.free(i, j)[l]).abs()).sum();
                        assert!(r.abs() <= 1e-10 * scale, "k {k} m {m} node {i} subset {sub:?}: yᵀE = {r}");
                    }
                }
            }
        }
    }
}
