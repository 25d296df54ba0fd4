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

mod envelope;
mod integrate;
mod switching;

use super::ToppError;
use super::bounds::{accel_bounds, accel_bounds_active, max_velocity, max_velocity_near, single_bound};
use super::constraints::{Constraints, Point, View};
use super::profile::{Knot, Method, Profile, SwitchKind, SwitchPoint, hermite};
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

/// Which bound an integral curve follows.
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

/// One integral curve in the phase plane, points in increasing s.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    /// The bound it follows.
    pub kind: CurveKind,
    /// Its points' s, increasing.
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
    /// The pair of sides that bound the MVC at each node (where the linear walk ran),
    /// where the walk at the midpoint after it starts.
    mvc_pair: Vec<Option<super::bounds::Pair>>,
    /// MVC at the interval midpoints, computed when first needed (slopes of the MVC).
    mvc_mid: Vec<std::cell::OnceCell<f64>>,
    /// g at each node ([`Solver::candidates`]), when first needed.
    g_node: Vec<std::cell::OnceCell<f64>>,
    /// The sign changes of g located so far, by the node after them and whether the
    /// bracket could move right and left ([`Solver::candidates`]): each search looks
    /// over the rest of the path again, and locating one takes 40 evaluations of g.
    sign_changes: std::collections::HashMap<(usize, bool, bool), (f64, SwitchKind)>,
    opt: &'a Options,
    scratch: Point,
    /// The coefficients at a step's start, middle and end ([`Solver::rk4_between`]),
    /// kept so that a bisection's many steps allocate nothing.
    step: [Point; 3],
    /// Some constraint has a ṡ-linear (viscous) term.
    viscous: bool,
    /// Evaluations of the field so far (the search's budget, [`EVALS_PER_NODE`]).
    evals: std::cell::Cell<usize>,
}

/// Evaluations of the field (s̈ bounds at one (s, ṡ)) the solve may spend per grid
/// node before the search gives up (an error the plan answers with a finer grid or
/// the reachability solver): keeps the solve linear in N where no candidate
/// switching point is accepted and each is integrated back far, or where steps next
/// to zero-inertia rows are split many times. Plans take 3–63 per node at N = 1 000;
/// searches that fail took up to 860 before this was counted in evaluations rather
/// than node steps (one step may take thousands). Coarse grids refined in a few
/// stretches need more per node: [`EVALS_FLOOR`] in all at least.
const EVALS_PER_NODE: usize = 512;

/// Fewest nodes whose maximum velocity a thread finds (a node's takes thousands of
/// instructions on tens of rows, a thread tens of µs).
const MVC_PART: usize = 2048;

/// The least budget of field evaluations: wiggly paths with friction at N = 50 took
/// up to 300 000 (2 400 per node on 99 nodes).
const EVALS_FLOOR: usize = 1_000_000;

