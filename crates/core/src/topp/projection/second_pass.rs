//! The second pass of [`super::circuits`]: the kept rows at every node. The path is
//! cut into parts, each filled on a thread of its own (`crate::par`) as one pass
//! would fill it, and the parts are joined so that each row keeps its sign across the
//! seams as it does from node to node: a row's null vector is unique up to scale, so
//! a part whose first one points against the last before it is negated whole; the
//! seam is then tested for kinks like any pair of nodes. A refinement of the grid
//! keeps the rows it had in their own arrays and fills in only its new nodes
//! ([`insert_nodes`]); no null vector is kept per node (for two six-joint arms they
//! would take more memory than the rows, and memory first touched costs about as much
//! as filling it: 0.6 ms per MB here).

use std::ops::Range;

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

/// What a part found besides its rows: each subset's first and last null vectors in
/// it with their nodes (what the seams are joined by), and the kinks between its nodes.
struct Part {
    nodes: Range<usize>,
    first: Vec<f64>,
    first_nodes: Vec<Option<usize>>,
    last: Vec<f64>,
    last_nodes: Vec<Option<usize>>,
    kinks: Vec<(usize, f64)>,
}

/// A part's share of the output, written in place: its nodes' rows (node-major, as
/// [`Constraints`] holds them).
struct Piece<'a> {
    a: &'a mut [f64],
    b: &'a mut [f64],
    c: &'a mut [f64],
    d: &'a mut [f64],
    lo: &'a mut [f64],
    hi: &'a mut [f64],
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

impl Rows<'_> {
    fn null_vectors(&self) -> NullVectors<'_> {
        let mut nv = NullVectors::new(self.moving, self.subsets.to_vec(), self.size);
        nv.kinks = Some(Vec::new());
        nv
    }
}

/// Every node's rows into `out` (its arrays as long as c's nodes take): returns the
/// kinks between nodes, as [`NullVectors::accept`] finds them.
pub(super) fn fill_all(c: &Constraints, rows: &Rows, out: &mut Constraints) -> Vec<(usize, f64)> {
    let parts = crate::par::split(c.nodes(), FILL_PART);
    fill_parts(c, rows, out, parts).0
}

/// [`fill_all`] in the parts `parts` (consecutive, covering every node), each on a
/// thread of its own: also how many (part, subset) pairs were negated to join.
fn fill_parts(
    c: &Constraints,
    rows: &Rows,
    out: &mut Constraints,
    parts: Vec<Range<usize>>,
) -> (Vec<(usize, f64)>, usize) {
    let kp = out.k;
    let found = {
        // Each array cut where the parts meet.
        let (mut a, mut b, mut cc, mut d) = (&mut out.a[..], &mut out.b[..], &mut out.c[..], &mut out.d[..]);
        let (mut lo, mut hi) = (&mut out.lo[..], &mut out.hi[..]);
        let mut jobs = Vec::with_capacity(parts.len());
        for nodes in &parts {
            let m = nodes.len() * kp;
            let (pa, pb, pc, pd) = (front(&mut a, m), front(&mut b, m), front(&mut cc, m), front(&mut d, m));
            let (plo, phi) = (front(&mut lo, m), front(&mut hi, m));
            jobs.push((nodes.clone(), Piece { a: pa, b: pb, c: pc, d: pd, lo: plo, hi: phi }));
        }
        crate::par::map_parts(jobs, |(nodes, mut piece)| fill_part(c, rows, kp, nodes, &mut piece))
    };
    join(c, rows, found, out)
}

/// The first `len` entries of `v`, cut off it.
fn front<'a>(v: &mut &'a mut [f64], len: usize) -> &'a mut [f64] {
    let (head, tail) = std::mem::take(v).split_at_mut(len);
    *v = tail;
    head
}

