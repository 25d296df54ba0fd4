//! Reachability analysis (TOPP-RA, Pham & Pham 2018) on the canonical constraints.
//!
//! Stage i spans [s_i, s_{i+1}] with constant u = s̈, so x = ṡ² is linear in s:
//! x_{i+1} = x_i + 2Δ_i·u_i. The interpolation discretisation enforces stage i's
//! constraints at both ends: at s_i on (u, x_i) and at s_{i+1} on (u, x_i + 2Δ_i·u).
//!
//! 1. Backward pass: the controllable sets K_i = [x_lo, x_hi], the x at s_i from which
//!    the end can be reached, each from two LPs over stage i and K_{i+1}.
//! 2. Forward pass: from x_start the greedy largest u_i that keeps x_{i+1} in K_{i+1}.
//!
//! Free variables λ (internal forces, `Constraints::m`) are decision variables of
//! every stage end. With m = 1 they are projected out exactly per node (Fourier–
//! Motzkin), leaving 2-variable LPs (`lp2`, the crate's exact two-variable LP); with m > 1
//! [`super::Reachability`] projects them out first ([`super::projection::project_many`]),
//! and here (what it falls back on where they cannot be) each stage is one LP in
//! (u, x, λ at s_i, λ at s_{i+1}) solved by microlp.

use super::ToppError;
use super::bounds::max_velocity;
use super::constraints::Constraints;
use super::lp2::{self, HalfPlane};
use super::profile::{Knot, Method, Profile, SwitchKind, SwitchPoint};

/// A box around every LP: |u| ≤ U, 0 ≤ x ≤ X. Far beyond any physical path speed,
/// it only bounds paths with no velocity limit at all.
const BOX: [f64; 2] = [1e9, 1e9];

/// Relative margin by which the general LP may miss K_{i+1} through rounding.
const SLACK: f64 = 1e-9;

/// Relative lowering of each controllable set's top with the general LP (see above).
const GENERAL_SHRINK: f64 = 1e-8;

/// The controllable sets and the profile.
pub fn solve(c: &Constraints, x_start: f64, x_end: f64) -> Result<Profile, ToppError> {
    solve_with(c, x_start, x_end, false)
}

