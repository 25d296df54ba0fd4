//! The one constraint form every solver sees, sampled on a grid of s:
//!
//! ```text
//!   lo_k(s) ≤ a_k(s)·s̈ + b_k(s)·ṡ² + c_k(s) + d_k(s)·ṡ ≤ hi_k(s)      (k = 0..K)
//! ```
//!
//! (paper eqs. 18–20: a = M̂, b = Q̂, c = Ĝ, d = R), optionally plus `e_k(s)·λ` with
//! λ ∈ Rᵐ free decision variables at every s (the arms' internal forces when the load
//! sharing is optimised: both solvers take them projected out by [`super::projection`],
//! and the reachability solver also as variables of a general LP). With x = ṡ² and u = s̈ each
//! constraint bounds u for a given x; the solvers know nothing of robots. Bounds may
//! vary by node (a tightened bound absorbs a term that jumps between nodes); between
//! nodes the tighter of the two neighbours' bounds applies.

use super::ToppError;
use crate::math::all_finite;

/// Most a stencil may amplify its nodes' values: Σ|w| at the middle of its interval,
/// 1.25 on an even grid and 1.6 at the end of a segment, is 100 and more where an
/// interval lies next to a cluster of nodes (the nodes of kinks, beside a coarse
/// step). A projected row is only piecewise smooth between its nodes: amplified, its
/// bounds between nodes leave those at the nodes far behind (the phase plane stalled).
const MOST_AMPLIFICATION: f64 = 4.0;

/// Lagrange weights at `at` over the nodes `xs` (up to 4; exact 1 and 0 at a node).
pub fn lagrange_weights(xs: &[f64], at: f64) -> [f64; 4] {
    let mut w = [0.0; 4];
    for (p, wp) in w.iter_mut().enumerate().take(xs.len()) {
        let (mut num, mut den) = (1.0, 1.0);
        for (q, &xq) in xs.iter().enumerate() {
            if q != p {
                num *= at - xq;
                den *= xs[p] - xq;
            }
        }
        *wp = num / den;
    }
    w
}

/// Constraint coefficients at the grid points `s[0] < s[1] < … < s[N]`.
/// Coefficient arrays are node-major: `a[i * k + j]` is constraint j at node i.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Constraints {
    /// The grid, strictly increasing.
    pub s: Vec<f64>,
    /// Number K of constraints per node.
    pub k: usize,
    /// Coefficients of s̈.
    pub a: Vec<f64>,
    /// Coefficients of ṡ².
    pub b: Vec<f64>,
    /// Terms without s̈ or ṡ (gravity, Coulomb friction away from reversals).
    pub c: Vec<f64>,
    /// Coefficients of ṡ (viscous friction; zero without).
    pub d: Vec<f64>,
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
    /// Number m of free variables λ (0: none).
    pub m: usize,
    /// Their coefficients, `e[(i * k + j) * m + l]` for node i, constraint j, variable l.
    pub e: Vec<f64>,
    /// Intervals [s_i, s_{i+1}] (increasing i) across which the coefficients jump: the
    /// brackets of the path's curvature breaks. Interpolation never reaches across
    /// one; inside one it is linear.
    pub breaks: Vec<usize>,
    /// Nodes (increasing) where the coefficients are continuous but kinked (a
    /// projected row whose combination changes sign there): interpolation never
    /// reaches across one.
    pub kinks: Vec<usize>,
    /// Rows only piecewise smooth between their nodes, as projected rows are (their
    /// combinations change with s): their stencils are chosen not to amplify the
    /// nodes' values ([`Constraints::stencil`]). Rows of the dynamics are smooth, and
    /// the usual stencil is accurate for them however uneven the nodes.
    pub rough: bool,
}

/// Coefficients of all K constraints at one value of s.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// Coefficients of s̈.
    pub a: &'a [f64],
    /// Coefficients of ṡ².
    pub b: &'a [f64],
    /// Terms without s̈ or ṡ (gravity, Coulomb friction away from reversals).
    pub c: &'a [f64],
    /// Coefficients of ṡ (viscous friction; zero without).
    pub d: &'a [f64],
    /// Lower bounds.
    pub lo: &'a [f64],
    /// Upper bounds.
    pub hi: &'a [f64],
}

