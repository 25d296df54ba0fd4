//! The second pass of [`super::circuits`]: the kept rows at every node. The path is
//! cut into parts, each filled on a thread of its own (`crate::par`) as one pass
//! would fill it, and the parts are joined so that each row keeps its sign across the
//! seams as it does from node to node: a row's null vector is unique up to scale, so
//! a part whose first one points against the last before it is negated whole, rows
//! and null vectors; the seam is then tested for kinks like any pair of nodes.

use std::ops::Range;

use super::Projected;
use super::null_vectors::{NullVectors, kinks_between};
use crate::topp::constraints::{Constraints, Point, View};

/// Fewest nodes a thread fills: a node's rows take tens of µs (about 110 rows for two
/// six-joint arms), a thread about as much as a node.
const FILL_PART: usize = 256;

/// One node's rows: the constraints λ never enters, then one per subset.
pub(super) struct NodeRows(pub Point);

impl NodeRows {
    pub fn new(k: usize) -> Self {
        let z = vec![0.0; k];
        Self(Point { a: z.clone(), b: z.clone(), c: z.clone(), d: z, lo: vec![-1.0; k], hi: vec![1.0; k] })
    }

    pub fn view(&self) -> View<'_> {
        self.0.view()
    }

    /// Node i's rows.
    pub fn fill(&mut self, c: &Constraints, i: usize, fixed: &[usize], rows: &mut NullVectors) {
        let (v, r) = (c.node(i), &mut self.0);
        for (p, &j) in fixed.iter().enumerate() {
            (r.a[p], r.b[p], r.c[p], r.d[p]) = (v.a[j], v.b[j], v.c[j], v.d[j]);
            (r.lo[p], r.hi[p]) = (v.lo[j], v.hi[j]);
        }
        let kf = fixed.len();
        for q in 0..rows.subsets.len() {
            let [a, b, cc, d] = rows.row(c, i, q);
            let p = kf + q;
            (r.a[p], r.b[p], r.c[p], r.d[p]) = (a, b, cc, d);
        }
    }
}

/// What a part found besides its rows: the node of each subset's last null vector in
/// it, and the kinks between its nodes.
struct Part {
    nodes: Range<usize>,
    last_nodes: Vec<Option<usize>>,
    kinks: Vec<(usize, f64)>,
}

/// A part's share of the output, written in place: its nodes' rows (node-major, as
/// [`Constraints`] holds them) and null vectors (as [`Projected::normals`]).
struct Piece<'a> {
    a: &'a mut [f64],
    b: &'a mut [f64],
    c: &'a mut [f64],
    d: &'a mut [f64],
    lo: &'a mut [f64],
    hi: &'a mut [f64],
    normals: &'a mut [f64],
}

impl Piece<'_> {
    /// Its `l`-th node's rows (`v`, `kp` of them).
    fn set(&mut self, l: usize, kp: usize, v: &View) {
        let r = l * kp..(l + 1) * kp;
        self.a[r.clone()].copy_from_slice(v.a);
        self.b[r.clone()].copy_from_slice(v.b);
        self.c[r.clone()].copy_from_slice(v.c);
        self.d[r.clone()].copy_from_slice(v.d);
        self.lo[r.clone()].copy_from_slice(v.lo);
        self.hi[r].copy_from_slice(v.hi);
    }
}

/// The subsets' rows: the rows `fixed`, then one per subset of `subsets` (`size`
/// members each, positions in `moving`).
pub(super) struct Rows<'a> {
    pub fixed: &'a [usize],
    pub moving: &'a [usize],
    pub subsets: &'a [Vec<usize>],
    pub size: usize,
}

/// Every node's rows into `out`: returns their null vectors at every node and the
/// kinks between nodes, as [`NullVectors::accept`] finds them. On a refinement of the
/// grid `known` was projected on (with the same rows), its nodes' rows and null
/// vectors are copied and only the new nodes filled, each part starting at one of
/// its nodes (so signed as it is).
pub(super) fn fill_all(
    c: &Constraints,
    rows: &Rows,
    known: Option<&Projected>,
    out: &mut Constraints,
) -> (Vec<f64>, Vec<(usize, f64)>) {
    let n = c.nodes();
    let (copied, anchors) = anchors(c, known);
    let parts = crate::par::split(anchors.len(), FILL_PART)
        .into_iter()
        .map(|r| anchors[r.start]..anchors.get(r.end).copied().unwrap_or(n))
        .collect();
    let (normals, kinks, _) = fill_parts(c, rows, known.map(|k| (k, &copied[..])), out, parts);
    (normals, kinks)
}