/// [`solve`], with `general_lp` choosing how a stage with one free variable is
/// solved: projected exactly onto (s̈, ṡ²) by Fourier–Motzkin (`false`, what
/// [`solve`] does), or as a general LP (`true`: slower, the independent cross-check
/// of the projection).
pub fn solve_with(c: &Constraints, x_start: f64, x_end: f64, general_lp: bool) -> Result<Profile, ToppError> {
    c.validate()?;
    if !(x_start >= 0.0 && x_end >= 0.0 && x_start.is_finite() && x_end.is_finite()) {
        return Err(ToppError::BadInput(format!("boundary velocities must be finite (x = {x_start}, {x_end})")));
    }
    if let Some(p) = c.d.iter().position(|&d| d != 0.0) {
        return Err(ToppError::LinearInSpeed { s: c.s[p / c.k], constraint: p % c.k });
    }
    // Before any LP: without a finite bound every answer would be the box's.
    super::limited(c)?;
    // The LPs work in units of ṡ² where the path's speeds are about 1 (so the box is
    // far beyond them whatever the task's scale); the profile is returned in s's own.
    let unit = speed_unit(c);
    let scaled = (unit != 1.0).then(|| c.with_speed_unit(unit));
    let (c, outer) = (scaled.as_ref().unwrap_or(c), c);
    let (x_start_asked, x_end_asked) = (x_start, x_end);
    let (x_start, x_end) = (x_start / unit, x_end / unit);
    let sets = NodeSets::new(c, !general_lp);
    let n = c.nodes() - 1;
    let mut stage = Stage::new(c, &sets);

    // Maximum velocity curve at the nodes (for reporting and boundary checks).
    let mut mvc = Vec::with_capacity(n + 1);
    for i in 0..=n {
        match stage.node_max_x(i) {
            Some(x) => mvc.push(if x >= BOX[1] * 0.999 { f64::INFINITY } else { x * unit }),
            None => return Err(infeasible_at(outer, i)),
        }
    }
    super::crawls(outer, &mvc)?;
    for (i, x) in [(0, x_start_asked), (n, x_end_asked)] {
        if x > mvc[i] * (1.0 + 1e-7) {
            return Err(ToppError::BoundaryVelocity { s: c.s[i], sd: x.sqrt(), sd_max: mvc[i].sqrt() });
        }
    }
    super::accelerates(outer, &mvc, x_start_asked, x_end_asked)?;

    // 1. Backward pass.
    let mut k_set = vec![[0.0; 2]; n + 1];
    k_set[n] = [x_end, x_end];
    for i in (0..n).rev() {
        let (lo, hi) = match stage.extremes(i, k_set[i + 1]) {
            Some((lo, hi)) => (lo.max(0.0), hi),
            None => {
                return Err(if i == n - 1 {
                    ToppError::FinalVelocity { s: c.s[n], sd: x_end_asked.sqrt() }
                } else {
                    ToppError::Stalled { s: c.s[i] }
                });
            }
        };
        // The general LP meets its rows only to its own tolerance: lower each top a
        // little so the forward pass, pinned at x = K_i's top, finds its stage feasible.
        let hi = if stage.sets.planar { hi } else { hi - GENERAL_SHRINK * (1.0 + hi) };
        k_set[i] = [lo, hi.max(lo)];
    }
    let k0 = k_set[0];
    if x_start > k0[1] * (1.0 + SLACK) + 1e-12 || x_start < k0[0] * (1.0 - SLACK) - 1e-12 {
        return Err(if x_start > k0[1] {
            ToppError::BoundaryVelocity { s: c.s[0], sd: x_start_asked.sqrt(), sd_max: (k0[1] * unit).sqrt() }
        } else {
            ToppError::FinalVelocity { s: c.s[n], sd: x_end_asked.sqrt() }
        });
    }

    // 2. Forward pass: the largest u that stays controllable.
    let mut x = vec![0.0; n + 1];
    let mut u = vec![0.0; n];
    let mut bang = vec![false; n];
    x[0] = x_start;
    for i in 0..n {
        let h = c.s[i + 1] - c.s[i];
        let (u_best, u_free) = stage.max_u(i, x[i], k_set[i + 1]).ok_or(ToppError::Stalled { s: c.s[i] })?;
        let next = (x[i] + 2.0 * h * u_best).clamp(k_set[i + 1][0], k_set[i + 1][1]).max(0.0);
        let next = if i + 1 == n { x_end } else { next };
        if next <= 0.0 && x[i] <= 0.0 {
            return Err(ToppError::Stalled { s: c.s[i] });
        }
        x[i + 1] = next;
        u[i] = (next - x[i]) / (2.0 * h);
        bang[i] = u_best >= u_free - 1e-7 * (1.0 + u_free.abs());
    }

    // A speed the box set, not a limit (or an acceleration where no row bounds the
    // speed it builds): nothing bounds ṡ there. Only where no row with a limit
    // depends on s̈ or ṡ at all: elsewhere a box is the LPs' rounding, not the task's.
    let acts = |i: usize| {
        let v = c.node(i);
        (0..c.k).any(|j| v.bounded(j) && (v.a[j] != 0.0 || v.b[j] != 0.0))
    };
    let boxed = |i: usize| {
        (x[i] >= BOX[1] * 0.999 && !acts(i)) || (i < n && u[i].abs() >= BOX[0] * 0.999 && !(acts(i) && acts(i + 1)))
    };
    if let Some(i) = (0..=n).find(|&i| boxed(i)) {
        return Err(ToppError::Unbounded { s: c.s[i] });
    }
    let internal = if c.m > 0 { stage.internal_forces(&x, &u)? } else { Vec::new() };
    // Back to s's units (a power of 4: exact).
    let mut internal = internal;
    for v in x.iter_mut().chain(&mut u).chain(k_set.iter_mut().flatten()).chain(&mut internal) {
        *v *= unit;
    }
    let knots: Vec<Knot> = (0..=n)
        .map(|i| Knot { s: c.s[i], x: x[i], u_left: u[i.saturating_sub(1).min(n - 1)], u_right: u[i.min(n - 1)] })
        .collect();
    // Switches: where the greedy acceleration gives way to the controllable set's edge
    // (an α/β intersection) and where it takes over again (the edge touches the MVC).
    let mut switches = Vec::new();
    for i in 1..n {
        if bang[i - 1] != bang[i] {
            let kind = if bang[i - 1] { SwitchKind::Intersection } else { SwitchKind::Tangent };
            switches.push(SwitchPoint { s: c.s[i], sd: x[i].sqrt(), kind });
        }
    }
    Ok(Profile { knots, switches, mvc, method: Method::Reachability { controllable: k_set, internal } })
}

