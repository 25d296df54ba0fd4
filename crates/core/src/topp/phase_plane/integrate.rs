//! Integral curves: RK4 on x = ṡ² node to node, steps from rest in time, the
//! hand-over between a curve and the MVC, and arcs along the MVC (slides).

use super::*;

/// Halvings of an inconsistent step at most ([`Solver::substeps`]): 64 substeps.
const SUBSTEP_DEPTH: u32 = 6;

/// How far inside its step (relative) a step off the grid nodes reads its start's
/// coefficients (see [`Solver::rk4_between`]): far below the step's error.
const NUDGE: f64 = 1e-9;

/// Steps from rest (x over 2|u|·h) within which, with viscous friction, a curve is
/// integrated in time ([`Solver::time_step`]): RK4 in s there loses its order to x's
/// √|s − s_rest| term, and what it misses moves T at first order in h.
const NEAR_REST: f64 = 16.0;

/// Halvings of a step that a curve cannot finish, in search of where it meets the
/// curves it runs against ([`Solver::crossing_inside`]): to 2⁻²⁴ of the step.
const CROSSING_BISECTIONS: usize = 24;

impl Solver<'_> {
    /// One RK4 step of dx/ds = 2u over [s0, s1] (either direction).
    /// One RK4 step; also returns u at the step's start (k1 / 2).
    /// `u0`: the field at the start when the caller has it already.
    #[allow(clippy::too_many_arguments, reason = "RK4's three coefficient views (start, middle, end) with the step")]
    pub(super) fn rk4(
        &self,
        kind: CurveKind,
        v0: &View,
        vm: &View,
        v1: &View,
        h: f64,
        x0: f64,
        u0: Option<f64>,
    ) -> (f64, f64) {
        let k1 = 2.0 * u0.unwrap_or_else(|| self.field(kind, v0, x0));
        let k2 = 2.0 * self.field(kind, vm, x0 + 0.5 * h * k1);
        let k3 = 2.0 * self.field(kind, vm, x0 + 0.5 * h * k2);
        let k4 = 2.0 * self.field(kind, v1, x0 + h * k3);
        (x0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), 0.5 * k1)
    }

    /// RK4 from (s0, x0) to s1 with interpolated coefficients (any s0, s1).
    pub(super) fn rk4_between(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64) -> f64 {
        if x0 == 0.0 {
            return self.rest_step(kind, s0, s1);
        }
        let [mut p0, mut pm, mut p1] = std::mem::take(&mut self.step);
        // The start's coefficients a hair inside the step: a curve that starts on a kink
        // of the MVC (a switching point) follows the field of the side it moves into.
        self.c.interpolate(s0 + NUDGE * (s1 - s0), &mut p0);
        self.c.interpolate(0.5 * (s0 + s1), &mut pm);
        self.c.interpolate(s1, &mut p1);
        let x = self.rk4(kind, &p0.view(), &pm.view(), &p1.view(), s1 - s0, x0, None).0;
        self.step = [p0, pm, p1];
        x
    }

    /// If the active constraint differs at the two ends of the step (s0, x0) → s1
    /// (k0 and k1, from the field evaluations there), the corner (s_c, x_c, u_c) where
    /// the two bounds meet, and x at s1 integrated on from it. None if there is no
    /// corner, or it cannot be bracketed.
    pub(super) fn handover(
        &mut self,
        kind: CurveKind,
        (s0, x0, k0): (f64, f64, usize),
        (s1, k1): (f64, usize),
    ) -> Option<(f64, f64, f64, f64)> {
        let upper = kind == CurveKind::Accel;
        if k0 == k1 || k0 == usize::MAX || k1 == usize::MAX {
            return None;
        }
        // gap(σ) = bound_k0 − bound_k1 along the curve integrated from s0.
        let gap = |sv: &mut Self, sg: f64| -> (f64, f64) {
            let xg = sv.rk4_between(kind, s0, x0, sg);
            let mut p = std::mem::take(&mut sv.scratch);
            sv.c.interpolate(sg, &mut p);
            let v = p.view();
            let g = single_bound(&v, xg, k0, upper) - single_bound(&v, xg, k1, upper);
            sv.scratch = p;
            (g, xg)
        };
        let g0 = gap(self, s0 + 1e-9 * (s1 - s0)).0;
        let g1 = gap(self, s1).0;
        if !(g0.is_finite() && g1.is_finite()) || g0 * g1 >= 0.0 {
            return None;
        }
        // The root of the (smooth) gap to 2⁻⁴⁰ of the step, below rounding of s for
        // any grid.
        let tol = (s1 - s0).abs() * 2f64.powi(-40);
        let sc = crate::math::bracketed_root(|sg| Some(gap(self, sg).0), (s0, g0), (s1, g1), tol)?;
        let eps = 1e-9 * (s1 - s0).abs();
        if (sc - s0).abs() <= eps || (s1 - sc).abs() <= eps {
            return None;
        }
        let xc = gap(self, sc).1;
        let uc = self.field_at(kind, sc, xc);
        let xe = self.rk4_between(kind, sc, xc, s1);
        Some((sc, xc, uc, xe))
    }

    /// Whether a step (s0, x0, u0) → (s1, x1) agrees with the field at its end: the
    /// trapezoid h·(u0 + u1) and the RK4 increment may differ by the step's curvature
    /// (a small fraction), not in sign or size.
    /// Returns the field at the end and the constraint giving it if consistent (the
    /// next step starts from it); `node`: s1 is that node.
    #[allow(clippy::too_many_arguments, reason = "one integration step's both ends, each with s, x and u")]
    pub(super) fn consistent(
        &mut self,
        kind: CurveKind,
        s0: f64,
        x0: f64,
        u0: f64,
        s1: f64,
        x1: f64,
        node: Option<usize>,
    ) -> Option<(f64, usize)> {
        let (u1, k1) = self.field_at_k(kind, s1, x1, node);
        let (dx, trap) = (x1 - x0, (s1 - s0) * (u0 + u1));
        (u1.is_finite() && (dx - trap).abs() <= 0.25 * (dx.abs() + trap.abs()) + 1e-9 * (1.0 + x0)).then_some((u1, k1))
    }

    /// A step (s0, x0, u0) → s1 whose RK4 result x1 contradicts its end slopes because
    /// the active constraint changes inside it: the corner where it does (tried with the
    /// constraint active at x1 and at the Euler estimate), if both parts are consistent.
    /// Returns (corner s, x, u, x at s1) and the constraint active at s1.
    #[allow(clippy::type_complexity, reason = "one step's start and end")]
    pub(super) fn sharp_corner(
        &mut self,
        kind: CurveKind,
        (s0, x0, u0, k0, node0): (f64, f64, f64, Option<usize>, Option<usize>),
        (s1, x1, node1): (f64, f64, Option<usize>),
    ) -> Option<((f64, f64, f64, f64), usize)> {
        let k0 = k0.unwrap_or_else(|| self.field_at_k(kind, s0, x0, node0).1);
        let euler = x0 + 2.0 * u0 * (s1 - s0);
        for xt in [x1, euler] {
            if !(xt >= 0.0) {
                continue;
            }
            let k1 = self.field_at_k(kind, s1, xt, node1).1;
            let Some(c @ (sc, xc, uc, xe)) = self.handover(kind, (s0, x0, k0), (s1, k1)) else { continue };
            if !(xe >= 0.0) || !self.under_mvc(sc, xc) || !self.under_mvc(s1, xe) {
                continue;
            }
            if self.consistent(kind, s0, x0, u0, sc, xc, node0).is_none() {
                continue;
            }
            if let Some((_, k_end)) = self.consistent(kind, sc, xc, uc, s1, xe, node1) {
                return Some((c, k_end));
            }
        }
        None
    }

    /// One backward-Euler step x1 = x0 + 2·(s1 − s0)·u(s1, x1), solved by bisection on
    /// [0, MVC(s1)]; None if no root lies there (the curve leaves the feasible region).
    fn backward_euler(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64) -> Option<f64> {
        let h = s1 - s0;
        let top = self.mvc_at(s1) * (1.0 + self.opt.mvc_tolerance);
        let r = |sv: &mut Self, x: f64| x - x0 - 2.0 * h * sv.field_at(kind, s1, x);
        let (mut a, mut b) = (0.0, top);
        let (ra, rb) = (r(self, a), r(self, b));
        if !(ra.is_finite() && rb.is_finite()) || ra * rb > 0.0 {
            return None;
        }
        let up = rb > 0.0;
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if (r(self, m) > 0.0) == up {
                b = m;
            } else {
                a = m;
            }
        }
        Some(0.5 * (a + b))
    }

    /// Whether (s, x) lies on or under the MVC, within its tolerance.
    pub(super) fn under_mvc(&mut self, s: f64, x: f64) -> bool {
        x <= self.mvc_at(s) * (1.0 + self.opt.mvc_tolerance)
    }

    /// x at s1 from (s0, x0) where one RK4 step is not consistent: the step halved,
    /// and each half taken whole, across a located corner ([`Solver::sharp_corner`]) or
    /// halved again, `depth` times at most (stiff stretches next to a zero-inertia row,
    /// where the field changes fast with x, and corners inside the step); None where
    /// even the finest step cannot go on under the MVC.
    pub(super) fn substeps(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64, depth: u32) -> Option<f64> {
        let (u0, k0) = self.field_at_k(kind, s0 + NUDGE * (s1 - s0), x0, None);
        let x1 = self.rk4_between(kind, s0, x0, s1);
        if x1 >= 0.0
            && self.under_mvc(s1, x1)
            && let Some((_, k1)) = self.consistent(kind, s0, x0, u0, s1, x1, None)
        {
            return match self.handover(kind, (s0, x0, k0), (s1, k1)) {
                Some((sc, xc, _, xe)) => (xe >= 0.0 && self.under_mvc(sc, xc) && self.under_mvc(s1, xe)).then_some(xe),
                None => Some(x1),
            };
        }
        if let Some(((_, _, _, xe), _)) = self.sharp_corner(kind, (s0, x0, u0, Some(k0), None), (s1, x1.max(0.0), None))
        {
            return Some(xe);
        }
        if depth == 0 {
            // The finest step, still inconsistent: stiff (a row of almost zero inertia
            // is active, its bound on s̈ changes fast with x). Backward Euler is stable
            // there and lands on the slow curve the stiff field pulls towards.
            return self.backward_euler(kind, s0, x0, s1);
        }
        let mid = 0.5 * (s0 + s1);
        let xm = self.substeps(kind, s0, x0, mid, depth - 1)?;
        self.substeps(kind, mid, xm, s1, depth - 1)
    }

    /// Where a curve that cannot finish the step (s0, x0) → s1 under the MVC (its
    /// substeps fail: it reaches the MVC inside) first meets `env`, the curves it runs
    /// against, if they lie under the MVC there: the point (s, x) of it at or above
    /// them, found by bisecting how far the step can be taken. (A backward curve that
    /// meets the profile beside a zero-inertia point, where the field is too stiff to
    /// integrate to the next node.)
    pub(super) fn crossing_inside(
        &mut self,
        kind: CurveKind,
        (s0, x0): (f64, f64),
        s1: f64,
        env: &impl Fn(f64) -> f64,
    ) -> Option<(f64, f64)> {
        // Nothing to meet (no curve covers the step: a forward curve's first look, or
        // past the profile's ends), or met already.
        let (e0, e1) = (env(s0), env(s1));
        if !(e0.is_finite() || e1.is_finite()) || !(x0 < e0) {
            return None;
        }
        let (mut good, mut bad) = (s0, s1);
        for _ in 0..CROSSING_BISECTIONS {
            let m = 0.5 * (good + bad);
            match self.substeps(kind, s0, x0, m, SUBSTEP_DEPTH) {
                Some(xm) => {
                    let e = env(m);
                    if xm >= e && e.is_finite() && self.under_mvc(m, e) {
                        return Some((m, xm));
                    }
                    good = m;
                }
                None => bad = m,
            }
        }
        None
    }

    /// A step that starts at rest (x = 0). There x ≈ 2u·|s − s0| and √x (viscous
    /// friction) is not Lipschitz in x, which costs RK4 in s its order; in time the
    /// motion is regular: ṗ = y, ẏ = ±u(s0 ± p, y²). Integrate in t and land on
    /// the node by Newton on the distance. Returns x at s1 (negative: cannot move).
    pub(super) fn rest_step(&mut self, kind: CurveKind, s0: f64, s1: f64) -> f64 {
        self.time_step(kind, s0, 0.0, s1)
    }

    /// [`Solver::rest_step`] from any x0 ≥ 0: in time, for the steps next to rest
    /// with viscous friction, where x still carries the √|s − s_rest| term.
    pub(super) fn time_step(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64) -> f64 {
        let dir = (s1 - s0).signum();
        let len = (s1 - s0).abs();
        let acc = |sv: &mut Self, p: f64, y: f64| dir * sv.field_at(kind, s0 + dir * p.min(len), y * y);
        let y0 = x0.max(0.0).sqrt();
        let a0 = acc(self, 0.0, y0);
        if !(a0 > 0.0) && y0 == 0.0 {
            return -1.0;
        }
        let rk4 = |sv: &mut Self, p: f64, y: f64, dt: f64| -> (f64, f64) {
            let (k1p, k1y) = (y, acc(sv, p, y));
            let (k2p, k2y) = (y + 0.5 * dt * k1y, acc(sv, p + 0.5 * dt * k1p, y + 0.5 * dt * k1y));
            let (k3p, k3y) = (y + 0.5 * dt * k2y, acc(sv, p + 0.5 * dt * k2p, y + 0.5 * dt * k2y));
            let (k4p, k4y) = (y + dt * k3y, acc(sv, p + dt * k3p, y + dt * k3y));
            (p + dt / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p), y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y))
        };
        // With viscous friction the field changes with ṡ, fastest next to rest: 8
        // steps left an error of the order of the grid's in T, 16 do not (32 and 64
        // move T by less than 1e-13).
        let steps = if self.viscous { 16 } else { 8 };
        // The time to cover len at constant acceleration a0 from y0.
        let disc = y0 * y0 + 2.0 * a0 * len;
        let total = if a0 != 0.0 && disc >= 0.0 { (disc.sqrt() - y0) / a0 } else { len / y0 };
        let dt = total / steps as f64;
        let (mut p, mut y) = (0.0, y0);
        for _ in 0..steps {
            (p, y) = rk4(self, p, y, dt);
        }
        for _ in 0..6 {
            if (p - len).abs() <= 1e-15 * len || !(y > 0.0) {
                break;
            }
            (p, y) = rk4(self, p, y, (len - p) / y);
        }
        if y > 0.0 { y * y } else { -1.0 }
    }

    /// Integrates a curve from (s0, x0): Accel forwards, Decel backwards, node by node,
    /// until it hits the MVC, reaches the end of the grid, stalls, or (forward) rises
    /// above `target` or (backward) above the lower envelope of `against`.
    pub(super) fn integrate(
        &mut self,
        kind: CurveKind,
        s0: f64,
        x0: f64,
        against: &[Curve],
        target: Option<&Curve>,
    ) -> (Curve, End) {
        self.integrate_until(kind, s0, x0, against, target, None)
    }

    /// [`Solver::integrate`], pausing (End::Paused) once node `pause` is reached.
    pub(super) fn integrate_until(
        &mut self,
        kind: CurveKind,
        s0: f64,
        x0: f64,
        against: &[Curve],
        target: Option<&Curve>,
        pause: Option<usize>,
    ) -> (Curve, End) {
        let c = self.c;
        let n = c.nodes() - 1;
        let fwd = kind == CurveKind::Accel;
        // Node index of s0, if it is one, and the next node in the direction of travel.
        let i0 = c.interval(s0);
        // Room for every node ahead, and a few extra points (corners, rest).
        let room = if fwd { n - i0 } else { i0 + 1 } + 8;
        let (mut s, mut x) = (Vec::with_capacity(room), Vec::with_capacity(room));
        s.push(s0);
        x.push(x0);
        // u at each point, from the step that leaves it (NaN: evaluate afterwards).
        let mut u: Vec<f64> = Vec::with_capacity(room);
        let on_node = |i: usize| (c.s[i] - s0).abs() <= 1e-14 * (1.0 + s0.abs());
        let start_node = if on_node(i0) {
            Some(i0)
        } else if on_node(i0 + 1) {
            Some(i0 + 1)
        } else {
            None
        };
        let mut next = match (fwd, start_node) {
            (true, Some(i)) => i + 1,
            (false, Some(i)) => i.wrapping_sub(1),
            (true, None) => i0 + 1,
            (false, None) => i0,
        };
        let at_boundary = |i: usize| if fwd { i > n } else { i == usize::MAX };
        let mut end = End::Boundary;
        let mut prev_s = s0;
        let mut prev_node = start_node;
        let mut xc = x0;
        // The field at (prev_s, xc) and the constraint giving it, when the last step's
        // check computed them already.
        let mut here: Option<(f64, usize)> = None;
        // What the curve runs against at s (forward: the end curve; backward: the lower
        // envelope of the profile so far); infinite where nothing covers s.
        let env_at = |s: f64| match target {
            Some(t) if t.covers(s, s) => t.value(s),
            _ => against.iter().filter(|cv| cv.covers(s, s)).map(|cv| cv.value(s)).fold(f64::INFINITY, f64::min),
        };
        while !at_boundary(next) {
            let s1 = c.s[next];
            let h = s1 - prev_s;
            // Next to rest s̈ changes fastest in time (s ∝ t², and the step from rest is
            // the longest in time): points at 1/64, 1/16 and 1/4 of it give the timing law
            // knots where it needs them. With viscous friction too: the timing law models
            // x's √|s − s_rest| term in the intervals between them (one rest-end model
            // over the whole step left T 1.3e-7 off at N = 1000 on the reference task).
            let mut rest_pts: Vec<(f64, f64)> = Vec::new();
            let (xn, u_prev, k_prev) = if xc == 0.0 {
                for frac in &[1.0 / 64.0, 1.0 / 16.0, 0.25] {
                    let sf = prev_s + frac * h;
                    let xf = self.rest_step(kind, prev_s, sf);
                    if xf > 0.0 {
                        rest_pts.push((sf, xf));
                    }
                }
                (self.rest_step(kind, prev_s, s1), f64::NAN, None)
            } else {
                match prev_node {
                    // Whole interval: node, midpoint, node.
                    Some(p) => {
                        let (u0, k0) = here.take().unwrap_or_else(|| self.field_k(kind, &c.node(p), xc));
                        let m = p.min(next);
                        let xn = if self.viscous && xc < NEAR_REST * 2.0 * (u0 * h).abs() {
                            self.time_step(kind, prev_s, xc, s1)
                        } else {
                            self.rk4(kind, &c.node(p), &self.mid.node(m), &c.node(next), h, xc, Some(u0)).0
                        };
                        (xn, u0, Some(k0))
                    }
                    None => {
                        let mut p0 = Point::default();
                        let mut pm = Point::default();
                        c.interpolate(prev_s + NUDGE * h, &mut p0);
                        c.interpolate(0.5 * (prev_s + s1), &mut pm);
                        let (u0, k0) = self.field_k(kind, &p0.view(), xc);
                        (self.rk4(kind, &p0.view(), &pm.view(), &c.node(next), h, xc, Some(u0)).0, u0, Some(k0))
                    }
                }
            };
            // A stall: x falls below zero, as the field at the step's start says it does
            // (an RK4 result below zero from inner stages above the MVC is the guard's
            // case below, not a stall).
            if !(xn >= 0.0) && (xc == 0.0 || !(xc + 2.0 * u_prev * h > 0.0)) {
                end = End::Stalled(prev_s);
                break;
            }
            // Guard: RK4's inner stages may land above the MVC, where the field means
            // nothing (next to a zero-inertia point it even flips sign) and the step's
            // result contradicts its own end slopes. Retry in substeps; if the field
            // stays inconsistent, the curve cannot go on feasibly: it meets the MVC.
            let mut corner = None;
            let mut subdivided = false;
            let (xn, k_next) = if xc == 0.0 {
                (xn, None)
            } else if let Some((u1, k1)) = self.consistent(kind, prev_s, xc, u_prev, s1, xn, Some(next)) {
                here = Some((u1, k1));
                (xn, Some(k1))
            } else if let Some((c, k1)) =
                self.sharp_corner(kind, (prev_s, xc, u_prev, k_prev, prev_node), (s1, xn, Some(next)))
            {
                // The step was inconsistent because the active constraint changes inside
                // it, sharply: on either side of the corner it is smooth.
                corner = Some(c);
                (c.3, Some(k1))
            } else {
                match self.substeps(kind, prev_s, xc, s1, SUBSTEP_DEPTH) {
                    // Only the end is kept: the points inside, as knots, move T by 1e-7
                    // next to a zero-inertia point (tests/solver.rs, convergence).
                    Some(xe) => {
                        subdivided = true;
                        (xe, None)
                    }
                    // It reaches the MVC inside this step; where the curves it runs
                    // against lie under the MVC there, it meets them first.
                    None => match self.crossing_inside(kind, (prev_s, xc), s1, &env_at) {
                        Some((sm, xm)) => {
                            u.push(u_prev);
                            s.push(sm);
                            x.push(xm);
                            end = End::Crossed(next);
                            break;
                        }
                        None => {
                            end = End::HitMvc(next);
                            break;
                        }
                    },
                }
            };
            // A change of the active constraint inside the step is a corner of s̈:
            // locate it and integrate to it and on from it, so the curve has a point
            // exactly there (RK4 across a corner loses its order, and interpolants
            // between points would round the corner off).
            let found = if subdivided {
                None
            } else {
                corner.or_else(|| {
                    let k0 = k_prev.unwrap_or_else(|| self.field_at_k(kind, prev_s, xc, prev_node).1);
                    let k1 = k_next.unwrap_or_else(|| self.field_at_k(kind, s1, xn, Some(next)).1);
                    self.handover(kind, (prev_s, xc, k0), (s1, k1))
                })
            };
            let (xn, u_prev) = match found {
                Some((sc, xk, uk, xe)) => {
                    here = None;
                    u.push(u_prev);
                    s.push(sc);
                    x.push(xk);
                    (xe, uk)
                }
                None => {
                    for &(sf, xf) in &rest_pts {
                        u.push(f64::NAN);
                        s.push(sf);
                        x.push(xf);
                    }
                    (xn, u_prev)
                }
            };
            u.push(u_prev);
            s.push(s1);
            x.push(xn);
            let cap = self.mvc[next] * (1.0 + self.opt.mvc_tolerance);
            // Meeting the curves it runs against (forward: the end curve; backward:
            // the profile so far) counts first, as long as they are under the MVC there.
            let env = env_at(s1);
            if xn >= env && env <= cap {
                end = End::Crossed(next);
                break;
            }
            if xn > cap {
                end = End::HitMvc(next);
                break;
            }
            if pause == Some(next) {
                end = End::Paused;
                break;
            }
            xc = xn;
            prev_s = s1;
            prev_node = Some(next);
            next = if fwd { next + 1 } else { next.wrapping_sub(1) };
        }
        u.push(f64::NAN);
        for i in 0..u.len() {
            if u[i].is_nan() {
                u[i] = self.field_at(kind, s[i], x[i]);
            }
        }
        if !fwd {
            s.reverse();
            x.reverse();
            u.reverse();
        }
        (Curve { kind, s, x, u, origin: None }, end)
    }

    /// dx_mvc/ds at node i from the midpoint MVC on either side (O(h²)).
    pub(super) fn node_slope(&self, i: usize) -> f64 {
        let c = self.c;
        let last = c.nodes() - 1;
        // Each midpoint's MVC when first asked for (sliding visits only some nodes).
        let mid = |m: usize| {
            *self.mvc_mid[m]
                .get_or_init(|| max_velocity_near(&self.mid.node(m), &mut self.mvc_pair[m].clone()).unwrap_or(0.0))
        };
        let (xl, sl) = if i > 0 { (mid(i - 1), self.mid.s[i - 1]) } else { (self.mvc[0], c.s[0]) };
        let (xr, sr) = if i < last { (mid(i), self.mid.s[i]) } else { (self.mvc[last], c.s[last]) };
        (xr - xl) / (sr - sl)
    }

    /// Whether node i is a fold: every row's inertia vanishes there (the path's
    /// velocity does: the object reverses along it). Only ṡ² is bounded there (by the
    /// object's acceleration P″·ṡ²), usually far below the MVC on either side, where
    /// the field is stiff: a region above that value next to the fold cannot be left.
    pub(super) fn is_fold(&self, i: usize) -> bool {
        self.c.is_fold(i)
    }

    /// s̈ needed to follow the MVC at node i, if the torques allow it there.
    pub(super) fn slide_rate(&self, i: usize) -> Option<f64> {
        let x = self.mvc[i];
        if !x.is_finite() {
            return None;
        }
        let u = 0.5 * self.node_slope(i);
        let (beta, alpha) = accel_bounds(&self.c.node(i), x);
        let tol = 1e-9 * (alpha.abs() + beta.abs() + u.abs());
        (u.is_finite() && beta - tol <= u && u <= alpha + tol).then_some(u)
    }

    /// Follows the MVC from node i − 1 (where the accelerating curve crossed it) while
    /// it is traversable. Ends `Crossed` on meeting `target`, `Boundary` where the MVC
    /// rises too steeply (leave accelerating), `HitMvc(j)` where it falls too steeply.
    pub(super) fn slide(&self, i: usize, target: &Curve) -> (Curve, End) {
        let c = self.c;
        let n = c.nodes() - 1;
        let first = i.saturating_sub(1);
        let mut cv = Curve { kind: CurveKind::Slide, s: vec![], x: vec![], u: vec![], origin: None };
        let mut end = End::Boundary;
        for j in first..=n {
            // A fold is passed at its own MVC, lower than its neighbours': a switch point.
            if j > first && self.is_fold(j) {
                end = End::HitMvc(j);
                break;
            }
            let x = self.mvc[j];
            let u = 0.5 * self.node_slope(j);
            cv.s.push(c.s[j]);
            cv.x.push(x);
            cv.u.push(u);
            if j > first && target.covers(c.s[j], c.s[j]) && x >= target.value(c.s[j]) {
                end = End::Crossed(j);
                break;
            }
            if j > first && j >= i {
                let (beta, alpha) = accel_bounds(&c.node(j), x);
                let tol = 1e-9 * (alpha.abs() + beta.abs() + u.abs());
                if u > alpha + tol {
                    break;
                }
                if u < beta - tol {
                    end = End::HitMvc(j);
                    break;
                }
            }
        }
        (cv, end)
    }
}
