//! Several free variables (m ≥ 2, the six internal forces of rigid grasps) projected
//! out exactly: the generalisation of the pair rows.
//!
//! With rows `lo_j ≤ r_j + e_jᵀλ ≤ hi_j`, λ ∈ Rᵐ, some λ meets them all iff every
//! combination Σ y_j·(row j) with Σ y_j·e_j = 0 holds (Farkas), and it suffices to take
//! the extreme ones: the *circuits* of E's rows, minimal dependent sets S with their
//! null vector y (yᵀE_S = 0, unique up to scale). With E of rank ρ on the rows λ
//! enters, every circuit lies in a (ρ+1)-subset whose null vector is unique, so
//!
//! ```text
//!   Σ_{j∈S} y_j·r_j  ∈  Σ_{j∈S} y_j·[lo_j, hi_j]        for every (ρ+1)-subset S
//! ```
//!
//! (interval arithmetic) is exactly the projection. For m = 1 these are the pair rows
//! of [`super::project_one`]; for two six-joint arms C(12, 7) = 792 of them. Each is
//! scaled like a pair row to bounds [−1, 1], its null vector's sign kept from node to
//! node so that interpolation between nodes stays a blend of the same row
//! (`null_vectors`).
//!
//! Most subsets never bound anything. At every node the rows that give α or β anywhere
//! from rest to the node's maximum velocity curve, and those that end it, are kept
//! (`envelope`); the rest are dropped: about 110 of 792 on the six-joint tasks. (Between
//! nodes a dropped row could still bound by a hair; the plan's own check between knots,
//! which solves for λ against the original rows, is what promises the limits.)
//!
//! A kept row's bound Σ|y_j|·rad_j has a kink where some y_j changes sign. Between
//! nodes, interpolation would round it off (up to 1e-4 of a limit at N = 1000), so
//! each kink inside an interval is reported ([`Projected::kinks`]: the plan puts a node
//! there), and one next to a node makes that node a stencil boundary
//! ([`Constraints::kinks`]).

use super::envelope::bounding;
use super::null_vectors::{MAX_MOVING, NullVectors, rank};
use super::second_pass::{NodeRows, ROOM, Rows, fill_all, insert_nodes, with_room};
use super::{Projected, ToppError};
use crate::topp::constraints::Constraints;

/// Nearest a kink comes to a node, in mean grid steps, before that node stands for it
/// (the rounding it leaves is about that fraction of the one it had).
pub const KINK_GAP: f64 = 1e-3;

/// Fewest nodes the first pass searches on a thread of its own: a node's search (its
/// 792 rows for two six-joint arms and their envelope) takes about 100 µs, a thread
/// tens of µs; the first look's 250 nodes thus split over the cores.
const SEARCH_PART: usize = 16;

/// Fewest nodes whose rank a thread checks (a node takes about 9 000 instructions for two
/// seven-joint arms, a thread tens of µs).
const RANK_PART: usize = 2048;

/// Intervals the first pass's first look spans ([`sparse_search`]): on every script,
/// with and without friction, at N = 500 to 12 000, it finds the rows every node does.
const SEARCH_GRID: usize = 250;

/// The most (ρ+1)-subsets projected (three arms with rigid grasps, C(18, 13) = 8 568, fit).
pub const MAX_SUBSETS: usize = 20_000;

/// Projects m ≥ 2 free variables out of `c`; an error where it cannot (the rank of
/// the free variables' coefficients changes along s, or too many subsets).
pub fn project_many(c: &Constraints) -> Result<Projected, ToppError> {
    project_many_from(c, None, Budget { total: usize::MAX, per_node: 0 })
}

/// The memory the projected rows may take: `total` bytes for the whole grid, of which
/// each node already takes `per_node` (the task's sampling and the solver's data).
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Bytes in all.
    pub total: usize,
    /// Bytes each node takes already.
    pub per_node: usize,
}

/// Bytes one projected row takes per node: its six coefficients and bounds with the
/// room a refinement grows into (`second_pass::ROOM`), and again in the phase plane's
/// copy at the intervals' midpoints.
pub const ROW_BYTES: usize = 6 * 8 * (ROOM + 1) / ROOM + 6 * 8;