/// Speeds (ṡ²) outside this factor of 1 either way are solved in a unit of their own.
const SPEED_RANGE: f64 = 1e4;

/// The unit of ṡ² the LPs work in: 1, or a power of 4 (exact to scale by, its root a
/// power of 2) near the path's largest ṡ² where that is beyond [`SPEED_RANGE`] of
/// 1 — where, at 10⁹ and up, the LPs' box would bound the speed instead of the limits
/// (strong arms, a long s range) and absolute tolerances would swamp tiny ones. The
/// speed is estimated from the rows without their free variables (the maximum
/// velocity curve where they bound ṡ, else the accelerations from rest over the path).
fn speed_unit(c: &Constraints) -> f64 {
    let (mut x_top, mut u_top) = (0.0f64, 0.0f64);
    for i in 0..c.nodes() {
        let v = c.node(i);
        match max_velocity(&v) {
            Ok(x) if x.is_finite() => x_top = x_top.max(x),
            Ok(_) => {
                let (lo, hi) = super::bounds::accel_bounds(&v, 0.0);
                u_top = [hi, -lo].into_iter().filter(|u| u.is_finite()).fold(u_top, f64::max);
            }
            Err(_) => {}
        }
    }
    let span = c.s[c.nodes() - 1] - c.s[0];
    let x = if x_top > 0.0 { x_top } else { u_top * span };
    if !(x.is_finite() && x > 0.0) || (1.0 / SPEED_RANGE..=SPEED_RANGE).contains(&x) {
        return 1.0;
    }
    // Within 4^±160 (10^±96): the coefficients, scaled by it, stay far from the ends of
    // the floating-point range (a speed below 10⁻²⁰⁰ is refused as a crawl anyway).
    4f64.powi(((x.log2() / 2.0).round() as i32).clamp(-160, 160))
}

/// "Infeasible at rest" naming a constraint when one fails alone at ṡ = 0; with free
/// variables (solved as one general LP), every row they enter with those they do not
/// that fail alone.
fn infeasible_at(c: &Constraints, i: usize) -> ToppError {
    match max_velocity(&c.node(i)) {
        Err(j) if c.m == 0 => ToppError::InfeasibleAtRest { s: c.s[i], constraint: j.row, with: j.with },
        _ if c.m == 0 => ToppError::Stalled { s: c.s[i] },
        _ => ToppError::InfeasibleTogether {
            s: c.s[i],
            constraints: (0..c.k).filter(|&j| c.free(i, j).iter().any(|&e| e != 0.0)).collect(),
        },
    }
}

/// Each node's feasible (u, x) as half-planes, λ projected out (m ≤ 1), or the
/// rows with λ kept for the general LP (m > 1).
struct NodeSets {
    planar: bool,
    hp: Vec<HalfPlane>,
    start: Vec<usize>,
}

impl NodeSets {
    fn new(c: &Constraints, project: bool) -> Self {
        let mut hp = Vec::new();
        let mut start = Vec::with_capacity(c.nodes() + 1);
        let planar = c.m == 0 || (c.m == 1 && project);
        let mut pos: Vec<(f64, [f64; 2], f64)> = Vec::new();
        let mut neg: Vec<(f64, [f64; 2], f64)> = Vec::new();
        for i in 0..c.nodes() {
            start.push(hp.len());
            if !planar {
                continue;
            }
            let v = c.node(i);
            pos.clear();
            neg.clear();
            for j in 0..c.k {
                let e = if c.m == 1 { c.e[i * c.k + j] } else { 0.0 };
                // Upper side: a u + b x + e λ ≤ hi − c; lower side: −a u − b x − e λ ≤ c − lo.
                for (sg, h) in [(1.0, v.hi[j] - v.c[j]), (-1.0, v.c[j] - v.lo[j])] {
                    let g = [sg * v.a[j], sg * v.b[j]];
                    let el = sg * e;
                    let scale = g[0].abs() + g[1].abs();
                    if el.abs() <= 1e-12 * scale.max(1e-300) || el == 0.0 {
                        push(&mut hp, g, h);
                    } else if el > 0.0 {
                        pos.push((el, g, h));
                    } else {
                        neg.push((-el, g, h));
                    }
                }
            }
            // Fourier–Motzkin: λ ≤ (h_p − g_p·v)/e_p and λ ≥ (g_q·v − h_q)/e_q must overlap.
            for &(ep, gp, h_p) in &pos {
                for &(eq, gq, h_q) in &neg {
                    push(&mut hp, [eq * gp[0] + ep * gq[0], eq * gp[1] + ep * gq[1]], eq * h_p + ep * h_q);
                }
            }
        }
        start.push(hp.len());
        Self { planar, hp, start }
    }