/// Nodes `nodes`' rows (`kp` of them) into `piece`, as one pass from the first of them
/// fills them.
fn fill_part(c: &Constraints, rows: &Rows, kp: usize, nodes: Range<usize>, piece: &mut Piece) -> Part {
    let mut nv = rows.null_vectors();
    let mut node = NodeRows::new(kp);
    let (nq, size) = (rows.subsets.len(), rows.size);
    let (mut first, mut first_nodes) = (vec![0.0; nq * size], vec![None; nq]);
    for (l, i) in nodes.clone().enumerate() {
        node.fill(c, i, rows.fixed, &mut nv);
        piece.set(l, kp, &node.view());
        // Each subset's first null vector here, once it has one.
        if first_nodes.contains(&None) {
            for q in 0..nq {
                if first_nodes[q].is_none() && nv.last_nodes()[q] == Some(i) {
                    first_nodes[q] = Some(i);
                    first[q * size..(q + 1) * size].copy_from_slice(&nv.normals()[q * size..(q + 1) * size]);
                }
            }
        }
    }
    Part {
        nodes,
        first,
        first_nodes,
        last: nv.normals().to_vec(),
        last_nodes: nv.last_nodes().to_vec(),
        kinks: nv.kinks.take().unwrap_or_default(),
    }
}

/// The parts (in order, covering every node), written into `out`, joined there: each
/// subset's sign kept across the seams. Returns the kinks (the parts' and the seams')
/// and how many (part, subset) pairs were negated.
fn join(c: &Constraints, rows: &Rows, parts: Vec<Part>, out: &mut Constraints) -> (Vec<(usize, f64)>, usize) {
    let (kp, kf, nq, size) = (out.k, rows.fixed.len(), rows.subsets.len(), rows.size);
    let (mut kinks, mut negated) = (Vec::new(), 0);
    // Each subset's last null vector before the part being joined, and its node.
    let (mut last, mut last_node) = (vec![0.0; nq * size], vec![None; nq]);
    for mut p in parts {
        for q in 0..nq {
            let y = q * size..(q + 1) * size;
            if let (Some(f), Some(prev)) = (p.first_nodes[q], last_node[q]) {
                let dot: f64 = p.first[y.clone()].iter().zip(&last[y.clone()]).map(|(a, b)| a * b).sum();
                if dot < 0.0 {
                    negated += 1;
                    p.first[y.clone()].iter_mut().chain(&mut p.last[y.clone()]).for_each(|v| *v = -*v);
                    for i in p.nodes.clone() {
                        let at = i * kp + kf + q;
                        for v in [&mut out.a, &mut out.b, &mut out.c, &mut out.d] {
                            v[at] = -v[at];
                        }
                    }
                }
                kinks_between(
                    c,
                    rows.moving,
                    &rows.subsets[q],
                    (prev, &last[y.clone()]),
                    (f, &p.first[y.clone()]),
                    &mut kinks,
                );
            }
            if let Some(node) = p.last_nodes[q] {
                last_node[q] = Some(node);
                last[y.clone()].copy_from_slice(&p.last[y]);
            }
        }
        kinks.append(&mut p.kinks);
    }
    (kinks, negated)
}

/// Fewest new nodes' runs a thread fills on a refinement.
const RUNS_PART: usize = 16;

