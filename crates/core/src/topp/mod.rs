//! Time-optimal path parameterisation on the canonical constraint form.
//! Independent of robots: it sees coefficient arrays along s, nothing else.

mod bounds;
mod constraints;
mod lp2;
pub mod phase_plane;
pub mod profile;
pub mod projection;
pub mod reachability;
mod split;
mod trajectory;

pub use bounds::{AtRest, accel_bounds, max_velocity};
pub use constraints::{Constraints, Point, View, lagrange_weights};
pub use phase_plane::{Curve, CurveKind, Options, solve};
pub use profile::{Knot, Method, Profile, SwitchKind, SwitchPoint};
pub use trajectory::{Sample, Trajectory, eval_quintic, hermite5, hermite5_slope_sign, quintic};

/// Which algorithm finds the time-optimal profile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Integration of the phase plane with switching points (the paper's method):
    /// exact for viscous friction, constraints met between nodes to O(h⁴); takes one
    /// free variable (optimal sharing between two point grasps).
    #[default]
    PhasePlane,
    /// Reachability analysis (TOPP-RA): takes any number of free variables.
    Reachability,
}

option_names!(Solver, "solver", { PhasePlane => "phase-plane", Reachability => "reachability" });

/// The ṡ² below which the maximum velocity curve is no motion that double precision
/// can time: where it stays below on the whole path (ṡ < 1e-100 1/s, T beyond 1e100 s),
/// ṡ² and its products reach the end of the floating-point range (1e-308) and the
/// numbers are rounding (as with limits scaled by 1e-150).
pub const X_CRAWL: f64 = 1e-200;

/// An error where the maximum velocity curve `mvc` (ṡ² at the nodes of `c`; NaN
/// counts as 0) stays below [`X_CRAWL`] on the whole path.
fn crawls(c: &Constraints, mvc: &[f64]) -> Result<(), ToppError> {
    let (at, top) = mvc.iter().enumerate().fold((0, 0.0f64), |b, (i, &x)| if x > b.1 { (i, x) } else { b });
    if top >= X_CRAWL {
        return Ok(());
    }
    Err(ToppError::BadInput(format!(
        "the limits allow at most ṡ = {} 1/s anywhere on the path (at s = {:.6}): the motion would last beyond 1e100 s, and ṡ² is at the end of double precision's range (are limits or their scales out of any physical scale?)",
        crate::math::human(top.sqrt()),
        c.s[at]
    )))
}

/// [`ToppError::InfiniteAcceleration`] at an end of `c` below the maximum velocity
/// curve `mvc` (at rest, say) where no row with a finite bound depends on s̈: the
/// motion would leave it (or arrive) with ṡ jumping, at infinite acceleration (the
/// reachability solver's first stage would make it 1/h, the grid's). Not at a fold,
/// where every inertia is zero and no joint moves whatever ṡ is.
fn accelerates(c: &Constraints, mvc: &[f64], x_start: f64, x_end: f64) -> Result<(), ToppError> {
    let n = c.nodes() - 1;
    for (i, x) in [(0, x_start), (n, x_end)] {
        let v = c.node(i);
        let bounds_sdd = (0..c.k).any(|j| v.bounded(j) && v.a[j] != 0.0);
        if !bounds_sdd && !c.is_fold(i) && x < mvc[i] * (1.0 - 1e-9) {
            return Err(ToppError::InfiniteAcceleration { s: c.s[i] });
        }
    }
    Ok(())
}

/// [`ToppError::Unbounded`] where no row of `c` has a finite bound at any node: the
/// solvers would answer with their own boxes, not with any limit of the task.
fn limited(c: &Constraints) -> Result<(), ToppError> {
    if c.lo.iter().chain(&c.hi).any(|v| v.is_finite()) {
        return Ok(());
    }
    Err(ToppError::Unbounded { s: c.s[0] })
}