impl<'a> View<'a> {
    /// Whether constraint j has a finite bound on either side (else it limits nothing).
    pub fn bounded(&self, j: usize) -> bool {
        self.lo[j].is_finite() || self.hi[j].is_finite()
    }

    /// The constraints `r` alone.
    pub fn rows(&self, r: std::ops::Range<usize>) -> View<'a> {
        View {
            a: &self.a[r.clone()],
            b: &self.b[r.clone()],
            c: &self.c[r.clone()],
            d: &self.d[r.clone()],
            lo: &self.lo[r.clone()],
            hi: &self.hi[r],
        }
    }
}

/// Owned coefficients at one s (interpolated between nodes).
#[derive(Clone, Debug, Default)]
pub struct Point {
    /// Coefficients of s̈.
    pub a: Vec<f64>,
    /// Coefficients of ṡ².
    pub b: Vec<f64>,
    /// Terms without s̈ or ṡ (gravity, Coulomb friction away from reversals).
    pub c: Vec<f64>,
    /// Coefficients of ṡ (viscous friction; zero without).
    pub d: Vec<f64>,
    /// Lower bounds.
    pub lo: Vec<f64>,
    /// Upper bounds.
    pub hi: Vec<f64>,
}

impl Point {
    /// Borrows it as a [`View`].
    pub fn view(&self) -> View<'_> {
        View { a: &self.a, b: &self.b, c: &self.c, d: &self.d, lo: &self.lo, hi: &self.hi }
    }
}

impl Constraints {
    /// Zero coefficients and the same bounds `lo`, `hi` (one per constraint) at every node.
    pub fn new(s: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        let (k, nodes) = (lo.len(), s.len());
        let n = nodes * k;
        Self {
            k,
            a: vec![0.0; n],
            b: vec![0.0; n],
            c: vec![0.0; n],
            d: vec![0.0; n],
            lo: lo.repeat(nodes),
            hi: hi.repeat(nodes),
            s,
            m: 0,
            e: Vec::new(),
            breaks: Vec::new(),
            kinks: Vec::new(),
            rough: false,
        }
    }

    /// Number of grid points N + 1.
    pub fn nodes(&self) -> usize {
        self.s.len()
    }

    /// Index of constraint j at node i in the node-major arrays.
    pub fn index(&self, i: usize, j: usize) -> usize {
        i * self.k + j
    }

    /// The node-major index range of constraints `rows` at node i.
    pub fn range(&self, i: usize, rows: std::ops::Range<usize>) -> std::ops::Range<usize> {
        self.index(i, rows.start)..self.index(i, rows.end)
    }

    /// The m free-variable coefficients of constraint j at node i.
    pub fn free(&self, i: usize, j: usize) -> &[f64] {
        let at = self.index(i, j) * self.m;
        &self.e[at..at + self.m]
    }

