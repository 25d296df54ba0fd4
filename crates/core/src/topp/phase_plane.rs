//! The phase-plane method (Bobrow et al. 1985; the paper's steps 1–7), made robust.
//!
//! 1. The maximum velocity curve (MVC) at every node and interval midpoint.
//! 2. A deceleration curve (β) backwards from the end, an acceleration curve (α)
//!    forwards from the start; integration is classical RK4 on x = ṡ² with
//!    dx/ds = 2u, the coefficients at midpoints interpolated to O(h⁴).
//! 3. Where an acceleration curve hits the MVC, the next switching point is sought
//!    on the MVC: tangent points, singular (zero-inertia) points and discontinuities
//!    all show as a sign change of g(s) = 2·u(s, x_mvc) − x_mvc'(s) from + to −,
//!    refined by bisection; failing that, every node of the gap is tried. A candidate
//!    is accepted when its backward β-curve meets the profile built so far.
//! 4. The profile is the lower envelope of all curves (each is an upper bound of
//!    every feasible profile), with crossings located between nodes.

use super::ToppError;
use super::bounds::{accel_bounds, accel_bounds_active, max_velocity, single_bound};
use super::constraints::{Constraints, Point, View};
use serde::Serialize;

/// Solver settings.
#[derive(Clone, Debug)]
pub struct Options {
    /// How far (relative) a curve may rise above the MVC before it counts as hitting
    /// it. Absorbs the O(h⁴) error of the MVC between nodes. Default 1e-7.
    pub mvc_tolerance: f64,
    /// Switching-point curves start this far (relative) below the MVC. Default 1e-9.
    pub start_below: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self { mvc_tolerance: 1e-7, start_below: 1e-9 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum CurveKind {
    /// s̈ = α(s, ṡ): maximum acceleration.
    Accel,
    /// s̈ = β(s, ṡ): maximum deceleration.
    Decel,
    /// Along the MVC itself, where β ≤ ½·dx_mvc/ds ≤ α (an MVC bounded by a
    /// zero-inertia constraint, e.g. a joint that carries only velocity terms).
    Slide,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwitchKind {
    /// An acceleration and a deceleration curve cross below the MVC.
    Intersection,
    /// The profile touches a smooth part of the MVC.
    Tangent,
    /// Zero-inertia point: some a_k(s) changes sign where it bounds the MVC.
    Singular,
    /// The MVC jumps.
    Discontinuity,
    /// The profile enters or leaves an arc along the MVC (a velocity-type limit).
    MvcArc,
}

impl std::fmt::Display for SwitchKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SwitchKind::Intersection => "intersection",
            SwitchKind::Tangent => "tangent",
            SwitchKind::Singular => "singular",
            SwitchKind::Discontinuity => "discontinuity",
            SwitchKind::MvcArc => "mvc-arc",
        })
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct SwitchPoint {
    pub s: f64,
    /// ṡ at the switch.
    pub sd: f64,
    pub kind: SwitchKind,
}

/// One integral curve in the phase plane, points in increasing s.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    pub kind: CurveKind,
    pub s: Vec<f64>,
    /// x = ṡ² at each point.
    pub x: Vec<f64>,
    /// u = s̈ of the curve's field at each point.
    pub u: Vec<f64>,
    /// The switching point the curve starts from, if any.
    #[serde(skip)]
    origin: Option<SwitchKind>,
}

impl Curve {
    fn covers(&self, a: f64, b: f64) -> bool {
        self.s[0] <= a && *self.s.last().unwrap() >= b
    }

    /// Cubic Hermite value at s (inside the curve's range).
    pub fn value(&self, s: f64) -> f64 {
        let i = match self.s.binary_search_by(|v| v.total_cmp(&s)) {
            Ok(i) => return self.x[i],
            Err(i) => i.clamp(1, self.s.len() - 1) - 1,
        };
        hermite(self.s[i], self.s[i + 1], self.x[i], self.x[i + 1], 2.0 * self.u[i], 2.0 * self.u[i + 1], s)
    }
}

/// A corner of the optimal profile: x = ṡ² and s̈ on either side.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Knot {
    pub s: f64,
    pub x: f64,
    pub u_left: f64,
    pub u_right: f64,
}

/// The time-optimal ṡ(s) and what it was built from.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    pub knots: Vec<Knot>,
    pub switches: Vec<SwitchPoint>,
    /// Maximum velocity curve (as x = ṡ²) at the grid nodes; ∞ where unbounded.
    pub mvc: Vec<f64>,
    /// Every integral curve the search produced (the profile is their lower envelope).
    pub curves: Vec<Curve>,
    /// Reachability solver only: the controllable set [x_lo, x_hi] at every node.
    pub controllable: Vec<[f64; 2]>,
    /// Reachability solver with free variables only: λ at the start and the end of
    /// every stage, 2m values per stage.
    pub internal: Vec<f64>,
}