/// What every time-optimal solver does: the fastest profile within `c` from
/// ṡ(s₀)² = `x_start` to ṡ(s_N)² = `x_end`.
pub trait TimeOptimal {
    /// Solves; the profile says which method made it ([`Profile::method`]).
    fn solve(&self, c: &Constraints, x_start: f64, x_end: f64) -> Result<Profile, ToppError>;
}

/// The phase-plane solver ([`phase_plane`]) with its options.
#[derive(Clone, Debug, Default)]
pub struct PhasePlane(pub Options);

impl TimeOptimal for PhasePlane {
    /// With free variables, on the constraints they are projected out of
    /// ([`projection`]); errors then name the first original row behind the row.
    fn solve(&self, c: &Constraints, x_start: f64, x_end: f64) -> Result<Profile, ToppError> {
        let solve =
            |c: &Constraints, x0, x1| split::solve(c, x0, x1, |c, x0, x1| phase_plane::solve(c, x0, x1, &self.0));
        if c.m == 0 {
            return solve(c, x_start, x_end);
        }
        let p = projection::project(c)?;
        solve(&p.constraints, x_start, x_end).map_err(|e| p.named(e))
    }
}

/// The reachability solver ([`reachability`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Reachability;

impl TimeOptimal for Reachability {
    /// Several free variables are projected out first ([`projection::project_many`]),
    /// leaving the exact two-variable LPs; where they cannot be, each stage is one
    /// general LP over them. (One the solver projects itself, per node.)
    fn solve(&self, c: &Constraints, x_start: f64, x_end: f64) -> Result<Profile, ToppError> {
        // Folds are no split for it: a stage of a fold's bracket meets both sides'
        // limits, first order like every stage.
        if c.m < 2 {
            return reachability::solve(c, x_start, x_end);
        }
        match projection::project_many(c) {
            Ok(p) => reachability::solve(&p.constraints, x_start, x_end).map_err(|e| p.named(e)),
            Err(_) => reachability::solve(c, x_start, x_end),
        }
    }
}

impl Solver {
    /// The solver this names; `options` are the phase plane's.
    pub fn with(self, options: &Options) -> Box<dyn TimeOptimal> {
        match self {
            Solver::PhasePlane => Box::new(PhasePlane(options.clone())),
            Solver::Reachability => Box::new(Reachability),
        }
    }
}