    /// Coefficients and bounds of every constraint at node i.
    pub fn node(&self, i: usize) -> View<'_> {
        let all = View { a: &self.a, b: &self.b, c: &self.c, d: &self.d, lo: &self.lo, hi: &self.hi };
        all.rows(i * self.k..(i + 1) * self.k)
    }

    /// Whether node i is a fold: every constraint's coefficient of s̈ vanishes there
    /// (the path's velocity does, as where the object reverses along it).
    pub fn is_fold(&self, i: usize) -> bool {
        self.a[self.range(i, 0..self.k)].iter().all(|&a| a == 0.0)
    }

    /// The same constraints in a unit of ṡ² `unit` times s's (a power of 4, so the
    /// scaling is exact): s̈, ṡ² and the free variables are `unit` times their values
    /// in it, ṡ its root (the free variables scaled alike keep every row's
    /// coefficients in the proportions they had).
    pub fn with_speed_unit(&self, unit: f64) -> Constraints {
        let mut out = self.clone();
        let root = unit.sqrt();
        out.a.iter_mut().chain(out.b.iter_mut()).chain(out.e.iter_mut()).for_each(|v| *v *= unit);
        out.d.iter_mut().for_each(|v| *v *= root);
        out
    }

    /// The constraints on the nodes `first..=last` alone (breaks and kinks inside
    /// kept, renumbered).
    pub fn slice(&self, first: usize, last: usize) -> Constraints {
        let (k, m) = (self.k, self.m);
        let nodes = first * k..(last + 1) * k;
        let inside =
            |v: &[usize], hi: usize| v.iter().filter(|&&i| i >= first && i <= hi).map(|&i| i - first).collect();
        Constraints {
            s: self.s[first..=last].to_vec(),
            k,
            a: self.a[nodes.clone()].to_vec(),
            b: self.b[nodes.clone()].to_vec(),
            c: self.c[nodes.clone()].to_vec(),
            d: self.d[nodes.clone()].to_vec(),
            lo: self.lo[nodes.clone()].to_vec(),
            hi: self.hi[nodes.clone()].to_vec(),
            m,
            e: self.e[nodes.start * m..nodes.end * m].to_vec(),
            breaks: inside(&self.breaks, last.saturating_sub(1)),
            kinks: inside(&self.kinks, last),
            rough: self.rough,
        }
    }

    /// Sizes, ordering and finiteness; the first bad entry is named by s.
    pub fn validate(&self) -> Result<(), ToppError> {
        let n = self.s.len();
        if n < 3 {
            return Err(ToppError::BadInput(format!("need at least 3 grid points, got {n}")));
        }
        for arr in [&self.a, &self.b, &self.c, &self.d, &self.lo, &self.hi] {
            if arr.len() != n * self.k {
                return Err(ToppError::BadInput("coefficient array has the wrong length".into()));
            }
        }
        if self.e.len() != n * self.k * self.m {
            return Err(ToppError::BadInput("free-variable coefficient array has the wrong length".into()));
        }
        if !all_finite(&self.e)
            && let Some(p) = self.e.iter().position(|v| !v.is_finite())
        {
            return Err(ToppError::NonFinite { s: self.s[p / (self.m * self.k)], constraint: (p / self.m) % self.k });
        }
        for w in self.s.windows(2) {
            if !(w[1] > w[0]) {
                return Err(ToppError::BadInput(format!("grid is not strictly increasing at s = {}", w[0])));
            }
        }
        // One pass over the arrays; the node-by-node search only to name a bad entry.
        let ordered = self.lo.iter().zip(&self.hi).fold(true, |ok, (lo, hi)| ok & (lo <= hi));
        if ordered && all_finite(&self.a) && all_finite(&self.b) && all_finite(&self.c) && all_finite(&self.d) {
            return Ok(());
        }
        for i in 0..n {
            let v = self.node(i);
            for j in 0..self.k {
                if !(v.lo[j] <= v.hi[j]) {
                    return Err(ToppError::BadInput(format!(
                        "constraint {j}: bounds [{}, {}] are empty at s = {}",
                        v.lo[j], v.hi[j], self.s[i]
                    )));
                }
                if ![v.a[j], v.b[j], v.c[j], v.d[j]].iter().all(|x| x.is_finite()) {
                    return Err(ToppError::NonFinite { s: self.s[i], constraint: j });
                }
            }
        }
        Ok(())
    }

    /// Index i of the interval [s_i, s_{i+1}] that holds `s` (clamped to the grid).
    pub fn interval(&self, s: f64) -> usize {
        let n = self.s.len();
        match self.s.binary_search_by(|v| v.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        }
    }

    /// Coefficients at any s by cubic Lagrange interpolation through the four
    /// nearest nodes (O(h⁴)); at a node it returns the node's values exactly.
    /// Bounds are the tighter of the enclosing interval's two nodes (exact at nodes).
    pub fn interpolate(&self, s: f64, out: &mut Point) {
        self.interpolate_in(self.interval(s), s, out);
    }

    /// [`Constraints::interpolate`] with the interval i of s known.
    pub fn interpolate_in(&self, i: usize, s: f64, out: &mut Point) {
        for v in [&mut out.a, &mut out.b, &mut out.c, &mut out.d, &mut out.lo, &mut out.hi] {
            v.resize(self.k, 0.0);
        }
        self.interpolate_into(i, s, true, [&mut out.a, &mut out.b, &mut out.c, &mut out.d, &mut out.lo, &mut out.hi]);
    }

    /// The core of [`Constraints::interpolate_in`]: a, b, c, d, lo, hi at s (in
    /// interval i) into K-entry slices; d only if `viscous` (else left as it is).
    fn interpolate_into(&self, i: usize, s: f64, viscous: bool, [a, b, c, d, lo, hi]: [&mut [f64]; 6]) {
        let k = self.k;
        let at_node = self.s[i] == s || self.s[i + 1] == s;
        let (l, r) = if at_node {
            let j = if self.s[i] == s { i } else { i + 1 };
            (j, j)
        } else {
            (i, i + 1)
        };
        for j in 0..k {
            lo[j] = self.lo[l * k + j].max(self.lo[r * k + j]);
            hi[j] = self.hi[l * k + j].min(self.hi[r * k + j]);
        }
        let w = self.weights_in(i, s);
        for (dst, src) in
            [(a, &self.a), (b, &self.b), (c, &self.c), (d, &self.d)].into_iter().take(if viscous { 4 } else { 3 })
        {
            self.apply(&w, src, dst);
        }
    }

    /// The coefficients at every interval's midpoint, as [`Constraints::interpolate`]
    /// gives them (node i of the result: the middle of [s_i, s_{i+1}]).
    pub fn midpoints(&self) -> Constraints {
        let k = self.k;
        let smid: Vec<f64> = self.s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let mut mid = Constraints::new(smid, vec![0.0; k], vec![0.0; k]);
        mid.rough = self.rough;
        // Without viscous terms d stays zero.
        let viscous = self.d.iter().any(|&v| v != 0.0);
        for i in 0..self.s.len() - 1 {
            let r = i * k..(i + 1) * k;
            let Constraints { s, a, b, c, d, lo, hi, .. } = &mut mid;
            let slices = [
                &mut a[r.clone()],
                &mut b[r.clone()],
                &mut c[r.clone()],
                &mut d[r.clone()],
                &mut lo[r.clone()],
                &mut hi[r],
            ];
            self.interpolate_into(i, s[i], viscous, slices);
        }
        mid
    }

    /// Cubic Lagrange weights at s: (first node, weights over up to 4 nodes).
    pub fn weights(&self, s: f64) -> (usize, usize, [f64; 4]) {
        self.weights_in(self.interval(s), s)
    }

    /// [`Constraints::weights`] with the interval i of s known: the stencil of up to
    /// four nodes around interval i, within its smooth segment.
    pub fn weights_in(&self, i: usize, s: f64) -> (usize, usize, [f64; 4]) {
        let (i0, m) = self.stencil(i);
        (i0, m, lagrange_weights(&self.s[i0..i0 + m], s))
    }

    /// The stencil of interval i, as (first node, nodes): the four nodes around it
    /// within its smooth segment (fewer in a shorter one); for rough rows
    /// ([`Constraints::rough`]) shifted or cut down where the nodes are so uneven
    /// that it would amplify their values (by more than `MOST_AMPLIFICATION`). Node
    /// positions alone decide it: one stencil over the whole interval, so the
    /// interpolant stays smooth inside it.
    pub fn stencil(&self, i: usize) -> (usize, usize) {
        let (lo, hi) = self.segment(i);
        let m = (hi - lo + 1).min(4);
        let first = i.saturating_sub(1).clamp(lo, hi + 1 - m);
        if !self.rough {
            return (first, m);
        }
        // Steps within a factor 2 of each other amplify by 3 at most: most grids.
        let steps = self.s[first..first + m].windows(2).map(|w| w[1] - w[0]);
        let (short, long) = steps.fold((f64::INFINITY, 0.0f64), |(a, b), h| (a.min(h), b.max(h)));
        if long <= 2.0 * short {
            return (first, m);
        }
        // The first of the stencils around interval i (the usual one, then shifted
        // right and left, then of three nodes) that does not amplify, else linear.
        let mid = 0.5 * (self.s[i] + self.s[i + 1]);
        let amplification = |(i0, n): (usize, usize)| -> f64 {
            lagrange_weights(&self.s[i0..i0 + n], mid).iter().map(|w| w.abs()).sum()
        };
        let candidates = [(Some(first), m), (Some(i), 4), (i.checked_sub(2), 4), (i.checked_sub(1), 3), (Some(i), 3)];
        candidates
            .into_iter()
            .filter_map(|(i0, n)| Some((i0?, n)))
            .filter(|&(i0, n)| n <= m && i0 >= lo && i0 + n - 1 <= hi)
            .find(|&st| amplification(st) <= MOST_AMPLIFICATION)
            .unwrap_or((i, 2))
    }

    /// Whether interval i is a break's bracket.
    pub fn is_break(&self, i: usize) -> bool {
        self.breaks.binary_search(&i).is_ok()
    }

    /// Whether s lies strictly inside interval i and that is a break's bracket (where
    /// the coefficients jump from one side's to the other's).
    pub fn inside_break(&self, i: usize, s: f64) -> bool {
        s > self.s[i] && s < self.s[i + 1] && self.is_break(i)
    }

    /// First and last node of the smooth segment that holds interval i (between the
    /// breaks and kinks around it; a break interval is a segment of its own two nodes).
    pub fn segment(&self, i: usize) -> (usize, usize) {
        let last = self.s.len() - 1;
        let (mut lo, mut hi) = (0, last);
        if !self.breaks.is_empty() {
            // First break at or after i.
            let at = self.breaks.partition_point(|&b| b < i);
            if self.breaks.get(at) == Some(&i) {
                return (i, i + 1);
            }
            lo = if at == 0 { 0 } else { self.breaks[at - 1] + 1 };
            hi = self.breaks.get(at).copied().unwrap_or(last);
        }
        if !self.kinks.is_empty() {
            // Kinks at or before node i, and at or after node i + 1.
            let at = self.kinks.partition_point(|&k| k <= i);
            if at > 0 {
                lo = lo.max(self.kinks[at - 1]);
            }
            if let Some(&k) = self.kinks.get(at) {
                hi = hi.min(k);
            }
        }
        (lo, hi)
    }

    /// Interpolates any node-major K-array with weights from [`Constraints::weights`]
    /// into `dst` (K entries).
    pub fn apply(&self, w: &(usize, usize, [f64; 4]), src: &[f64], dst: &mut [f64]) {
        let (i0, m, w) = w;
        let k = self.k;
        let dst = &mut dst[..k];
        if *m == 4 {
            // The four nodes' rows side by side, one pass (the same sums in the same order).
            let [r0, r1, r2, r3]: [&[f64]; 4] = std::array::from_fn(|p| &src[(i0 + p) * k..(i0 + p + 1) * k]);
            for (j, d) in dst.iter_mut().enumerate() {
                *d = 0.0 + w[0] * r0[j] + w[1] * r1[j] + w[2] * r2[j] + w[3] * r3[j];
            }
            return;
        }
        for (p, row) in src[i0 * k..(i0 + m) * k].chunks_exact(k).enumerate() {
            if p == 0 {
                // 0 + w·v, as the sum from zero (the sign of a zero kept): no fill first.
                for (d, v) in dst.iter_mut().zip(row) {
                    *d = 0.0 + w[0] * v;
                }
            } else {
                for (d, v) in dst.iter_mut().zip(row) {
                    *d += w[p] * v;
                }
            }
        }
        if *m == 0 {
            dst.fill(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slice_keeps_its_nodes_rows_and_the_breaks_and_kinks_inside() {
        let s: Vec<f64> = (0..8).map(|i| i as f64).collect();
        let mut c = Constraints::new(s, vec![-1.0, -2.0], vec![1.0, 2.0]);
        c.m = 1;
        c.e = (0..16).map(|v| v as f64).collect();
        for (i, a) in c.a.iter_mut().enumerate() {
            *a = i as f64;
        }
        (c.breaks, c.kinks) = (vec![1, 4, 6], vec![2, 5, 7]);
        let p = c.slice(2, 5);
        assert_eq!(p.s, vec![2.0, 3.0, 4.0, 5.0]);
        assert_eq!(p.a, (4..12).map(|v| v as f64).collect::<Vec<_>>());
        assert_eq!(p.e, (4..12).map(|v| v as f64).collect::<Vec<_>>());
        assert_eq!((p.lo.len(), p.hi[7]), (8, 2.0));
        // Break 4 (interval [4, 5]) is inside, 6 is past the last node and 1 before;
        // kinks 2 and 5 are nodes of the slice.
        assert_eq!((&p.breaks, &p.kinks), (&vec![2], &vec![0, 3]));
        assert!(p.validate().is_ok());
    }

    /// Rows on the grid `s`, [`Constraints::rough`] or not.
    fn rows_on(s: &[f64], rough: bool) -> Constraints {
        Constraints { rough, ..Constraints::new(s.to_vec(), vec![-1.0], vec![1.0]) }
    }

    /// A rough row on `s`, 1 at every node but `at`, 1 + `bump` there: interpolated
    /// over every interval, how far it strays from 1 at most.
    fn largest_stray(s: &[f64], at: usize, bump: f64) -> f64 {
        let mut c = rows_on(s, true);
        c.a.fill(1.0);
        c.a[at] += bump;
        let mut p = Point::default();
        let mut worst = 0.0f64;
        for i in 0..s.len() - 1 {
            for f in 1..16 {
                c.interpolate_in(i, s[i] + (s[i + 1] - s[i]) * f as f64 / 16.0, &mut p);
                worst = worst.max((p.a[0] - 1.0).abs());
            }
        }
        worst
    }

    #[test]
    fn interpolating_rough_rows_next_to_a_cluster_of_nodes_does_not_amplify_them() {
        let bump = 1e-3;
        // Even steps: the usual four-node stencils.
        let even: Vec<f64> = (0..8).map(f64::from).collect();
        let usual = [0, 0, 1, 2, 3, 4, 4].map(|i0| (i0, 4));
        for rough in [false, true] {
            assert_eq!((0..7).map(|i| rows_on(&even, rough).stencil(i)).collect::<Vec<_>>(), usual);
        }
        assert!(largest_stray(&even, 3, bump) <= 1.25 * bump);
        // Two nodes 1e-3 apart beside steps of 1 (kinks' nodes in a coarse stretch): the
        // stencil over [1.001, 2] through 1 and 1.001 has weights near 190. Smooth rows
        // keep it (accurate for them), rough ones shift it.
        let cluster = [0.0, 1.0, 1.001, 2.0, 3.0, 4.0, 5.0];
        assert_eq!((rows_on(&cluster, false).stencil(2), rows_on(&cluster, true).stencil(2)), ((1, 4), (2, 4)));
        for at in 0..cluster.len() {
            let stray = largest_stray(&cluster, at, bump);
            assert!(stray <= MOST_AMPLIFICATION * bump, "bump at node {at}: strays by {stray}");
        }
        // A long step between two clusters: no stencil but the linear one is tame.
        let between = [0.0, 0.001, 1.0, 1.001];
        assert_eq!(rows_on(&between, true).stencil(1), (1, 2));
        for at in 0..between.len() {
            assert!(largest_stray(&between, at, bump) <= MOST_AMPLIFICATION * bump);
        }
    }

    #[test]
    fn a_non_finite_coefficient_or_empty_bounds_anywhere_is_named() {
        // 13 nodes × 3 rows: entries in the vectorised chunks and in the remainder.
        let s: Vec<f64> = (0..13).map(|i| i as f64).collect();
        let base = Constraints::new(s, vec![-1.0; 3], vec![1.0; 3]);
        assert!(base.validate().is_ok());
        for at in 0..base.a.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for which in 0..4 {
                    let mut c = base.clone();
                    [&mut c.a, &mut c.b, &mut c.c, &mut c.d][which][at] = bad;
                    let e = c.validate().expect_err("refused").to_string();
                    let want = format!("constraint {} has a non-finite coefficient at s = {}", at % 3, at / 3);
                    assert!(e.contains(&want), "{e}");
                }
            }
            let mut c = base.clone();
            c.lo[at] = 2.0;
            let e = c.validate().expect_err("refused").to_string();
            assert!(e.contains(&format!("constraint {}: bounds [2, 1] are empty at s = {}", at % 3, at / 3)), "{e}");
            // A free variable's coefficient (two free variables: the second's).
            let mut c = base.clone();
            (c.m, c.e) = (2, vec![0.5; 2 * base.a.len()]);
            c.validate().unwrap();
            c.e[2 * at + 1] = f64::NAN;
            let e = c.validate().expect_err("refused");
            assert_eq!(e, ToppError::NonFinite { s: (at / 3) as f64, constraint: at % 3 });
        }
    }
}