    fn node(&self, i: usize) -> &[HalfPlane] {
        &self.hp[self.start[i]..self.start[i + 1]]
    }
}

fn push(hp: &mut Vec<HalfPlane>, g: [f64; 2], h: f64) {
    match HalfPlane::normalised(g, h) {
        Ok(p) => hp.push(p),
        // 0 ≤ h: always true; 0 ≤ h < 0 never: keep it as an impossible x ≤ h < 0.
        Err(true) => {}
        Err(false) => hp.push(HalfPlane { g: [0.0, 1.0], h: h.min(-1.0) }),
    }
}

/// The LPs of one stage.
struct Stage<'a> {
    c: &'a Constraints,
    sets: &'a NodeSets,
    /// Scratch: node i+1's half-planes in stage variables, then the K bounds.
    next: Vec<HalfPlane>,
    /// Warm starts of the LP sequences: MVC, K's bottom, K's top.
    warm: [lp2::Warm; 3],
}

impl<'a> Stage<'a> {
    fn new(c: &'a Constraints, sets: &'a NodeSets) -> Self {
        Self { c, sets, next: Vec::new(), warm: [lp2::Warm::new(), lp2::Warm::new(), lp2::Warm::new()] }
    }

    /// Node i+1's half-planes on (u, x + 2Δu), and x + 2Δu ∈ [k_lo, k_hi] widened by
    /// `widen` (relative).
    fn build_next(&mut self, i: usize, k: [f64; 2], widen: f64) {
        let two_h = 2.0 * (self.c.s[i + 1] - self.c.s[i]);
        self.next.clear();
        for p in self.sets.node(i + 1) {
            push(&mut self.next, [p.g[0] + two_h * p.g[1], p.g[1]], p.h);
        }
        let widen = widen * (1.0 + k[1]);
        push(&mut self.next, [two_h, 1.0], k[1] + widen);
        push(&mut self.next, [-two_h, -1.0], -(k[0] - widen));
    }

    fn node_max_x(&mut self, i: usize) -> Option<f64> {
        if self.sets.planar {
            lp2::maximise([0.0, 1.0], BOX, &[self.sets.node(i)], &mut self.warm[0]).map(|v| v[1])
        } else {
            general::node_max_x(self.c, i)
        }
    }

    /// Smallest and largest x at s_i from which K_{i+1} is reachable within stage i.
    fn extremes(&mut self, i: usize, k: [f64; 2]) -> Option<(f64, f64)> {
        if self.sets.planar {
            self.build_next(i, k, 0.0);
            let sets: [&[HalfPlane]; 2] = [self.sets.node(i), &self.next];
            let [_, w_lo, w_hi] = &mut self.warm;
            let hi = lp2::maximise([0.0, 1.0], BOX, &sets, w_hi)?[1];
            let lo = lp2::maximise([0.0, -1.0], BOX, &sets, w_lo)?[1];
            Some((lo, hi))
        } else {
            let hi = general::stage_lp(self.c, i, k, general::Goal::X(1.0), None)?[1];
            let lo = general::stage_lp(self.c, i, k, general::Goal::X(-1.0), None)?[1];
            Some((lo, hi))
        }
    }

    /// (u, u without the K bound): the largest u at x keeping x + 2Δu within k.
    fn max_u(&mut self, i: usize, x: f64, k: [f64; 2]) -> Option<(f64, f64)> {
        if !self.sets.planar {
            let best = general::stage_lp(self.c, i, k, general::Goal::U, Some(x))?;
            let free = general::stage_lp(self.c, i, [0.0, BOX[1]], general::Goal::U, Some(x)).map_or(best[0], |v| v[0]);
            return Some((best[0], free));
        }
        self.build_next(i, k, 0.0);
        let nk = self.next.len() - 2;
        let (mut lo, mut hi, mut free_hi) = (-BOX[0], BOX[0], BOX[0]);
        for (idx, p) in self.sets.node(i).iter().chain(self.next.iter()).enumerate() {
            let r = p.h - p.g[1] * x;
            let is_k = idx >= self.sets.node(i).len() + nk;
            if p.g[0].abs() < 1e-15 {
                if r < -1e-9 * (1.0 + p.h.abs() + x) {
                    return None;
                }
                continue;
            }
            let t = r / p.g[0];
            if p.g[0] > 0.0 {
                hi = hi.min(t);
                if !is_k {
                    free_hi = free_hi.min(t);
                }
            } else {
                lo = lo.max(t);
            }
        }
        if lo > hi {
            // x sits on the edge of K_i: the interval closes up to rounding.
            if lo - hi > 1e-6 * (1.0 + lo.abs()) {
                return None;
            }
            hi = 0.5 * (lo + hi);
        }
        Some((hi, free_hi.max(hi)))
    }