/// Why no time-optimal profile could be produced.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ToppError {
    /// The constraint arrays are inconsistent (sizes, order, NaN).
    #[error("invalid constraint data: {0}")]
    BadInput(String),
    /// A constraint's coefficient (of s̈, ṡ², ṡ, the constant or a free variable) is NaN
    /// or infinite (numbers beyond floating-point range: a mass, inertia or gear far out
    /// of any physical scale).
    #[error("constraint {constraint} has a non-finite coefficient at s = {s}")]
    NonFinite {
        /// Where first.
        s: f64,
        /// Which constraint.
        constraint: usize,
    },
    /// Some constraint cannot be met even at rest: alone (without inertia there), or
    /// with another that asks for s̈ on the other side of a gap.
    #[error(
        "infeasible even at rest at s = {s}: constraint {constraint}{} cannot be met with ṡ = 0",
        with.map(|q| format!(" together with constraint {q}")).unwrap_or_default()
    )]
    InfeasibleAtRest {
        /// Where.
        s: f64,
        /// Which constraint.
        constraint: usize,
        /// The constraint it fails together with (none: alone).
        with: Option<usize>,
    },
    /// Several constraints with free variables that no choice of them meets all at
    /// once at rest (each alone could be).
    #[error(
        "infeasible even at rest at s = {s}: constraints {constraints:?} cannot all be met with ṡ = 0, whatever the free variables"
    )]
    InfeasibleTogether {
        /// Where.
        s: f64,
        /// Which constraints (increasing).
        constraints: Vec<usize>,
    },
    /// A boundary speed above the maximum velocity curve.
    #[error(
        "the boundary velocity ṡ = {} 1/s at s = {s:.6} exceeds the maximum velocity curve: the limits allow at most ṡ = {} 1/s there",
        crate::math::human(*sd),
        crate::math::human(*sd_max)
    )]
    BoundaryVelocity {
        /// Where.
        s: f64,
        /// The speed asked for.
        sd: f64,
        /// The most the constraints allow there.
        sd_max: f64,
    },
    /// Nothing bounds ṡ at s: no constraint there has a limit that acts, so the
    /// fastest motion would pass it in no time (a solver's box would be the answer).
    #[error(
        "nothing limits the motion at s = {s:.6}: no torque, speed, acceleration or force limit bounds ṡ there, so the time-optimal motion would pass it in no time; give the robots limits that act along the path"
    )]
    Unbounded {
        /// Where first.
        s: f64,
    },
    /// Nothing bounds s̈ at an end of the path that the motion must leave or reach
    /// below the maximum velocity curve (at rest): ṡ would jump there.
    #[error(
        "nothing bounds the acceleration at s = {s:.6}: no torque, acceleration or force limit there depends on s̈, so ṡ would jump there, from the task's ṡ at that end (rest) to what the speed limits allow, at infinite joint accelerations; give the robots torque or acceleration limits"
    )]
    InfiniteAcceleration {
        /// The end.
        s: f64,
    },
    /// The path's parameter comes to rest at s, an end of the phase plane's stretch:
    /// the path's velocity and acceleration per unit s vanish there (an eased s), so
    /// no constraint bounds ṡ next to it and no curve of the phase plane starts there.
    #[error(
        "the path's parameter comes to rest at s = {s:.6}: the path's velocity and acceleration per unit s vanish there (as where s is eased, smootherstep say), so no limit bounds ṡ next to it and the phase plane cannot start its profile there; parameterise the path by s itself, not an easing of it: the timing is what the planner computes"
    )]
    ParameterAtRest {
        /// Where.
        s: f64,
    },
    /// No profile gets past s: ṡ would have to fall to zero.
    #[error("the path cannot be traversed: ṡ falls to zero at s = {s:.6}")]
    Stalled {
        /// Where.
        s: f64,
    },
    /// The end speed cannot be reached.
    #[error(
        "cannot reach the final velocity ṡ = {} 1/s at s = {s:.6}: from the start, the limits do not let the motion reach that speed by the end",
        crate::math::human(*sd)
    )]
    FinalVelocity {
        /// The end of the path.
        s: f64,
        /// The speed asked for.
        sd: f64,
    },
    /// The phase-plane search found no switching point where one must be.
    #[error("no switching point found on the maximum velocity curve for s in [{from:.6}, {to:.6}]")]
    NoSwitchPoint {
        /// Start of the stretch searched.
        from: f64,
        /// Its end.
        to: f64,
    },
    /// Viscous terms given to the reachability solver.
    #[error("constraint {constraint} has a term linear in ṡ (viscous friction) at s = {s}: {REACHABILITY_FORM}")]
    LinearInSpeed {
        /// Where first.
        s: f64,
        /// Which constraint.
        constraint: usize,
    },
    /// Free variables that cannot be projected out of the constraints
    /// ([`projection`]), which the phase plane needs.
    #[error(
        "the free variables (internal forces) cannot be projected out of the constraints: {0}; the reachability solver takes them as one general LP per stage"
    )]
    CannotProject(String),
    /// The rows the internal forces project into take more memory than is left for
    /// them on this grid.
    #[error(
        "the internal forces projected out of the constraints leave {rows} rows per node: on {nodes} nodes they take more memory than the plan's budget leaves; plan on a grid of at most about {most} intervals, or with min-norm load sharing"
    )]
    TooLarge {
        /// Rows per node.
        rows: usize,
        /// Nodes of the grid.
        nodes: usize,
        /// The most nodes that fit.
        most: usize,
    },
    /// A broken invariant of the solver itself, not of its input: a bug to report.
    #[error("internal error of the time-optimal solver ({0}); please report it with the task")]
    Internal(&'static str),
}

/// Why the reachability solver refuses viscous terms.
pub const REACHABILITY_FORM: &str =
    "the reachability solver's constraints are linear in (s̈, ṡ²); use the phase-plane solver";