pub(crate) fn hermite(s0: f64, s1: f64, x0: f64, x1: f64, m0: f64, m1: f64, s: f64) -> f64 {
    let h = s1 - s0;
    let t = (s - s0) / h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * x0 + (t3 - 2.0 * t2 + t) * h * m0 + (-2.0 * t3 + 3.0 * t2) * x1 + (t3 - t2) * h * m1
}

/// What the search does next.
enum Step {
    /// The start curve, already integrated, and how it ended.
    Start(Curve, End),
    Forward(f64, f64, Option<SwitchKind>),
    Slide(usize),
    Search(usize),
    Done,
}

/// How an integration ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// Reached the last (forward) or first (backward) node.
    Boundary,
    /// Rose above the MVC at this node (the point is kept, for crossing search).
    HitMvc(usize),
    /// Met (went above) the curves it was compared against at this node.
    Crossed(usize),
    /// x fell below zero past this s.
    Stalled(f64),
    /// Stopped at the requested node, to be resumed if needed.
    Paused,
}

struct Solver<'a> {
    c: &'a Constraints,
    /// Coefficients at interval midpoints (index i: middle of [s_i, s_{i+1}]).
    mid: Constraints,
    mvc: Vec<f64>,
    /// MVC at the interval midpoints, computed when first needed (slopes of the MVC).
    mvc_mid: std::cell::OnceCell<Vec<f64>>,
    opt: &'a Options,
    scratch: Point,
    /// Some constraint has a ṡ-linear (viscous) term.
    viscous: bool,
}