/// [`project_many`] on a refinement of the grid `known` was projected on: its rows
/// are kept and only the new nodes are searched for more (the costly part); where
/// they are all it needs, its own nodes' rows are kept too, in its own arrays, and
/// only the new nodes' are filled in (`second_pass::insert_nodes`). Where the rows kept
/// ([`ROW_BYTES`] each per node) would leave the `budget`, an error, with the most
/// nodes it holds, before they are filled.
pub fn project_many_from(c: &Constraints, known: Option<Projected>, budget: Budget) -> Result<Projected, ToppError> {
    let (k, m, n) = (c.k, c.m, c.nodes());
    let moving: Vec<usize> = (0..k).filter(|&j| (0..n).any(|i| c.free(i, j).iter().any(|&e| e != 0.0))).collect();
    // Nodes `known` was projected on keep their rank (and their rows, below): only the
    // new ones are checked and searched.
    let known_s: &[f64] = known.as_ref().map_or(&[], |p| &p.constraints.s);
    let fresh: Vec<usize> = (0..n).filter(|&i| known_s.binary_search_by(|v| v.total_cmp(&c.s[i])).is_err()).collect();
    let rank_at = |i: usize| rank(c, i, &moving);
    let rho = if moving.is_empty() { 0 } else { rank_at(0) };
    // The first fresh node of another rank, its parts checked on threads of their own.
    let other_rank = crate::par::map_ranges(fresh.len(), RANK_PART, |r| {
        fresh[r].iter().copied().find(|&i| i > 0 && rank_at(i) != rho)
    });
    if let Some(i) = other_rank.into_iter().flatten().next() {
        return Err(ToppError::CannotProject(format!(
            "the {m} of them reach the constraints with rank {rho} at s = {:.6} but {} at s = {:.6}",
            c.s[0],
            rank_at(i),
            c.s[i]
        )));
    }
    let count = binomial(moving.len(), rho + 1);
    if count > MAX_SUBSETS as f64 || moving.len() > MAX_MOVING {
        return Err(ToppError::CannotProject(format!(
            "{m} of them in {} constraints make {count} subsets of {}, more than the {MAX_SUBSETS} projected (at most {MAX_MOVING} constraints)",
            moving.len(),
            rho + 1
        )));
    }
    let subsets = subsets_of(moving.len(), rho + 1);
    let fixed: Vec<usize> = (0..k).filter(|j| !moving.contains(j)).collect();
    let kf = fixed.len();
    // First pass: which subsets bound anything at any node. A row's sign does not
    // matter to which rows bound (its bounds are ±1), so nodes may be searched in any
    // order, in parts, each on its own thread (crate::par). Nodes `known` searched are
    // skipped (their rows are kept below).
    let search = |nodes: &[usize]| search_nodes(c, nodes, &fixed, &moving, &subsets, rho + 1);
    let mut keep = vec![false; subsets.len()];
    for i in sparse_search(c, &fresh, &search, SEARCH_GRID) {
        keep[i] = true;
    }
    if let Some(p) = &known {
        for (q, sub) in subsets.iter().enumerate() {
            let orig: Vec<usize> = sub.iter().map(|&p| moving[p]).collect();
            keep[q] |= p.rows.contains(&orig);
        }
    }
    // Second pass: the kept rows at every node, in parts on threads (`second_pass`);
    // where `known` kept the same rows, its nodes' rows stay in its arrays and only
    // the new nodes between them are filled.
    let kept: Vec<Vec<usize>> = (0..keep.len()).filter(|&q| keep[q]).map(|q| subsets[q].clone()).collect();
    let mut behind: Vec<Vec<usize>> = fixed.iter().map(|&j| vec![j]).collect();
    behind.extend(kept.iter().map(|s| s.iter().map(|&p| moving[p]).collect()));
    let per_node = budget.per_node.saturating_add((kf + kept.len()) * ROW_BYTES);
    if n.saturating_mul(per_node) > budget.total {
        return Err(ToppError::TooLarge { rows: kf + kept.len(), nodes: n, most: budget.total / per_node });
    }
    let spec = Rows { fixed: &fixed, moving: &moving, subsets: &kept, size: rho + 1 };
    let reused = known.filter(|p| p.rows == behind).and_then(|p| insert_nodes(c, &spec, p.constraints, &p.found));
    let (mut out, found) = reused.unwrap_or_else(|| {
        let kp = kf + kept.len();
        let mut out = with_room(c, &vec![-1.0; kp], &vec![1.0; kp]);
        let found = fill_all(c, &spec, &mut out);
        (out, found)
    });
    // A kink next to a node (within KINK_GAP of the mean step) makes that node a
    // stencil boundary; one farther inside an interval wants a node of its own.
    let gap = KINK_GAP * (c.s[n - 1] - c.s[0]) / (n - 1) as f64;
    let mut kinks = Vec::new();
    for &(prev, x) in &found {
        if x - c.s[prev] < gap {
            out.kinks.push(prev);
        } else if c.s[prev + 1] - x < gap {
            out.kinks.push(prev + 1);
        } else {
            kinks.push(x);
        }
    }
    out.kinks.retain(|&i| i > 0 && i + 1 < n);
    out.kinks.sort_unstable();
    out.kinks.dedup();
    kinks.sort_by(f64::total_cmp);
    kinks.dedup_by(|a, b| *a - *b < gap);
    Ok(Projected { constraints: out, rows: behind, kinks, found })
}

