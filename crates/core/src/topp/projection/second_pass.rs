//! The second pass of [`super::circuits`]: the kept rows at every node. The path is
//! cut into parts, each filled on a thread of its own (`crate::par`) as one pass
//! would fill it, and the parts are joined so that each row keeps its sign across the
//! seams as it does from node to node: a row's null vector is unique up to scale, so
//! a part whose first one points against the last before it is negated whole, rows
//! and null vectors; the seam is then tested for kinks like any pair of nodes.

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

/// One part's rows (node-major, as [`Constraints`] holds them), null vectors (as
/// [`super::Projected::normals`]) and kinks, filled as one pass fills them.
#[derive(Clone)]
struct Part {
    nodes: std::ops::Range<usize>,
    rows: Point,
    normals: Vec<f64>,
    last_nodes: Vec<Option<usize>>,
    kinks: Vec<(usize, f64)>,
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
    let parts = crate::par::map_ranges(anchors.len(), FILL_PART, |r| {
        let end = anchors.get(r.end).copied().unwrap_or(n);
        fill_part(c, rows, known.map(|k| (k, &copied[..])), out.k, anchors[r.start]..end)
    });
    join(c, rows, parts, out)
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

/// Nodes `nodes`' rows (`kp` of them), as one pass from the first of them fills them;
/// a node of `known` (`copied[i]`) copied from it.
fn fill_part(
    c: &Constraints,
    rows: &Rows,
    known: Option<(&Projected, &[Option<usize>])>,
    kp: usize,
    nodes: std::ops::Range<usize>,
) -> Part {
    let mut nv = NullVectors::new(rows.moving, rows.subsets.to_vec(), rows.size);
    nv.kinks = Some(Vec::new());
    let mut node = NodeRows::new(kp);
    let cap = nodes.len() * kp;
    let (nq, size) = (rows.subsets.len(), rows.size);
    let buf = || Vec::with_capacity(cap);
    let mut p = Part {
        nodes: nodes.clone(),
        rows: Point { a: buf(), b: buf(), c: buf(), d: buf(), lo: buf(), hi: buf() },
        normals: Vec::with_capacity(nodes.len() * nq * size),
        last_nodes: Vec::new(),
        kinks: Vec::new(),
    };
    for i in nodes {
        match known.and_then(|(k, copied)| Some((k, copied[i]?))) {
            Some((k, i2)) => {
                p.rows.extend_from(&k.constraints.node(i2));
                let y = &k.normals[i2 * nq * size..(i2 + 1) * nq * size];
                for q in 0..nq {
                    nv.accept(c, i, q, &y[q * size..(q + 1) * size]);
                }
            }
            None => {
                node.fill(c, i, rows.fixed, &mut nv);
                p.rows.extend_from(&node.view());
            }
        }
        p.normals.extend_from_slice(nv.normals());
    }
    p.last_nodes = nv.last_nodes().to_vec();
    p.kinks = nv.kinks.take().unwrap_or_default();
    p
}

/// The parts (in order, covering every node) joined into `out`, each subset's sign
/// kept across the seams; their null vectors and kinks, as [`fill_all`] returns them.
fn join(c: &Constraints, rows: &Rows, parts: Vec<Part>, out: &mut Constraints) -> (Vec<f64>, Vec<(usize, f64)>) {
    let (kp, kf, nq, size) = (out.k, rows.fixed.len(), rows.subsets.len(), rows.size);
    let per_node = nq * size;
    let mut normals = Vec::with_capacity(c.nodes() * per_node);
    let mut kinks = Vec::new();
    // Each subset's last null vector before the part being joined, and its node.
    let (mut last, mut last_node) = (vec![0.0; per_node], vec![None; nq]);
    for mut p in parts {
        let len = p.nodes.len();
        for q in 0..nq {
            let y = |l: usize| l * per_node + q * size..l * per_node + (q + 1) * size;
            // Where the part first took one (a null vector taken is never zero).
            let first = (0..len).find(|&l| p.normals[y(l)].iter().any(|&v| v != 0.0));
            let then = &last[q * size..(q + 1) * size];
            if let (Some(f), Some(prev)) = (first, last_node[q]) {
                let dot: f64 = p.normals[y(f)].iter().zip(then).map(|(a, b)| a * b).sum();
                if dot < 0.0 {
                    for l in 0..len {
                        p.normals[y(l)].iter_mut().for_each(|v| *v = -*v);
                        let (r, at) = (&mut p.rows, l * kp + kf + q);
                        (r.a[at], r.b[at], r.c[at], r.d[at]) = (-r.a[at], -r.b[at], -r.c[at], -r.d[at]);
                    }
                }
                let now = (p.nodes.start + f, &p.normals[y(f)]);
                kinks_between(c, rows.moving, &rows.subsets[q], (prev, then), now, &mut kinks);
            }
            // Before its first here a subset's last null vector is the one before.
            for l in 0..first.unwrap_or(len) {
                p.normals[y(l)].copy_from_slice(&last[q * size..(q + 1) * size]);
            }
            if let Some(node) = p.last_nodes[q] {
                last_node[q] = Some(node);
                last[q * size..(q + 1) * size].copy_from_slice(&p.normals[y(len - 1)]);
            }
        }
        out.set_rows(p.nodes.start * kp..p.nodes.end * kp, &p.rows.view());
        normals.extend_from_slice(&p.normals);
        kinks.append(&mut p.kinks);
    }
    (normals, kinks)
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
        let (normals_one, kinks_one) = join(&c, &spec, vec![fill_part(&c, &spec, None, kp, 0..n)], &mut one);
        let bounds = [0, 1, 3, n / 5, n / 3, n / 2, 2 * n / 3, n - 2, n];
        let parts: Vec<Part> = bounds.windows(2).map(|w| fill_part(&c, &spec, None, kp, w[0]..w[1])).collect();
        let local = parts.clone();
        let (normals_many, kinks_many) = join(&c, &spec, parts, &mut many);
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
        let per_node = subsets.len() * (m + 1);
        let negated = local[1..]
            .iter()
            .flat_map(|p| (0..subsets.len()).map(move |q| (p, q)))
            .filter(|&(p, q)| {
                let r = q * (m + 1)..(q + 1) * (m + 1);
                let own = &p.normals[r.clone()];
                let joined = &normals_one[p.nodes.start * per_node..][r];
                own.iter().zip(joined).map(|(a, b)| a * b).sum::<f64>() < 0.0
            })
            .count();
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
        let one = join(&fine, &spec, vec![fill_part(&fine, &spec, None, kp, 0..fine.nodes())], &mut fresh);
        // In parts from five of the copied nodes (the first the path's start).
        let (at, starts) = anchors(&fine, Some(&known));
        assert_eq!((starts[0], starts.len()), (0, 201));
        let cuts: Vec<usize> = [0, 1, 40, 41, 150].iter().map(|&p| starts[p]).chain([fine.nodes()]).collect();
        let parts = cuts.windows(2).map(|w| fill_part(&fine, &spec, Some((&known, &at[..])), kp, w[0]..w[1])).collect();
        let via = join(&fine, &spec, parts, &mut copied);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + x.abs()));
        for (x, y) in [(&fresh.a, &copied.a), (&fresh.b, &copied.b), (&fresh.c, &copied.c), (&fresh.d, &copied.d)] {
            assert!(x.len() == y.len() && close(x, y), "the rows differ");
        }
        assert!(close(&one.0, &via.0), "the null vectors differ");
        assert_eq!(one.1.len(), via.1.len(), "the kinks differ");
    }
}