/// `known`'s rows (projected on a grid whose every node is one of c's, with the same
/// rows), with c's other nodes' rows filled in between them, in place: `known`'s arrays
/// grow (into the room [`with_room`] left) and its nodes move up to their places, so
/// a refinement touches only the memory its new nodes take. Each run of new nodes is
/// signed from the known node before it, as one pass would sign it; the kinks are
/// those `found` between known nodes still side by side and those around the new
/// nodes. None where some known node is not one of c's.
pub(super) fn insert_nodes(
    c: &Constraints,
    rows: &Rows,
    mut known: Constraints,
    found: &[(usize, f64)],
) -> Option<(Constraints, Vec<(usize, f64)>)> {
    let (n, n0, kp) = (c.nodes(), known.nodes(), known.k);
    // Where each known node is in c (both grids increase).
    let mut at = Vec::with_capacity(n0);
    let mut from = 0;
    for &x in &known.s {
        from += c.s[from..].partition_point(|&v| v < x);
        if c.s.get(from) != Some(&x) {
            return None;
        }
        at.push(from);
    }
    for v in [&mut known.a, &mut known.b, &mut known.c, &mut known.d, &mut known.lo, &mut known.hi] {
        v.resize(n * kp, 0.0);
        // From the last node down, so no node is overwritten before it has moved.
        for p in (0..n0).rev().filter(|&p| at[p] != p) {
            v.copy_within(p * kp..(p + 1) * kp, at[p] * kp);
        }
    }
    let mut out = known;
    out.s.clone_from(&c.s);
    (out.breaks, out.kinks) = (c.breaks.clone(), c.kinks.clone());
    let mut kinks: Vec<(usize, f64)> =
        found.iter().filter(|&&(p, _)| p + 1 < n0 && at[p + 1] == at[p] + 1).map(|&(p, x)| (at[p], x)).collect();
    // The runs of new nodes, each between two known ones (the grids share their ends).
    let runs: Vec<Range<usize>> = at.windows(2).filter(|w| w[1] > w[0] + 1).map(|w| w[0] + 1..w[1]).collect();
    let filled = crate::par::map_ranges(runs.len(), RUNS_PART, |part| {
        let (mut node, mut nv) = (NodeRows::new(kp), rows.null_vectors());
        runs[part]
            .iter()
            .map(|run| {
                nv.restart();
                take_known(c, rows, &out, run.start - 1, &mut nv);
                let mut fresh = Vec::with_capacity(6 * run.len() * kp);
                for i in run.clone() {
                    node.fill(c, i, rows.fixed, &mut nv);
                    let v = node.view();
                    for x in [v.a, v.b, v.c, v.d, v.lo, v.hi] {
                        fresh.extend_from_slice(x);
                    }
                }
                take_known(c, rows, &out, run.end, &mut nv);
                (fresh, nv.kinks.as_mut().map(std::mem::take).unwrap_or_default())
            })
            .collect::<Vec<_>>()
    });
    let Constraints { a, b, c: cc, d, lo, hi, .. } = &mut out;
    let mut whole = Piece { a, b, c: cc, d, lo, hi };
    for (run, (fresh, mut found)) in runs.iter().zip(filled.into_iter().flatten()) {
        for (l, i) in run.clone().enumerate() {
            let row = |t: usize| &fresh[(6 * l + t) * kp..(6 * l + t + 1) * kp];
            whole.set(i, kp, &View { a: row(0), b: row(1), c: row(2), d: row(3), lo: row(4), hi: row(5) });
        }
        kinks.append(&mut found);
    }
    Some((out, kinks))
}

/// Each subset's null vector at node i, whose rows `out` already holds, signed as its
/// row there is, taken as the last (`nv.accept`: a kink since the last is found).
fn take_known(c: &Constraints, rows: &Rows, out: &Constraints, i: usize, nv: &mut NullVectors) {
    let kf = rows.fixed.len();
    let mut y = [0.0f64; 32];
    for q in 0..rows.subsets.len() {
        let y = &mut y[..rows.size];
        let Some(row) = nv.signed_row(c, i, q, y) else { continue };
        let at = out.index(i, kf + q);
        let held = [out.a[at], out.b[at], out.c[at], out.d[at]];
        if row.iter().zip(held).map(|(u, v)| u * v).sum::<f64>() < 0.0 {
            y.iter_mut().for_each(|v| *v = -*v);
        }
        nv.accept(c, i, q, y);
    }
}

/// The room [`with_room`] leaves for a refinement's new nodes: 1/`ROOM` of the nodes
/// (and 256).
pub(super) const ROOM: usize = 8;