/// The subsets that bound at any of `fresh`: where they are more than 2·`grid`,
/// searched at `grid` intervals of them first (a fine grid's neighbours share their
/// rows) and beside every break (where the coefficients jump), then, by bisection,
/// inside each interval whose ends' rows differ. A row that bounds only strictly
/// inside an interval whose ends agree is missed; its margin to the envelope is ≥ 0
/// at both ends, so it cuts the bounds by at most h²/8 of its curvature in s (h that
/// interval, at most 1/grid of the path), and the plan's check between knots, which
/// solves for λ against the original rows, refines the grid where that breaks a
/// limit (a refinement's new nodes are all searched).
fn sparse_search(
    c: &Constraints,
    fresh: &[usize],
    search: &(impl Fn(&[usize]) -> Vec<Vec<u32>> + Sync),
    grid: usize,
) -> Vec<usize> {
    let stride = fresh.len() / grid;
    let mut found: Vec<u32> = Vec::new();
    if stride < 2 {
        search(fresh).into_iter().for_each(|set| found.extend(set));
    } else {
        // Positions in `fresh` of the first look: every stride-th, the last, and the
        // nodes on each side of a break.
        let mut first: Vec<usize> = (0..fresh.len()).step_by(stride).chain([fresh.len() - 1]).collect();
        for &b in &c.breaks {
            let at = fresh.partition_point(|&i| i < b);
            first.extend((at.saturating_sub(1)..=at + 1).filter(|&p| p < fresh.len()));
        }
        first.sort_unstable();
        first.dedup();
        let at = |ps: &[usize]| search(&ps.iter().map(|&p| fresh[p]).collect::<Vec<_>>());
        // Every set seen, and the intervals still to bisect as (left end, right end),
        // each end a position in `fresh` and the index of its set; level by level,
        // every level's midpoints in one search.
        let mut seen = at(&first);
        let mut open: Vec<((usize, usize), (usize, usize))> =
            (1..first.len()).map(|t| ((first[t - 1], t - 1), (first[t], t))).collect();
        loop {
            open.retain(|&((l, sl), (r, sr))| r > l + 1 && seen[sl] != seen[sr]);
            if open.is_empty() {
                break;
            }
            let mids: Vec<usize> = open.iter().map(|&((l, _), (r, _))| (l + r) / 2).collect();
            let base = seen.len();
            seen.extend(at(&mids));
            open = open
                .iter()
                .zip(&mids)
                .enumerate()
                .flat_map(|(t, (&(left, right), &mid))| [(left, (mid, base + t)), ((mid, base + t), right)])
                .collect();
        }
        seen.into_iter().for_each(|set| found.extend(set));
    }
    found.sort_unstable();
    found.dedup();
    found.into_iter().map(|q| q as usize).collect()
}

