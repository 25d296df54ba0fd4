//! Time-optimal path parameterisation on the canonical constraint form.
//! Independent of robots: it sees coefficient arrays along s, nothing else.

mod bounds;
mod constraints;
mod lp2;
pub mod phase_plane;
pub mod reachability;
mod trajectory;

pub use bounds::{accel_bounds, max_velocity};
pub use constraints::{Constraints, Point, View, lagrange_weights};
pub use phase_plane::{Curve, CurveKind, Knot, Options, Profile, SwitchKind, SwitchPoint, solve};
pub use trajectory::{Sample, Trajectory, eval_quintic, quintic};

/// Which algorithm finds the time-optimal profile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Integration of the phase plane with switching points (the paper's method):
    /// exact for viscous friction, constraints met between nodes to O(h⁴).
    #[default]
    PhasePlane,
    /// Reachability analysis (TOPP-RA): takes free variables (optimal load sharing).
    Reachability,
}

option_names!(Solver, "solver", { PhasePlane => "phase-plane", Reachability => "reachability" });

/// Why no time-optimal profile could be produced.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ToppError {
    #[error("invalid constraint data: {0}")]
    BadInput(String),
    #[error("infeasible even at rest at s = {s}: constraint {constraint} cannot be met with ṡ = 0")]
    InfeasibleAtRest { s: f64, constraint: usize },
    #[error("the boundary velocity ṡ = {sd} at s = {s} exceeds the maximum velocity curve ({sd_max})")]
    BoundaryVelocity { s: f64, sd: f64, sd_max: f64 },
    #[error("the path cannot be traversed: ṡ falls to zero at s = {s}")]
    Stalled { s: f64 },
    #[error("cannot reach the final velocity ṡ = {sd} at s = {s}")]
    FinalVelocity { s: f64, sd: f64 },
    #[error("no switching point found on the maximum velocity curve for s in [{from}, {to}]")]
    NoSwitchPoint { from: f64, to: f64 },
    #[error("constraint {constraint} has a term linear in ṡ (viscous friction) at s = {s}: {REACHABILITY_FORM}")]
    LinearInSpeed { s: f64, constraint: usize },
}

/// Why the reachability solver refuses viscous terms.
pub const REACHABILITY_FORM: &str =
    "the reachability solver's constraints are linear in (s̈, ṡ²); use the phase-plane solver";