/// Finds the time-optimal profile for `lo ≤ a·s̈ + b·ṡ² + c + d·ṡ ≤ hi` from
/// ṡ(s_0)² = `x_start` to ṡ(s_N)² = `x_end`.
pub fn solve(c: &Constraints, x_start: f64, x_end: f64, opt: &Options) -> Result<Profile, ToppError> {
    c.validate()?;
    if c.m > 0 {
        return Err(ToppError::BadInput(
            "the phase-plane solver cannot choose free variables (optimal load sharing); use the reachability solver"
                .into(),
        ));
    }
    if !(x_start >= 0.0 && x_end >= 0.0 && x_start.is_finite() && x_end.is_finite()) {
        return Err(ToppError::BadInput(format!("boundary velocities must be finite (x = {x_start}, {x_end})")));
    }
    let mut sv = Solver::new(c, opt)?;
    let n = c.nodes() - 1;
    for (i, x) in [(0, x_start), (n, x_end)] {
        if x > sv.mvc[i] * (1.0 + opt.mvc_tolerance) {
            return Err(ToppError::BoundaryVelocity { s: c.s[i], sd: x.sqrt(), sd_max: sv.mvc[i].sqrt() });
        }
    }
    // The end curve is integrated back to the middle first: in the common case the
    // start curve meets it there and its left half is never needed.
    let (b_end, mut end) = sv.integrate_until(CurveKind::Decel, c.s[n], x_end, &[], None, Some(n / 2));
    if let End::Stalled(s) = end {
        return Err(ToppError::Stalled { s });
    }
    let mut curves = vec![b_end];
    let (f0, f0_end) = sv.integrate(CurveKind::Accel, c.s[0], x_start, &[], Some(&curves[0]));
    let crossed_beyond = matches!(f0_end, End::Crossed(i) if i > n / 2);
    if end == End::Paused && !crossed_beyond {
        // Resume the end curve from where it paused: against the start curve when they
        // met at its first node (the crossing lies further left), else to its own end.
        let met_at_pause = matches!(f0_end, End::Crossed(i) if i == n / 2);
        let (head, hend) = {
            let b = &curves[0];
            let against = if met_at_pause { std::slice::from_ref(&f0) } else { &[] };
            sv.integrate(CurveKind::Decel, b.s[0], b.x[0], against, None)
        };
        if let End::Stalled(s) = hend {
            return Err(ToppError::Stalled { s });
        }
        let b = &mut curves[0];
        let mut merged = Curve { kind: CurveKind::Decel, s: head.s, x: head.x, u: head.u, origin: None };
        merged.s.extend_from_slice(&b.s[1..]);
        merged.x.extend_from_slice(&b.x[1..]);
        merged.u.extend_from_slice(&b.u[1..]);
        *b = merged;
        end = if met_at_pause { End::Boundary } else { hend };
        if met_at_pause {
            curves.push(f0);
            return sv.envelope(curves);
        }
    }
    let b_first = first_valid_node(&sv, end);
    let mut next = Step::Start(f0, f0_end);
    let mut last_switch = f64::NEG_INFINITY;
    // Each pass adds one curve; every pass moves right, so this terminates.
    for _ in 0..4 * c.nodes() + 16 {
        next = match next {
            Step::Done => break,
            Step::Start(..) | Step::Forward(..) => {
                let (f, end) = match std::mem::replace(&mut next, Step::Done) {
                    Step::Start(f, end) => (f, end),
                    Step::Forward(s0, x0, origin) => {
                        let (mut f, end) = sv.integrate(CurveKind::Accel, s0, x0, &[], Some(&curves[0]));
                        f.origin = origin;
                        (f, end)
                    }
                    _ => unreachable!(),
                };
                let xf = *f.x.last().unwrap();
                curves.push(f);
                match end {
                    End::Crossed(_) => Step::Done,
                    End::Boundary if xf >= x_end * (1.0 - 1e-9) => Step::Done,
                    End::Boundary => return Err(ToppError::FinalVelocity { s: c.s[n], sd: x_end.sqrt() }),
                    End::Stalled(s) => return Err(ToppError::Stalled { s }),
                    End::HitMvc(i) if sv.slide_rate(i).is_some() => Step::Slide(i),
                    End::HitMvc(i) => Step::Search(i.saturating_sub(1)),
                    End::Paused => return Err(ToppError::BadInput("internal: a forward curve paused".into())),
                }
            }
            Step::Slide(i) => {
                let (sl, end) = sv.slide(i, &curves[0]);
                let last = sl.s.len() - 1;
                let (s_l, x_l) = (sl.s[last], sl.x[last]);
                curves.push(sl);
                match end {
                    End::Crossed(_) => Step::Done,
                    // The MVC rises faster than α allows: leave it accelerating.
                    End::Boundary => Step::Forward(s_l, x_l, Some(SwitchKind::Tangent)),
                    // It falls faster than β allows: a switch point lies ahead.
                    End::HitMvc(j) => Step::Search(j),
                    End::Stalled(s) => return Err(ToppError::Stalled { s }),
                    End::Paused => return Err(ToppError::BadInput("internal: a slide paused".into())),
                }
            }
            Step::Search(from) => {
                let to = b_first.max(from + 1).min(n);
                let mut accepted = None;
                for (sigma, kind) in sv.candidates(from, to) {
                    // Progress: a switching point whose forward curve met the MVC at
                    // once must not be taken again; the next one lies further on.
                    if sigma <= last_switch + 1e-12 * (1.0 + sigma.abs()) {
                        continue;
                    }
                    let x_sw = sv.switch_height(sigma) * (1.0 - opt.start_below);
                    if !x_sw.is_finite() {
                        continue;
                    }
                    // A zero-inertia point is passed along its singular arc: the field
                    // is singular there, so the curves start a grid step away from it.
                    let bridge = if kind == SwitchKind::Singular { sv.singular_bridge(sigma, x_sw) } else { None };
                    let (s_b, x_b) = bridge.as_ref().map_or((sigma, x_sw), |br| (br.s[0], br.x[0]));
                    let (mut b, bend) = sv.integrate(CurveKind::Decel, s_b, x_b, &curves, None);
                    if let End::Crossed(_) = bend {
                        b.origin = Some(kind);
                        let (s_f, x_f) = bridge.as_ref().map_or((sigma, x_sw), |br| (br.s[2], br.x[2]));
                        accepted = Some((b, bridge, s_f, x_f, kind));
                        break;
                    }
                }
                let Some((b, bridge, s_f, x_f, kind)) = accepted else {
                    return Err(ToppError::NoSwitchPoint { from: c.s[from], to: c.s[to] });
                };
                curves.push(b);
                curves.extend(bridge);
                last_switch = s_f;
                Step::Forward(s_f, x_f, Some(kind))
            }
        };
    }
    if !matches!(next, Step::Done) {
        return Err(ToppError::NoSwitchPoint { from: c.s[0], to: c.s[n] });
    }
    sv.envelope(curves)
}

/// First node of the end curve that lies on or under the MVC.
fn first_valid_node(sv: &Solver, end: End) -> usize {
    match end {
        End::HitMvc(i) => (i + 1).min(sv.c.nodes() - 1),
        _ => 0,
    }
}

impl<'a> Solver<'a> {
    fn new(c: &'a Constraints, opt: &'a Options) -> Result<Self, ToppError> {
        let n = c.nodes();
        let mid = c.midpoints();
        let mut mvc = Vec::with_capacity(n);
        for i in 0..n {
            mvc.push(max_velocity(&c.node(i)).map_err(|j| ToppError::InfeasibleAtRest { s: c.s[i], constraint: j })?);
        }
        Ok(Self {
            c,
            mid,
            mvc,
            mvc_mid: std::cell::OnceCell::new(),
            opt,
            scratch: Point::default(),
            viscous: c.d.iter().any(|&d| d != 0.0),
        })
    }