/// The subsets (in order) that bound at each of `nodes`, searched in parts, each on
/// its own thread.
fn search_nodes(
    c: &Constraints,
    nodes: &[usize],
    fixed: &[usize],
    moving: &[usize],
    subsets: &[Vec<usize>],
    size: usize,
) -> Vec<Vec<u32>> {
    let kf = fixed.len();
    let part = |range: std::ops::Range<usize>| {
        let mut rows = NullVectors::new(moving, subsets.to_vec(), size);
        let mut node = NodeRows::new(kf + subsets.len());
        let mut sets = Vec::with_capacity(range.len());
        for &i in &nodes[range] {
            node.fill(c, i, fixed, &mut rows);
            let mut set: Vec<u32> =
                bounding(&node.view()).into_iter().filter(|&q| q >= kf).map(|q| (q - kf) as u32).collect();
            set.sort_unstable();
            sets.push(set);
        }
        sets
    };
    crate::par::map_ranges(nodes.len(), SEARCH_PART, part).into_iter().flatten().collect()
}

/// [`subsets_of`] for the null vectors' tests.
#[cfg(test)]
pub(super) fn tests_subsets(n: usize, size: usize) -> Vec<Vec<usize>> {
    subsets_of(n, size)
}

/// C(n, k), as a float (it only has to be compared with a cap).
fn binomial(n: usize, k: usize) -> f64 {
    (0..k.min(n)).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64).round()
}