    /// λ at both ends of every stage for the final (x, u): the one nearest zero (least
    /// squeezing) among those meeting the constraints. Flat, 2m per stage.
    fn internal_forces(&self, x: &[f64], u: &[f64]) -> Result<Vec<f64>, ToppError> {
        let c = self.c;
        let m = c.m;
        let n = u.len();
        let mut out = Vec::with_capacity(2 * m * n);
        for i in 0..n {
            for (node, xx) in [(i, x[i]), (i + 1, x[i + 1])] {
                let lam = if self.sets.planar {
                    lambda_1d(c, node, u[i], xx)
                } else {
                    general::min_lambda(c, node, u[i], xx)
                };
                match lam {
                    Some(l) => out.extend_from_slice(&l),
                    None => return Err(ToppError::Stalled { s: c.s[node] }),
                }
            }
        }
        Ok(out)
    }
}

/// The λ interval of one node at (u, x) (m = 1), clamped to hold zero if it can.
fn lambda_1d(c: &Constraints, i: usize, u: f64, x: f64) -> Option<Vec<f64>> {
    let v = c.node(i);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for j in 0..c.k {
        let e = c.e[i * c.k + j];
        let rest = v.a[j] * u + v.b[j] * x + v.c[j];
        if e == 0.0 {
            continue;
        }
        let (p, q) = ((v.hi[j] - rest) / e, (v.lo[j] - rest) / e);
        let (top, bot) = if e > 0.0 { (p, q) } else { (q, p) };
        hi = hi.min(top);
        lo = lo.max(bot);
    }
    if lo > hi {
        let gap = lo - hi;
        if gap > 1e-6 * (1.0 + lo.abs()) {
            return None;
        }
        return Some(vec![0.5 * (lo + hi)]);
    }
    Some(vec![0.0f64.clamp(lo, hi)])
}

/// The general case (m > 1): one LP per question, by microlp.
mod general {
    use super::{Constraints, SLACK};

    /// Tighter than the planar box: microlp's simplex loses accuracy with huge bounds.
    const BOX: [f64; 2] = [1e6, 1e6];
    use microlp::{ComparisonOp, OptimizationDirection, Problem, Variable};

    pub enum Goal {
        /// Maximise sign·x.
        X(f64),
        /// Maximise u.
        U,
    }

    /// Row j of node i as microlp takes it: its terms over (u, x, λ), each with a
    /// coefficient that can move the row by more than 1e-9 of its limit within the
    /// box. The others are rounding of zero (a torque of 1e-17 N m per unit s̈ on a
    /// joint the motion does not load, a speed row's 1e-36), and microlp's simplex
    /// pivoting on them called a feasible LP infeasible (two UR5e with grasp-force
    /// limits and optimal sharing: "cannot hold the object at rest"). None for a row
    /// with no finite bound: it never binds.
    fn row_terms(
        c: &Constraints,
        i: usize,
        j: usize,
        (u, x, two_h): (Variable, Variable, f64),
        lam: &[Variable],
    ) -> Option<Vec<(Variable, f64)>> {
        let v = c.node(i);
        let limit = [v.lo[j], v.hi[j]].into_iter().filter(|b| b.is_finite()).fold(f64::NAN, |m, b| b.abs().max(m));
        if limit.is_nan() {
            return None;
        }
        let keep = |w: f64| if w.abs() * BOX[0] > 1e-9 * limit { w } else { 0.0 };
        let mut expr = vec![(u, keep(v.a[j] + two_h * v.b[j])), (x, keep(v.b[j]))];
        for (l, var) in lam.iter().enumerate() {
            expr.push((*var, keep(c.e[(i * c.k + j) * c.m + l])));
        }
        Some(expr)
    }

    fn add_rows(p: &mut Problem, c: &Constraints, i: usize, u: Variable, x: Variable, two_h: f64, lam: &[Variable]) {
        let v = c.node(i);
        for j in 0..c.k {
            let Some(expr) = row_terms(c, i, j, (u, x, two_h), lam) else { continue };
            p.add_constraint(&expr[..], ComparisonOp::Le, v.hi[j] - v.c[j]);
            p.add_constraint(&expr[..], ComparisonOp::Ge, v.lo[j] - v.c[j]);
        }
    }