/// [`fill_all`] in the parts `parts` (consecutive, covering every node), each on a
/// thread of its own: also how many (part, subset) pairs were negated to join.
fn fill_parts(
    c: &Constraints,
    rows: &Rows,
    known: Option<(&Projected, &[Option<usize>])>,
    out: &mut Constraints,
    parts: Vec<Range<usize>>,
) -> (Vec<f64>, Vec<(usize, f64)>, usize) {
    let (kp, per_node) = (out.k, rows.subsets.len() * rows.size);
    let mut normals = vec![0.0; c.nodes() * per_node];
    let found = {
        // Each array cut where the parts meet.
        let (mut a, mut b, mut cc, mut d) = (&mut out.a[..], &mut out.b[..], &mut out.c[..], &mut out.d[..]);
        let (mut lo, mut hi, mut y) = (&mut out.lo[..], &mut out.hi[..], &mut normals[..]);
        let mut jobs = Vec::with_capacity(parts.len());
        for nodes in &parts {
            let (m, w) = (nodes.len() * kp, nodes.len() * per_node);
            let (pa, pb, pc, pd) = (front(&mut a, m), front(&mut b, m), front(&mut cc, m), front(&mut d, m));
            let (plo, phi, py) = (front(&mut lo, m), front(&mut hi, m), front(&mut y, w));
            let piece = Piece { a: pa, b: pb, c: pc, d: pd, lo: plo, hi: phi, normals: py };
            jobs.push((nodes.clone(), piece));
        }
        crate::par::map_parts(jobs, |(nodes, mut piece)| fill_part(c, rows, known, kp, nodes, &mut piece))
    };
    let (kinks, negated) = join(c, rows, found, out, &mut normals);
    (normals, kinks, negated)
}

/// The first `len` entries of `v`, cut off it.
fn front<'a>(v: &mut &'a mut [f64], len: usize) -> &'a mut [f64] {
    let (head, tail) = std::mem::take(v).split_at_mut(len);
    *v = tail;
    head
}

/// Each node's node in `known` (None where it is new), and the nodes a part may start
/// at: every node afresh, the copied ones on a refinement.
fn anchors(c: &Constraints, known: Option<&Projected>) -> (Vec<Option<usize>>, Vec<usize>) {
    let n = c.nodes();
    // Both grids increase.
    let mut from = 0;
    let copied: Vec<Option<usize>> = (0..n)
        .map(|i| {
            let kn = &known?.constraints.s;
            from += kn[from..].partition_point(|&x| x < c.s[i]);
            (kn.get(from) == Some(&c.s[i])).then_some(from)
        })
        .collect();
    let anchors = match known {
        Some(_) => (0..n).filter(|&i| copied[i].is_some()).collect(),
        None => (0..n).collect(),
    };
    (copied, anchors)
}

/// Nodes `nodes`' rows (`kp` of them) into `piece`, as one pass from the first of them
/// fills them; a node of `known` (`copied[i]`) copied from it.
fn fill_part(
    c: &Constraints,
    rows: &Rows,
    known: Option<(&Projected, &[Option<usize>])>,
    kp: usize,
    nodes: Range<usize>,
    piece: &mut Piece,
) -> Part {
    let mut nv = NullVectors::new(rows.moving, rows.subsets.to_vec(), rows.size);
    nv.kinks = Some(Vec::new());
    let mut node = NodeRows::new(kp);
    let per_node = rows.subsets.len() * rows.size;
    for (l, i) in nodes.clone().enumerate() {
        match known.and_then(|(k, copied)| Some((k, copied[i]?))) {
            Some((k, i2)) => {
                piece.set(l, kp, &k.constraints.node(i2));
                let y = &k.normals[i2 * per_node..(i2 + 1) * per_node];
                for q in 0..rows.subsets.len() {
                    nv.accept(c, i, q, &y[q * rows.size..(q + 1) * rows.size]);
                }
            }
            None => {
                node.fill(c, i, rows.fixed, &mut nv);
                piece.set(l, kp, &node.view());
            }
        }
        piece.normals[l * per_node..(l + 1) * per_node].copy_from_slice(nv.normals());
    }
    Part { nodes, last_nodes: nv.last_nodes().to_vec(), kinks: nv.kinks.take().unwrap_or_default() }
}