    fn field(&self, kind: CurveKind, v: &View, x: f64) -> f64 {
        self.field_k(kind, v, x).0
    }

    /// The field and the constraint that gives it.
    fn field_k(&self, kind: CurveKind, v: &View, x: f64) -> (f64, usize) {
        let (beta, kb, alpha, ka) = accel_bounds_active(v, x.max(0.0));
        match kind {
            CurveKind::Accel => (alpha, ka),
            CurveKind::Decel => (beta, kb),
            CurveKind::Slide => unreachable!("slides follow the MVC, they are not integrated"),
        }
    }

    /// Node index of s, if s is exactly a node.
    fn node_index(&self, s: f64) -> Option<usize> {
        self.c.s.binary_search_by(|v| v.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)).ok()
    }

    /// Field at an arbitrary s (node values exactly at nodes).
    fn field_at(&mut self, kind: CurveKind, s: f64, x: f64) -> f64 {
        self.field_at_k(kind, s, x, None).0
    }

    /// [`Solver::field_at`] and the constraint giving it; `node`: s is that node.
    fn field_at_k(&mut self, kind: CurveKind, s: f64, x: f64, node: Option<usize>) -> (f64, usize) {
        if let Some(i) = node.or_else(|| self.node_index(s)) {
            return self.field_k(kind, &self.c.node(i), x);
        }
        let mut p = std::mem::take(&mut self.scratch);
        self.c.interpolate(s, &mut p);
        let u = self.field_k(kind, &p.view(), x);
        self.scratch = p;
        u
    }

    fn mvc_at(&mut self, s: f64) -> f64 {
        if let Some(i) = self.node_index(s) {
            return self.mvc[i];
        }
        let mut p = std::mem::take(&mut self.scratch);
        self.c.interpolate(s, &mut p);
        let x = max_velocity(&p.view()).unwrap_or(0.0);
        self.scratch = p;
        x
    }

    /// One RK4 step of dx/ds = 2u over [s0, s1] (either direction).
    /// One RK4 step; also returns u at the step's start (k1 / 2).
    /// `u0`: the field at the start when the caller has it already.
    #[allow(clippy::too_many_arguments, reason = "RK4's three coefficient views (start, middle, end) with the step")]
    fn rk4(&self, kind: CurveKind, v0: &View, vm: &View, v1: &View, h: f64, x0: f64, u0: Option<f64>) -> (f64, f64) {
        let k1 = 2.0 * u0.unwrap_or_else(|| self.field(kind, v0, x0));
        let k2 = 2.0 * self.field(kind, vm, x0 + 0.5 * h * k1);
        let k3 = 2.0 * self.field(kind, vm, x0 + 0.5 * h * k2);
        let k4 = 2.0 * self.field(kind, v1, x0 + h * k3);
        (x0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), 0.5 * k1)
    }

    /// RK4 from (s0, x0) to s1 with interpolated coefficients (any s0, s1).
    fn rk4_between(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64) -> f64 {
        if x0 == 0.0 {
            return self.rest_step(kind, s0, s1);
        }
        let (mut p0, mut pm, mut p1) = (Point::default(), Point::default(), Point::default());
        self.c.interpolate(s0, &mut p0);
        self.c.interpolate(0.5 * (s0 + s1), &mut pm);
        self.c.interpolate(s1, &mut p1);
        self.rk4(kind, &p0.view(), &pm.view(), &p1.view(), s1 - s0, x0, None).0
    }

    /// If the active constraint differs at the two ends of the step (s0, x0) → s1
    /// (k0 and k1, from the field evaluations there), the corner (s_c, x_c, u_c) where
    /// the two bounds meet, and x at s1 integrated on from it. None if there is no
    /// corner, or it cannot be bracketed.
    fn handover(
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
        // any grid: regula falsi with the Illinois modification (superlinear, and
        // bracketing like bisection, which it falls back to).
        let ((mut a, mut fa), (mut b, mut fb)) = ((s0, g0), (s1, g1));
        let tol = (s1 - s0).abs() * 2f64.powi(-40);
        let mut kept = 0i8;
        for _ in 0..100 {
            if (b - a).abs() <= tol {
                break;
            }
            let secant = (a * fb - b * fa) / (fb - fa);
            let inside = (secant - a) * (secant - b) < 0.0;
            let m = if inside { secant } else { 0.5 * (a + b) };
            let fm = gap(self, m).0;
            if !fm.is_finite() {
                return None;
            }
            if fm == 0.0 {
                (a, b) = (m, m);
                break;
            }
            if fm * fa > 0.0 {
                (a, fa) = (m, fm);
                if kept == 1 {
                    fb *= 0.5;
                }
                kept = 1;
            } else {
                (b, fb) = (m, fm);
                if kept == -1 {
                    fa *= 0.5;
                }
                kept = -1;
            }
        }
        let sc = 0.5 * (a + b);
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
    fn consistent(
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

    /// The step (s0, x0) → s1 in 8 consistent substeps, or None.
    fn substeps(&mut self, kind: CurveKind, s0: f64, x0: f64, s1: f64) -> Option<f64> {
        const PARTS: usize = 8;
        let mut x = x0;
        for k in 0..PARTS {
            let (a, b) = (s0 + (s1 - s0) * k as f64 / PARTS as f64, s0 + (s1 - s0) * (k + 1) as f64 / PARTS as f64);
            let ua = self.field_at(kind, a, x);
            let xb = self.rk4_between(kind, a, x, b);
            if !(xb >= 0.0) || self.consistent(kind, a, x, ua, b, xb, None).is_none() {
                return None;
            }
            x = xb;
        }
        Some(x)
    }

    /// A step that starts at rest (x = 0). There x ≈ 2u·|s − s0| and √x (viscous
    /// friction) is not Lipschitz in x, which costs RK4 in s its order; in time the
    /// motion is regular: ṗ = y, ẏ = ±u(s0 ± p, y²). Integrate in t and land on
    /// the node by Newton on the distance. Returns x at s1 (negative: cannot move).
    fn rest_step(&mut self, kind: CurveKind, s0: f64, s1: f64) -> f64 {
        let dir = (s1 - s0).signum();
        let len = (s1 - s0).abs();
        let acc = |sv: &mut Self, p: f64, y: f64| dir * sv.field_at(kind, s0 + dir * p.min(len), y * y);
        let a0 = acc(self, 0.0, 0.0);
        if !(a0 > 0.0) {
            return -1.0;
        }
        let rk4 = |sv: &mut Self, p: f64, y: f64, dt: f64| -> (f64, f64) {
            let (k1p, k1y) = (y, acc(sv, p, y));
            let (k2p, k2y) = (y + 0.5 * dt * k1y, acc(sv, p + 0.5 * dt * k1p, y + 0.5 * dt * k1y));
            let (k3p, k3y) = (y + 0.5 * dt * k2y, acc(sv, p + 0.5 * dt * k2p, y + 0.5 * dt * k2y));
            let (k4p, k4y) = (y + dt * k3y, acc(sv, p + dt * k3p, y + dt * k3y));
            (p + dt / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p), y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y))
        };
        const STEPS: usize = 8;
        let dt = (2.0 * len / a0).sqrt() / STEPS as f64;
        let (mut p, mut y) = (0.0, 0.0);
        for _ in 0..STEPS {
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
    fn integrate(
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
    fn integrate_until(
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
        while !at_boundary(next) {
            let s1 = c.s[next];
            let h = s1 - prev_s;
            // Next to rest s̈ changes fastest in time (s ∝ t², and the step from rest is
            // the longest in time): points at 1/64, 1/16 and 1/4 of it give the timing law
            // knots where it needs them. (Not with viscous friction: its √s term in x is
            // carried by the timing law's own rest-end model over the whole step.)
            let mut rest_pts: Vec<(f64, f64)> = Vec::new();
            let (xn, u_prev, k_prev) = if xc == 0.0 {
                for frac in if self.viscous { &[][..] } else { &[1.0 / 64.0, 1.0 / 16.0, 0.25][..] } {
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
                        (self.rk4(kind, &c.node(p), &self.mid.node(m), &c.node(next), h, xc, Some(u0)).0, u0, Some(k0))
                    }
                    None => {
                        let mut p0 = Point::default();
                        let mut pm = Point::default();
                        c.interpolate(prev_s, &mut p0);
                        c.interpolate(0.5 * (prev_s + s1), &mut pm);
                        let (u0, k0) = self.field_k(kind, &p0.view(), xc);
                        (self.rk4(kind, &p0.view(), &pm.view(), &c.node(next), h, xc, Some(u0)).0, u0, Some(k0))
                    }
                }
            };
            if !(xn >= 0.0) {
                end = End::Stalled(prev_s);
                break;
            }
            // Guard: RK4's inner stages may land above the MVC, where the field means
            // nothing (next to a zero-inertia point it even flips sign) and the step's
            // result contradicts its own end slopes. Retry in substeps; if the field
            // stays inconsistent, the curve cannot go on feasibly: it meets the MVC.
            let (xn, k_next) = if xc == 0.0 {
                (xn, None)
            } else if let Some((u1, k1)) = self.consistent(kind, prev_s, xc, u_prev, s1, xn, Some(next)) {
                here = Some((u1, k1));
                (xn, Some(k1))
            } else {
                match self.substeps(kind, prev_s, xc, s1) {
                    Some(v) => (v, None),
                    None => {
                        end = End::HitMvc(next);
                        break;
                    }
                }
            };
            // A change of the active constraint inside the step is a corner of s̈:
            // locate it and integrate to it and on from it, so the curve has a point
            // exactly there (RK4 across a corner loses its order, and interpolants
            // between points would round the corner off).
            let k0 = k_prev.unwrap_or_else(|| self.field_at_k(kind, prev_s, xc, prev_node).1);
            let k1 = k_next.unwrap_or_else(|| self.field_at_k(kind, s1, xn, Some(next)).1);
            let (xn, u_prev) = match self.handover(kind, (prev_s, xc, k0), (s1, k1)) {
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
            let env = match target {
                Some(t) if t.covers(s1, s1) => t.value(s1),
                _ => against.iter().filter(|cv| cv.covers(s1, s1)).map(|cv| cv.value(s1)).fold(f64::INFINITY, f64::min),
            };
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
    fn node_slope(&self, i: usize) -> f64 {
        let c = self.c;
        let last = c.nodes() - 1;
        let mid =
            self.mvc_mid.get_or_init(|| (0..last).map(|m| max_velocity(&self.mid.node(m)).unwrap_or(0.0)).collect());
        let (xl, sl) = if i > 0 { (mid[i - 1], self.mid.s[i - 1]) } else { (self.mvc[0], c.s[0]) };
        let (xr, sr) = if i < last { (mid[i], self.mid.s[i]) } else { (self.mvc[last], c.s[last]) };
        (xr - xl) / (sr - sl)
    }

    /// s̈ needed to follow the MVC at node i, if the torques allow it there.
    fn slide_rate(&self, i: usize) -> Option<f64> {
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
    fn slide(&self, i: usize, target: &Curve) -> (Curve, End) {
        let c = self.c;
        let n = c.nodes() - 1;
        let first = i.saturating_sub(1);
        let mut cv = Curve { kind: CurveKind::Slide, s: vec![], x: vec![], u: vec![], origin: None };
        let mut end = End::Boundary;
        for j in first..=n {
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

    /// g(s) = 2·u(s, x_mvc(s)) − x_mvc'(s): positive where backward curves from the
    /// MVC go under it, negative where forward ones do.
    fn g(&mut self, s: f64) -> f64 {
        let c = self.c;
        let h = 1e-4 * (c.s[c.interval(s) + 1] - c.s[c.interval(s)]);
        let lo = (s - h).max(c.s[0]);
        let hi = (s + h).min(*c.s.last().unwrap());
        let slope = (self.mvc_at(hi) - self.mvc_at(lo)) / (hi - lo);
        let x = self.mvc_at(s);
        let u = 0.5 * (self.field_at(CurveKind::Accel, s, x) + self.field_at(CurveKind::Decel, s, x));
        2.0 * u - slope
    }

    /// Where to start a switching point's curves: the lowest MVC value nearby
    /// (at a discontinuity, the lower side).
    fn switch_height(&mut self, s: f64) -> f64 {
        let c = self.c;
        let i = c.interval(s);
        let e = 1e-6 * (c.s[i + 1] - c.s[i]);
        let lo = (s - e).max(c.s[0]);
        let hi = (s + e).min(*c.s.last().unwrap());
        self.mvc_at(lo).min(self.mvc_at(s)).min(self.mvc_at(hi))
    }

    /// Candidate switching points in nodes [from, to]: first the refined sign changes
    /// of g, then every node (a slower but complete fallback).
    fn candidates(&mut self, from: usize, to: usize) -> Vec<(f64, SwitchKind)> {
        let c = self.c;
        let mut out = Vec::new();
        let node_g = |sv: &Self, i: usize| -> f64 {
            let (beta, alpha) = accel_bounds(&c.node(i), sv.mvc[i]);
            (alpha + beta) - sv.node_slope(i)
        };
        let mut prev = node_g(self, from);
        for i in from + 1..=to {
            let gi = node_g(self, i);
            if prev > 0.0 && gi <= 0.0 && self.mvc[i - 1].is_finite() && self.mvc[i].is_finite() {
                let (mut a, mut b) = (c.s[i - 1], c.s[i]);
                for _ in 0..40 {
                    let m = 0.5 * (a + b);
                    if self.g(m) > 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let sigma = 0.5 * (a + b);
                out.push((sigma, self.classify(i - 1, i)));
            }
            prev = gi;
        }
        for i in from..=to {
            out.push((c.s[i], SwitchKind::Tangent));
        }
        out
    }

    fn classify(&self, i: usize, j: usize) -> SwitchKind {
        let c = self.c;
        let (xi, xj) = (self.mvc[i], self.mvc[j]);
        if (xi - xj).abs() > 0.1 * xi.max(xj) {
            return SwitchKind::Discontinuity;
        }
        let (vi, vj) = (c.node(i), c.node(j));
        let x = xi.min(xj);
        for k in 0..c.k {
            if vi.a[k] * vj.a[k] <= 0.0 {
                // A sign change of a_k matters when constraint k is near its bound here.
                let rest = vi.b[k] * x + vi.d[k] * x.sqrt() + vi.c[k];
                let span = vi.hi[k] - vi.lo[k];
                if (rest - vi.hi[k]).abs() < 0.05 * span || (rest - vi.lo[k]).abs() < 0.05 * span {
                    return SwitchKind::Singular;
                }
            }
        }
        SwitchKind::Tangent
    }

    /// The singular arc through a zero-inertia point (σ, x*): the constraint k whose
    /// inertia a_k changes sign there stays at its bound, so differentiating
    /// a·u + b·x + c + d·√x along x' = 2u at a = 0 gives the only admissible s̈:
    /// u* = −(b′x + c′ + d′√x) / (a′ + 2b + d/√x). Returned as a three-point curve
    /// (σ − h, σ, σ + h) with constant u*, when the torques allow u* at both ends.
    fn singular_bridge(&mut self, sigma: f64, x_star: f64) -> Option<Curve> {
        let c = self.c;
        let i = c.interval(sigma);
        let h = c.s[i + 1] - c.s[i];
        let (s_b, s_f) = (sigma - h, sigma + h);
        if s_b < c.s[0] || s_f > *c.s.last().unwrap() {
            return None;
        }
        let e = 1e-3 * h;
        let (mut p, mut pl, mut pr) = (Point::default(), Point::default(), Point::default());
        c.interpolate(sigma, &mut p);
        c.interpolate(sigma - e, &mut pl);
        c.interpolate(sigma + e, &mut pr);
        let y = x_star.sqrt();
        // The row nearest zero inertia among those at a bound here.
        let k = (0..c.k)
            .filter(|&k| {
                let rest = p.b[k] * x_star + p.c[k] + p.d[k] * y;
                let span = p.hi[k] - p.lo[k];
                (rest - p.hi[k]).abs() < 1e-3 * span || (rest - p.lo[k]).abs() < 1e-3 * span
            })
            // Distance (in s) to where a_k vanishes: |a| / |a′| up to a common factor.
            .min_by(|&j, &k| {
                let gap = |k: usize| p.a[k].abs() / (pr.a[k] - pl.a[k]).abs().max(1e-300);
                gap(j).total_cmp(&gap(k))
            })?;
        let der = |l: &[f64], r: &[f64]| (r[k] - l[k]) / (2.0 * e);
        let (da, db, dc, dd) = (der(&pl.a, &pr.a), der(&pl.b, &pr.b), der(&pl.c, &pr.c), der(&pl.d, &pr.d));
        let den = da + 2.0 * p.b[k] + if y > 0.0 { p.d[k] / y } else { 0.0 };
        let u = -(db * x_star + dc + dd * y) / den;
        if !u.is_finite() {
            return None;
        }
        let (x_b, x_f) = (x_star - 2.0 * u * h, x_star + 2.0 * u * h);
        for (sv, xv) in [(s_b, x_b), (s_f, x_f)] {
            if !(xv > 0.0) || xv > self.mvc_at(sv) {
                return None;
            }
            c.interpolate(sv, &mut p);
            let (beta, alpha) = accel_bounds(&p.view(), xv);
            let tol = 1e-9 * (alpha.abs() + beta.abs() + u.abs());
            if !(beta - tol <= u && u <= alpha + tol) {
                return None;
            }
        }
        Some(Curve {
            kind: CurveKind::Slide,
            s: vec![s_b, sigma, s_f],
            x: vec![x_b, x_star, x_f],
            u: vec![u; 3],
            origin: Some(SwitchKind::Singular),
        })
    }

    /// s̈ of a curve at s: its own field, or along the MVC the slope of its Hermite.
    fn curve_rate(&mut self, cv: &Curve, s: f64, x: f64) -> f64 {
        if let Ok(i) = cv.s.binary_search_by(|v| v.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)) {
            return cv.u[i];
        }
        match cv.kind {
            CurveKind::Slide => match cv.s.iter().position(|&v| v == s) {
                Some(i) => cv.u[i],
                None => {
                    let e = 1e-7 * (cv.s[cv.s.len() - 1] - cv.s[0]);
                    let (a, b) = ((s - e).max(cv.s[0]), (s + e).min(cv.s[cv.s.len() - 1]));
                    0.5 * (cv.value(b) - cv.value(a)) / (b - a)
                }
            },
            kind => self.field_at(kind, s, x),
        }
    }

    /// Lower envelope of all curves, with crossings between breakpoints located.
    fn envelope(&mut self, curves: Vec<Curve>) -> Result<Profile, ToppError> {
        let mut br: Vec<f64> = curves.iter().flat_map(|c| c.s.iter().copied()).collect();
        br.sort_by(f64::total_cmp);
        br.dedup_by(|a, b| (*a - *b).abs() <= 1e-13 * (1.0 + b.abs()));
        let argmin = |s: f64, a: f64, b: f64| -> Option<usize> {
            curves
                .iter()
                .enumerate()
                .filter(|(_, c)| c.covers(a, b))
                .map(|(i, c)| (i, c.value(s)))
                // A non-finite curve value is no candidate for the profile.
                .filter(|p| p.1.is_finite())
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .map(|p| p.0)
        };
        // Pieces: (s_start, s_end, curve index).
        let mut pieces: Vec<(f64, f64, usize)> = Vec::new();
        let mut switches = Vec::new();
        for w in br.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (Some(l), Some(r)) = (argmin(a, a, b), argmin(b, a, b)) else {
                return Err(ToppError::NoSwitchPoint { from: a, to: b });
            };
            if l == r {
                pieces.push((a, b, l));
                continue;
            }
            // The two curves cross inside (a, b).
            let diff = |s: f64| curves[l].value(s) - curves[r].value(s);
            let (mut lo, mut hi) = (a, b);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if diff(m) <= 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let m = 0.5 * (lo + hi);
            let eps = 1e-12 * (1.0 + b.abs());
            if m - a > eps {
                pieces.push((a, m, l));
            }
            pieces.push((if b - m > eps { m } else { a }, b, if b - m > eps { r } else { l }));
        }
        // Merge runs of the same curve; record where the profile changes curve.
        let mut merged: Vec<(f64, f64, usize)> = Vec::new();
        for p in pieces {
            match merged.last_mut() {
                Some(last) if last.2 == p.2 => last.1 = p.1,
                _ => merged.push(p),
            }
        }
        let mut knots = Vec::new();
        for (idx, &(a, b, ci)) in merged.iter().enumerate() {
            let cv = &curves[ci];
            let mut ss: Vec<f64> = vec![a];
            ss.extend(cv.s.iter().copied().filter(|&s| s > a && s < b));
            ss.push(b);
            for (j, &s) in ss.iter().enumerate() {
                let x = cv.value(s).max(0.0);
                let u = self.curve_rate(cv, s, x);
                if j == 0 && idx > 0 {
                    // Joint with the previous piece: keep its left-hand acceleration.
                    let k: &mut Knot = knots.last_mut().unwrap();
                    k.u_right = u;
                    let prev = &curves[merged[idx - 1].2];
                    // A singular arc is one switching point, at its middle.
                    if prev.kind == CurveKind::Slide && prev.origin == Some(SwitchKind::Singular) {
                        continue;
                    }
                    if cv.kind == CurveKind::Slide && cv.origin == Some(SwitchKind::Singular) && cv.s.len() == 3 {
                        switches.push(SwitchPoint { s: cv.s[1], sd: cv.x[1].sqrt(), kind: SwitchKind::Singular });
                        continue;
                    }
                    let kind = if cv.kind == CurveKind::Slide || prev.kind == CurveKind::Slide {
                        SwitchKind::MvcArc
                    } else if let Some(o) =
                        cv.origin.filter(|_| (cv.s[0] - s).abs() < 1e-12 && prev.kind == CurveKind::Decel)
                    {
                        o
                    } else if let Some(o) = prev
                        .origin
                        .filter(|_| (prev.s.last().unwrap() - s).abs() < 1e-12 && cv.kind == CurveKind::Accel)
                    {
                        o
                    } else {
                        SwitchKind::Intersection
                    };
                    switches.push(SwitchPoint { s, sd: k.x.sqrt(), kind });
                    continue;
                }
                knots.push(Knot { s, x, u_left: u, u_right: u });
            }
        }
        // Honesty check: the envelope never rises above the MVC beyond the tolerance.
        let c = self.c;
        for (i, &s) in c.s.iter().enumerate() {
            let k = knots.partition_point(|k| k.s < s - 1e-13);
            if let Some(kn) = knots.get(k)
                && (kn.s - s).abs() < 1e-12
                && kn.x > self.mvc[i] * (1.0 + 10.0 * self.opt.mvc_tolerance) + 1e-12
            {
                return Err(ToppError::NoSwitchPoint { from: s, to: s });
            }
        }
        Ok(Profile { knots, switches, mvc: self.mvc.clone(), curves, controllable: Vec::new(), internal: Vec::new() })
    }
}