    fn run(p: &Problem, vars: &[Variable]) -> Option<Vec<f64>> {
        // microlp may panic on numerically hard input; that is an infeasible LP to us.
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut o = microlp::SolveOptions::default();
            o.presolve = false;
            p.solve_with(o)
        }));
        let sol = r.ok()?.ok()?;
        let s = sol.solution()?;
        Some(vars.iter().map(|v| s[*v]).collect())
    }

    pub fn node_max_x(c: &Constraints, i: usize) -> Option<f64> {
        let mut p = Problem::new(OptimizationDirection::Maximize);
        let u = p.add_var(0.0, (-BOX[0], BOX[0]));
        let x = p.add_var(1.0, (0.0, BOX[1]));
        let lam: Vec<Variable> = (0..c.m).map(|_| p.add_var(0.0, (-BOX[0], BOX[0]))).collect();
        add_rows(&mut p, c, i, u, x, 0.0, &lam);
        run(&p, &[x]).map(|v| v[0])
    }

    /// Stage i over (u, x, λ_i, λ_{i+1}) with x + 2Δu ∈ k; `x_fixed` pins x.
    pub fn stage_lp(c: &Constraints, i: usize, k: [f64; 2], goal: Goal, x_fixed: Option<f64>) -> Option<[f64; 2]> {
        let two_h = 2.0 * (c.s[i + 1] - c.s[i]);
        let mut p = Problem::new(OptimizationDirection::Maximize);
        let (cu, cx) = match goal {
            Goal::X(sign) => (0.0, sign),
            Goal::U => (1.0, 0.0),
        };
        let u = p.add_var(cu, (-BOX[0], BOX[0]));
        // A pinned x may sit a rounding error above what microlp's tolerances accept.
        let x = p.add_var(cx, x_fixed.map_or((0.0, BOX[1]), |x| ((x * (1.0 - 1e-8) - 1e-12).max(0.0), x)));
        let la: Vec<Variable> = (0..c.m).map(|_| p.add_var(0.0, (-BOX[0], BOX[0]))).collect();
        let lb: Vec<Variable> = (0..c.m).map(|_| p.add_var(0.0, (-BOX[0], BOX[0]))).collect();
        add_rows(&mut p, c, i, u, x, 0.0, &la);
        add_rows(&mut p, c, i + 1, u, x, two_h, &lb);
        let widen = SLACK * (1.0 + k[1]);
        p.add_constraint(&[(x, 1.0), (u, two_h)][..], ComparisonOp::Le, k[1] + widen);
        p.add_constraint(&[(x, 1.0), (u, two_h)][..], ComparisonOp::Ge, k[0] - widen);
        run(&p, &[u, x]).map(|v| [v[0], v[1]])
    }

    /// The λ of least 1-norm meeting node i's constraints at (u, x).
    pub fn min_lambda(c: &Constraints, i: usize, u_val: f64, x_val: f64) -> Option<Vec<f64>> {
        let mut p = Problem::new(OptimizationDirection::Minimize);
        let u = p.add_var(0.0, (u_val, u_val));
        let x = p.add_var(0.0, (x_val, x_val));
        let lam: Vec<Variable> = (0..c.m).map(|_| p.add_var(0.0, (-BOX[0], BOX[0]))).collect();
        for &l in &lam {
            let t = p.add_var(1.0, (0.0, BOX[0]));
            p.add_constraint(&[(t, 1.0), (l, -1.0)][..], ComparisonOp::Ge, 0.0);
            p.add_constraint(&[(t, 1.0), (l, 1.0)][..], ComparisonOp::Ge, 0.0);
        }
        // Widen the rows by 1e-7 of their limits: (u, x) came from LPs with their own
        // tolerances, and pinned exactly they may miss by rounding.
        let v = c.node(i);
        for j in 0..c.k {
            let Some(expr) = row_terms(c, i, j, (u, x, 0.0), &lam) else { continue };
            let tol = 1e-7 * (1.0 + v.hi[j].abs());
            p.add_constraint(&expr[..], ComparisonOp::Le, v.hi[j] - v.c[j] + tol);
            p.add_constraint(&expr[..], ComparisonOp::Ge, v.lo[j] - v.c[j] - tol);
        }
        run(&p, &lam)
    }
}