/// The parts (in order, covering every node), written into `out` and `normals`,
/// joined there: each subset's sign kept across the seams. Returns the kinks (the
/// parts' and the seams') and how many (part, subset) pairs were negated.
fn join(
    c: &Constraints,
    rows: &Rows,
    parts: Vec<Part>,
    out: &mut Constraints,
    normals: &mut [f64],
) -> (Vec<(usize, f64)>, usize) {
    let (kp, kf, nq, size) = (out.k, rows.fixed.len(), rows.subsets.len(), rows.size);
    let per_node = nq * size;
    let (mut kinks, mut negated) = (Vec::new(), 0);
    // Each subset's last null vector before the part being joined, and its node.
    let (mut last, mut last_node) = (vec![0.0; per_node], vec![None; nq]);
    for mut p in parts {
        for q in 0..nq {
            let y = |i: usize| i * per_node + q * size..i * per_node + (q + 1) * size;
            // Where the part first took one (a null vector taken is never zero).
            let first = p.nodes.clone().find(|&i| normals[y(i)].iter().any(|&v| v != 0.0));
            let then = &last[q * size..(q + 1) * size];
            if let (Some(f), Some(prev)) = (first, last_node[q]) {
                let dot: f64 = normals[y(f)].iter().zip(then).map(|(a, b)| a * b).sum();
                if dot < 0.0 {
                    negated += 1;
                    for i in p.nodes.clone() {
                        normals[y(i)].iter_mut().for_each(|v| *v = -*v);
                        let at = i * kp + kf + q;
                        for v in [&mut out.a, &mut out.b, &mut out.c, &mut out.d] {
                            v[at] = -v[at];
                        }
                    }
                }
                kinks_between(c, rows.moving, &rows.subsets[q], (prev, then), (f, &normals[y(f)]), &mut kinks);
            }
            // Before its first here a subset's last null vector is the one before.
            for i in p.nodes.start..first.unwrap_or(p.nodes.end) {
                normals[y(i)].copy_from_slice(&last[q * size..(q + 1) * size]);
            }
            if let Some(node) = p.last_nodes[q] {
                last_node[q] = Some(node);
                last[q * size..(q + 1) * size].copy_from_slice(&normals[y(p.nodes.end - 1)]);
            }
        }
        kinks.append(&mut p.kinks);
    }
    (kinks, negated)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_joined_are_one_pass_with_each_sign_kept_across_the_seams() {
        // The six-joint reference task with its six internal forces free, every one of
        // the 792 subsets, filled in one part and in eight (some a node or two long):
        // the seams are what is tested, not the threads.
        let task = crate::task::reference::paper1989_6dof();
        let c = task.sample(300, 1.0).unwrap().with_free_internal_forces();
        let (k, m, n) = (c.k, c.m, c.nodes());
        let moving: Vec<usize> = (0..k).filter(|&j| (0..n).any(|i| c.free(i, j).iter().any(|&e| e != 0.0))).collect();
        let fixed: Vec<usize> = (0..k).filter(|j| !moving.contains(j)).collect();
        let subsets = crate::topp::projection::circuits::tests_subsets(moving.len(), m + 1);
        let spec = Rows { fixed: &fixed, moving: &moving, subsets: &subsets, size: m + 1 };
        let kp = fixed.len() + subsets.len();
        let blank = || Constraints::new(c.s.clone(), vec![-1.0; kp], vec![1.0; kp]);
        let (mut one, mut many) = (blank(), blank());
        let (normals_one, kinks_one, _) = fill_parts(&c, &spec, None, &mut one, std::iter::once(0..n).collect());
        let bounds = [0, 1, 3, n / 5, n / 3, n / 2, 2 * n / 3, n - 2, n];
        let parts = bounds.windows(2).map(|w| w[0]..w[1]).collect();
        let (normals_many, kinks_many, negated) = fill_parts(&c, &spec, None, &mut many, parts);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs()));
        for (what, x, y) in
            [("a", &one.a, &many.a), ("b", &one.b, &many.b), ("c", &one.c, &many.c), ("d", &one.d, &many.d)]
        {
            assert_eq!(x.len(), y.len());
            assert!(close(x, y), "{what}: the parts' rows differ from one pass's");
        }
        assert_eq!((&one.lo, &one.hi), (&many.lo, &many.hi));
        assert!(close(&normals_one, &normals_many), "null vectors");
        let kinks = |k: &[(usize, f64)]| {
            let mut k = k.to_vec();
            k.sort_by(|a, b| a.1.total_cmp(&b.1));
            k
        };
        let (k1, k2) = (kinks(&kinks_one), kinks(&kinks_many));
        assert!(!k1.is_empty(), "the path has kinks to find");
        assert_eq!(k1.len(), k2.len(), "kinks {k1:?} vs {k2:?}");
        assert!(k1.iter().zip(&k2).all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() < 1e-12), "kinks");
        // Some part started against the one pass's sign and was negated to join.
        assert!(negated > 0, "no part was negated: the seams are not tested");
    }

    #[test]
    fn a_refinement_copies_the_known_nodes_and_fills_the_new_ones_alike() {
        // The grid of 200 intervals, and its refinement with a node in every third
        // interval: filled from the coarse projection (its nodes copied, in parts
        // starting at them), the same rows and null vectors as filled afresh.
        // The coarse grid's nodes are the fine one's, coefficients and all.
        let task = crate::task::reference::paper1989_6dof();
        let base = task.sample(200, 1.0).unwrap();
        let mut s = base.s.clone();
        s.extend(base.s.windows(2).step_by(3).map(|w| 0.5 * (w[0] + w[1])));
        s.sort_by(f64::total_cmp);
        let fine = task.sample_at(s, 1.0).unwrap().with_free_internal_forces();
        let shared: Vec<usize> = (0..fine.nodes()).filter(|&i| base.s.contains(&fine.s[i])).collect();
        let (k, m) = (fine.k, fine.m);
        let mut coarse = Constraints::new(shared.iter().map(|&i| fine.s[i]).collect(), vec![0.0; k], vec![0.0; k]);
        coarse.m = m;
        for v in [&mut coarse.a, &mut coarse.b, &mut coarse.c, &mut coarse.d, &mut coarse.lo, &mut coarse.hi] {
            v.clear();
        }
        for &i in &shared {
            let r = fine.range(i, 0..k);
            coarse.a.extend_from_slice(&fine.a[r.clone()]);
            coarse.b.extend_from_slice(&fine.b[r.clone()]);
            coarse.c.extend_from_slice(&fine.c[r.clone()]);
            coarse.d.extend_from_slice(&fine.d[r.clone()]);
            coarse.lo.extend_from_slice(&fine.lo[r.clone()]);
            coarse.hi.extend_from_slice(&fine.hi[r.clone()]);
            coarse.e.extend_from_slice(&fine.e[r.start * m..r.end * m]);
        }
        let (k, m) = (fine.k, fine.m);
        let moving: Vec<usize> =
            (0..k).filter(|&j| (0..fine.nodes()).any(|i| fine.free(i, j).iter().any(|&e| e != 0.0))).collect();
        let fixed: Vec<usize> = (0..k).filter(|j| !moving.contains(j)).collect();
        let subsets = crate::topp::projection::circuits::tests_subsets(moving.len(), m + 1);
        let spec = Rows { fixed: &fixed, moving: &moving, subsets: &subsets, size: m + 1 };
        let kp = fixed.len() + subsets.len();
        let blank = |c: &Constraints| Constraints::new(c.s.clone(), vec![-1.0; kp], vec![1.0; kp]);
        let mut known = blank(&coarse);
        let (normals, _) = fill_all(&coarse, &spec, None, &mut known);
        let known = Projected { constraints: known, rows: Vec::new(), kinks: Vec::new(), normals };
        let (mut fresh, mut copied) = (blank(&fine), blank(&fine));
        let one = fill_parts(&fine, &spec, None, &mut fresh, std::iter::once(0..fine.nodes()).collect());
        // In parts from five of the copied nodes (the first the path's start).
        let (at, starts) = anchors(&fine, Some(&known));
        assert_eq!((starts[0], starts.len()), (0, 201));
        let cuts: Vec<usize> = [0, 1, 40, 41, 150].iter().map(|&p| starts[p]).chain([fine.nodes()]).collect();
        let parts = cuts.windows(2).map(|w| w[0]..w[1]).collect();
        let via = fill_parts(&fine, &spec, Some((&known, &at[..])), &mut copied, parts);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs()));
        for (x, y) in [(&fresh.a, &copied.a), (&fresh.b, &copied.b), (&fresh.c, &copied.c), (&fresh.d, &copied.d)] {
            assert!(x.len() == y.len() && close(x, y), "the rows differ");
        }
        assert!(close(&one.0, &via.0), "the null vectors differ");
        assert_eq!(one.1.len(), via.1.len(), "the kinks differ");
    }
}