/// Every `size`-subset of 0..n, in lexicographic order.
fn subsets_of(n: usize, size: usize) -> Vec<Vec<usize>> {
    if size > n {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut idx: Vec<usize> = (0..size).collect();
    loop {
        out.push(idx.clone());
        // The last index that can still move right.
        let Some(p) = (0..size).rev().find(|&p| idx[p] < n - size + p) else {
            return out;
        };
        idx[p] += 1;
        for t in p + 1..size {
            idx[t] = idx[t - 1] + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topp::{accel_bounds, max_velocity};
    use microlp::{ComparisonOp, OptimizationDirection, Problem};

    use crate::testing::uniform as rng;

    /// Max (or min) of u, or max of x, over (u, x, λ) at node i by a general LP
    /// (microlp), independent of the projection; `x` pins ṡ².
    fn lp(c: &Constraints, i: usize, x: Option<f64>, goal: &str) -> Option<f64> {
        let dir = if goal == "min u" { OptimizationDirection::Minimize } else { OptimizationDirection::Maximize };
        let mut p = Problem::new(dir);
        let u = p.add_var(if goal == "x" { 0.0 } else { 1.0 }, (-1e4, 1e4));
        let xv = p.add_var(if goal == "x" { 1.0 } else { 0.0 }, x.map_or((0.0, 1e4), |x| (x, x)));
        let lam: Vec<_> = (0..c.m).map(|_| p.add_var(0.0, (-1e4, 1e4))).collect();
        let v = c.node(i);
        for j in 0..c.k {
            let mut row = vec![(u, v.a[j]), (xv, v.b[j])];
            row.extend(lam.iter().zip(c.free(i, j)).map(|(&l, &e)| (l, e)));
            p.add_constraint(&row[..], ComparisonOp::Le, v.hi[j] - v.c[j]);
            p.add_constraint(&row[..], ComparisonOp::Ge, v.lo[j] - v.c[j]);
        }
        let out = p.solve().ok()?;
        let s = out.solution()?;
        Some(if goal == "x" { s[xv] } else { s[u] })
    }

    /// Random rows with m free variables, a few of which λ never enters, at 3 nodes.
    fn random(rnd: &mut impl FnMut() -> f64, k: usize, m: usize) -> Constraints {
        let mut c = Constraints::new(vec![0.0, 0.5, 1.0], vec![0.0; k], vec![0.0; k]);
        c.m = m;
        c.e = vec![0.0; 3 * k * m];
        let fixed = (rnd().abs() * 2.0) as usize;
        for i in 0..3 {
            for j in 0..k {
                let at = i * k + j;
                c.a[at] = rnd();
                c.b[at] = rnd().abs() + 0.1 * rnd();
                c.c[at] = 0.3 * rnd();
                c.lo[at] = -1.0 - rnd().abs();
                c.hi[at] = 1.0 + rnd().abs();
                for l in 0..m {
                    c.e[at * m + l] = if j < fixed { 0.0 } else { rnd() };
                }
            }
        }
        c
    }

    #[test]
    fn a_change_of_rank_is_refused_at_the_first_node_it_happens() {
        // Two forces in four rows, of rank 2 but at nodes 1000..1010 and 4500.. of
        // 5001, where every row's coefficients are parallel: the error names the
        // first of them, wherever the nodes are checked.
        let (k, m, n) = (4, 2, 5001);
        let mut c = Constraints::new((0..n).map(|i| i as f64 / (n - 1) as f64).collect(), vec![-1.0; k], vec![1.0; k]);
        c.m = m;
        c.e = vec![0.0; n * k * m];
        for i in 0..n {
            let parallel = (1000..1010).contains(&i) || i >= 4500;
            for j in 0..k {
                let at = c.index(i, j);
                c.a[at] = 1.0 + j as f64;
                c.b[at] = 0.5;
                let e = if parallel { [1.0 + j as f64, 2.0 + 2.0 * j as f64] } else { [1.0, j as f64 - 1.5] };
                c.e[at * m..(at + 1) * m].copy_from_slice(&e);
            }
        }
        let Err(ToppError::CannotProject(msg)) = project_many(&c) else { panic!("a change of rank is refused") };
        assert!(msg.contains("rank 2") && msg.contains(&format!("but 1 at s = {:.6}", c.s[1000])), "{msg}");
    }

    #[test]
    fn rows_beyond_the_budget_are_refused_before_they_are_filled() {
        let mut rnd = rng(0x27bb2ee687b0b0fd);
        let c = random(&mut rnd, 7, 2);
        let p = project_many(&c).unwrap();
        // Each node taking 1 000 bytes besides: the most nodes counts them too.
        let per_node = 1000 + p.constraints.k * ROW_BYTES;
        let need = c.nodes() * per_node;
        let budget = |total| Budget { total, per_node: 1000 };
        assert_eq!(project_many_from(&c, None, budget(need)).unwrap().rows, p.rows);
        match project_many_from(&c, None, budget(need - 1)) {
            Err(ToppError::TooLarge { rows, nodes, most }) => {
                assert_eq!((rows, nodes, most), (p.constraints.k, c.nodes(), c.nodes() - 1));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn projected_bounds_match_a_general_lp_on_random_rows() {
        let mut rnd = rng(0x5851f42d4c957f2d);
        let mut compared = 0;
        for case in 0..120 {
            let m = 2 + case % 3;
            let k = m + 2 + (rnd().abs() * 5.0) as usize;
            let c = random(&mut rnd, k, m);
            let p = project_many(&c).unwrap();
            let v = p.constraints.node(1);
            let Ok(x_top) = max_velocity(&v) else {
                assert!(lp(&c, 1, Some(0.0), "max u").is_none(), "case {case}: the LP is feasible at rest");
                continue;
            };
            let lp_top = lp(&c, 1, None, "x").unwrap();
            let tol = |a: f64| 1e-6 * (1.0 + a.abs());
            assert!((x_top.min(1e4) - lp_top).abs() < tol(lp_top), "case {case}: MVC {x_top} vs LP {lp_top}");
            for f in [0.0, 0.3, 0.7, 0.999] {
                let x = f * x_top.min(1e4);
                let (lo, hi) = accel_bounds(&v, x);
                let (llo, lhi) = (lp(&c, 1, Some(x), "min u").unwrap(), lp(&c, 1, Some(x), "max u").unwrap());
                assert!((hi.min(1e4) - lhi).abs() < tol(lhi), "case {case} x = {x}: α {hi} vs LP {lhi}");
                assert!((lo.max(-1e4) - llo).abs() < tol(llo), "case {case} x = {x}: β {lo} vs LP {llo}");
                compared += 1;
            }
        }
        assert!(compared > 200, "{compared} compared");
    }

    #[test]
    fn the_sparse_search_finds_the_rows_every_node_finds() {
        // The six-joint reference task with its six internal forces free, with and
        // without friction, on the default grid and a fine one: searched at
        // SEARCH_GRID intervals, beside breaks and by bisection where the rows change,
        // the same subsets bound as when every node is searched.
        for friction in [false, true] {
            let mut task = crate::task::reference::paper1989_6dof();
            task.friction = friction;
            for grid in [1000, 6000] {
                let c = task.sample(grid, 1.0).unwrap().with_free_internal_forces();
                let (k, m, n) = (c.k, c.m, c.nodes());
                let moving: Vec<usize> =
                    (0..k).filter(|&j| (0..n).any(|i| c.free(i, j).iter().any(|&e| e != 0.0))).collect();
                let fixed: Vec<usize> = (0..k).filter(|j| !moving.contains(j)).collect();
                let subsets = subsets_of(moving.len(), m + 1);
                let search = |nodes: &[usize]| search_nodes(&c, nodes, &fixed, &moving, &subsets, m + 1);
                let every: Vec<usize> = (0..n).collect();
                let all = sparse_search(&c, &every, &search, n);
                assert!(all.len() > 50, "friction {friction}, N = {grid}: {} rows", all.len());
                assert_eq!(sparse_search(&c, &every, &search, SEARCH_GRID), all, "friction {friction}, N = {grid}");
            }
        }
    }

    #[test]
    fn the_sparse_search_bisects_where_the_rows_change_and_looks_beside_breaks() {
        // Node i's rows, made up: 0 before node 2998, 1 from there; 2 only at
        // 2997..=2999 (inside an interval of the first look whose ends differ); 3
        // only at 1502 (inside one whose ends agree: missed, as documented); 4 only
        // at the break 4501.
        let n = 6001;
        let mut c = Constraints::new((0..n).map(|i| i as f64).collect(), vec![-1.0], vec![1.0]);
        c.breaks = vec![4501];
        let set = |i: usize| {
            let mut s = vec![u32::from(i >= 2998)];
            if (2997..=2999).contains(&i) {
                s.push(2);
            }
            if i == 1502 {
                s.push(3);
            }
            if i == 4501 {
                s.push(4);
            }
            s
        };
        let searched = std::sync::Mutex::new(0);
        let search = |nodes: &[usize]| {
            *searched.lock().unwrap() += nodes.len();
            nodes.iter().map(|&i| set(i)).collect()
        };
        let every: Vec<usize> = (0..n).collect();
        assert_eq!(sparse_search(&c, &every, &search, 1000), vec![0, 1, 2, 4]);
        let looked = *searched.lock().unwrap();
        assert!(looked < 1010, "{looked} nodes searched");
        assert_eq!(sparse_search(&c, &every, &search, n), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn rows_lambda_never_enters_stay_as_they_are_and_a_rank_change_is_refused() {
        let mut rnd = rng(0x2545f4914f6cdd1d);
        let mut c = random(&mut rnd, 7, 3);
        for i in 0..3 {
            for l in 0..3 {
                c.e[(i * 7) * 3 + l] = 0.0;
            }
        }
        let p = project_many(&c).unwrap();
        assert_eq!(p.rows[0], vec![0]);
        assert_eq!(p.constraints.node(1).a[0], c.node(1).a[0]);
        // Two free variables that act alike at the middle node only: rank 3, then 2.
        for j in 0..7 {
            let at = (7 + j) * 3;
            c.e[at + 1] = c.e[at];
        }
        match project_many(&c) {
            Err(ToppError::CannotProject(msg)) => assert!(msg.contains("rank 3") && msg.contains("s = 0.5"), "{msg}"),
            other => panic!("{other:?}"),
        }
    }
}