/// Finds the time-optimal profile for `lo ≤ a·s̈ + b·ṡ² + c + d·ṡ ≤ hi` from
/// ṡ(s_0)² = `x_start` to ṡ(s_N)² = `x_end`.
pub fn solve(c: &Constraints, x_start: f64, x_end: f64, opt: &Options) -> Result<Profile, ToppError> {
    c.validate()?;
    if c.m > 0 {
        return Err(ToppError::BadInput(
            "phase_plane::solve takes no free variables: project one out first (topp::projection, as topp::PhasePlane does), or use the reachability solver"
                .into(),
        ));
    }
    if !(x_start >= 0.0 && x_end >= 0.0 && x_start.is_finite() && x_end.is_finite()) {
        return Err(ToppError::BadInput(format!("boundary velocities must be finite (x = {x_start}, {x_end})")));
    }
    // Solver::new validates c first.
    let mut sv = Solver::new(c, opt)?;
    super::limited(c)?;
    super::crawls(c, &sv.mvc)?;
    let n = c.nodes() - 1;
    for (i, x) in [(0, x_start), (n, x_end)] {
        if x > sv.mvc[i] * (1.0 + opt.mvc_tolerance) {
            return Err(ToppError::BoundaryVelocity { s: c.s[i], sd: x.sqrt(), sd_max: sv.mvc[i].sqrt() });
        }
    }
    super::accelerates(c, &sv.mvc, x_start, x_end)?;
    // A rest end where every row's a and b vanish (the path's P′ and P″ per unit s do:
    // an eased s) bounds no ṡ there: ṡ is unbounded next to it, and no curve starts.
    for i in [0, n] {
        if sv.is_fold(i) && !sv.mvc[i].is_finite() {
            return Err(ToppError::ParameterAtRest { s: c.s[i] });
        }
    }
    // An end at a fold (every inertia zero there, so every velocity q′·ṡ is zero
    // whatever ṡ is) is at rest at any ṡ up to the MVC there, the boundary speed
    // given or 0 alike: s̈ is unbounded next to it, so ṡ can change in no time at all.
    // The profile ends at the MVC, along the fold's singular arc.
    let mut arcs = Vec::new();
    let mut boundary = |sv: &mut Solver, i: usize, x: f64| -> (f64, f64) {
        if sv.is_fold(i)
            && let Some(br) = sv.singular_bridge(c.s[i], sv.mvc[i])
        {
            let inner = if i == 0 { br.s.len() - 1 } else { 0 };
            let start = (br.s[inner], br.x[inner]);
            arcs.push(br);
            return start;
        }
        (c.s[i], x)
    };
    let (s_first, x_first) = boundary(&mut sv, 0, x_start);
    let (s_last, x_last) = boundary(&mut sv, n, x_end);
    // The end curve is integrated back to the middle first: in the common case the
    // start curve meets it there and its left half is never needed.
    let (b_end, mut end) = sv.integrate_until(CurveKind::Decel, s_last, x_last, &[], None, Some(n / 2));
    if let End::Stalled(s) = end {
        return Err(ToppError::Stalled { s });
    }
    let mut curves = vec![b_end];
    curves.extend(arcs);
    let (f0, f0_end) = sv.integrate(CurveKind::Accel, s_first, x_first, &[], Some(&curves[0]));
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
                    End::Paused => return Err(ToppError::Internal("a forward curve paused")),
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
                    End::Paused => return Err(ToppError::Internal("a slide paused")),
                }
            }
            Step::Search(from) => {
                let to = b_first.max(from + 1).min(n);
                let mut accepted = None;
                // First the candidates whose forward curve goes under the MVC: one whose
                // forward curve meets it at once is a switching point only where nothing
                // further on is (it moves the search one node, and its backward curve
                // may run far back: a crawl along the MVC costs O(N²)). Those come second.
                let mut deferred = Vec::new();
                for strict in [true, false] {
                    let list = if strict { sv.candidates(from, to) } else { std::mem::take(&mut deferred) };
                    for (sigma, kind) in list {
                        if sv.evals.get() > (EVALS_PER_NODE * c.nodes()).max(EVALS_FLOOR) {
                            break;
                        }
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
                        let bridge = if kind == SwitchKind::Singular {
                            sv.singular_bridge(sigma, x_sw).filter(|br| br.s.len() == 3)
                        } else {
                            None
                        };
                        let (s_f, x_f) = bridge.as_ref().map_or((sigma, x_sw), |br| (br.s[2], br.x[2]));
                        if strict && sv.meets_mvc_at_once(s_f, x_f) {
                            deferred.push((sigma, kind));
                            continue;
                        }
                        let (s_b, x_b) = bridge.as_ref().map_or((sigma, x_sw), |br| (br.s[0], br.x[0]));
                        let (mut b, bend) = sv.integrate(CurveKind::Decel, s_b, x_b, &curves, None);
                        if let End::Crossed(_) = bend {
                            b.origin = Some(kind);
                            accepted = Some((b, bridge, s_f, x_f, kind));
                            break;
                        }
                    }
                    if accepted.is_some() {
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
        // Each node's on its own: in parts on threads; the error names the first node.
        // Along a part, each node's walk starts from the pair that bound the one before.
        let parts = crate::par::map_ranges(n, MVC_PART, |r| {
            let mut hint = None;
            r.map(|i| match max_velocity_near(&c.node(i), &mut hint) {
                Ok(x) => Ok((x, hint)),
                Err(j) => Err(ToppError::InfeasibleAtRest { s: c.s[i], constraint: j.row, with: j.with }),
            })
            .collect::<Result<Vec<_>, _>>()
        });
        let (mut mvc, mut mvc_pair) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for part in parts {
            for (x, pair) in part? {
                mvc.push(x);
                mvc_pair.push(pair);
            }
        }
        Ok(Self {
            c,
            mid,
            mvc,
            mvc_pair,
            mvc_mid: vec![std::cell::OnceCell::new(); c.nodes() - 1],
            g_node: vec![std::cell::OnceCell::new(); c.nodes()],
            sign_changes: std::collections::HashMap::new(),
            opt,
            scratch: Point::default(),
            step: Default::default(),
            viscous: c.d.iter().any(|&d| d != 0.0),
            evals: std::cell::Cell::new(0),
        })
    }

    fn field(&self, kind: CurveKind, v: &View, x: f64) -> f64 {
        self.field_k(kind, v, x).0
    }

    /// The field and the constraint that gives it.
    fn field_k(&self, kind: CurveKind, v: &View, x: f64) -> (f64, usize) {
        self.evals.set(self.evals.get() + 1);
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

    /// Whether the forward curve from (s, x) rises above the MVC within its first step,
    /// where it cannot slide along it.
    fn meets_mvc_at_once(&mut self, s: f64, x: f64) -> bool {
        let c = self.c;
        let next = match self.node_index(s) {
            Some(i) => i + 1,
            None => c.interval(s) + 1,
        };
        if next >= c.nodes() {
            return false;
        }
        let (_, end) = self.integrate_until(CurveKind::Accel, s, x, &[], None, Some(next));
        matches!(end, End::HitMvc(i) if self.slide_rate(i).is_none())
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
}