/// A projection's output for c's nodes, with room for a refinement's new nodes
/// ([`ROOM`]) that costs nothing until they are written: memory not yet touched is
/// only reserved.
pub(super) fn with_room(c: &Constraints, lo: &[f64], hi: &[f64]) -> Constraints {
    let (n, kp) = (c.nodes(), lo.len());
    let room = (n + n / ROOM + 256) * kp;
    let filled = |value: Option<&[f64]>| {
        let mut v = Vec::with_capacity(room);
        match value {
            Some(x) => (0..n).for_each(|_| v.extend_from_slice(x)),
            None => v.resize(n * kp, 0.0),
        }
        v
    };
    let mut out = Constraints::new(Vec::new(), Vec::new(), Vec::new());
    out.s.clone_from(&c.s);
    out.k = kp;
    (out.a, out.b, out.c, out.d) = (filled(None), filled(None), filled(None), filled(None));
    (out.lo, out.hi) = (filled(Some(lo)), filled(Some(hi)));
    (out.breaks, out.kinks, out.rough) = (c.breaks.clone(), c.kinks.clone(), true);
    out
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
        let blank = || with_room(&c, &vec![-1.0; kp], &vec![1.0; kp]);
        let (mut one, mut many) = (blank(), blank());
        let (kinks_one, _) = fill_parts(&c, &spec, &mut one, std::iter::once(0..n).collect());
        let bounds = [0, 1, 3, n / 5, n / 3, n / 2, 2 * n / 3, n - 2, n];
        let parts = bounds.windows(2).map(|w| w[0]..w[1]).collect();
        let (kinks_many, negated) = fill_parts(&c, &spec, &mut many, parts);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs()));
        for (what, x, y) in
            [("a", &one.a, &many.a), ("b", &one.b, &many.b), ("c", &one.c, &many.c), ("d", &one.d, &many.d)]
        {
            assert_eq!(x.len(), y.len());
            assert!(close(x, y), "{what}: the parts' rows differ from one pass's");
        }
        assert_eq!((&one.lo, &one.hi), (&many.lo, &many.hi));
        let (k1, k2) = (sorted(&kinks_one), sorted(&kinks_many));
        assert!(!k1.is_empty(), "the path has kinks to find");
        assert_eq!(k1.len(), k2.len(), "kinks {k1:?} vs {k2:?}");
        assert!(k1.iter().zip(&k2).all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() < 1e-12), "kinks");
        // Some part started against the one pass's sign and was negated to join.
        assert!(negated > 0, "no part was negated: the seams are not tested");
    }

    /// Kinks in order of s.
    fn sorted(k: &[(usize, f64)]) -> Vec<(usize, f64)> {
        let mut k = k.to_vec();
        k.sort_by(|a, b| a.1.total_cmp(&b.1));
        k
    }

    #[test]
    fn a_refinement_keeps_the_known_nodes_in_place_and_fills_the_new_ones_alike() {
        // The grid of 200 intervals, and its refinement with a node in every third
        // interval (and every other of the first twenty, runs of new nodes side by
        // side with known ones): filled in from the coarse projection (its nodes
        // moved up in its own arrays), the same rows and kinks as filled afresh.
        // The coarse grid's nodes are the fine one's, coefficients and all.
        let task = crate::task::reference::paper1989_6dof();
        let base = task.sample(200, 1.0).unwrap();
        let mut s = base.s.clone();
        s.extend(base.s.windows(2).step_by(3).map(|w| 0.5 * (w[0] + w[1])));
        s.extend(base.s.windows(2).take(20).map(|w| 0.75 * w[0] + 0.25 * w[1]));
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
        let moving: Vec<usize> =
            (0..k).filter(|&j| (0..fine.nodes()).any(|i| fine.free(i, j).iter().any(|&e| e != 0.0))).collect();
        let fixed: Vec<usize> = (0..k).filter(|j| !moving.contains(j)).collect();
        let subsets = crate::topp::projection::circuits::tests_subsets(moving.len(), m + 1);
        let spec = Rows { fixed: &fixed, moving: &moving, subsets: &subsets, size: m + 1 };
        let kp = fixed.len() + subsets.len();
        let blank = |c: &Constraints| with_room(c, &vec![-1.0; kp], &vec![1.0; kp]);
        let mut known = blank(&coarse);
        let found = fill_all(&coarse, &spec, &mut known);
        let room = known.a.capacity();
        let mut fresh = blank(&fine);
        let kinks_fresh = fill_all(&fine, &spec, &mut fresh);
        let Some((filled, kinks_filled)) = insert_nodes(&fine, &spec, known, &found) else {
            panic!("every coarse node is a fine one")
        };
        // In place: the arrays it had, grown into their room.
        assert_eq!(filled.a.capacity(), room, "the known arrays were reallocated");
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs()));
        for (x, y) in [(&fresh.a, &filled.a), (&fresh.b, &filled.b), (&fresh.c, &filled.c), (&fresh.d, &filled.d)] {
            assert!(x.len() == y.len() && close(x, y), "the rows differ");
        }
        assert_eq!((&fresh.lo, &fresh.hi, &fresh.s), (&filled.lo, &filled.hi, &filled.s));
        let (k1, k2) = (sorted(&kinks_fresh), sorted(&kinks_filled));
        assert!(!k1.is_empty(), "the path has kinks to find");
        assert_eq!(k1.len(), k2.len(), "kinks {k1:?} vs {k2:?}");
        assert!(k1.iter().zip(&k2).all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() < 1e-12), "kinks");
        // A grid that lacks a known node is not a refinement of it.
        let mut other = blank(&coarse);
        fill_all(&coarse, &spec, &mut other);
        let apart = task.sample(150, 1.0).unwrap().with_free_internal_forces();
        assert!(insert_nodes(&apart, &spec, other, &found).is_none());
    }
}
