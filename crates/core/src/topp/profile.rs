//! The solver-neutral result: the time-optimal profile ṡ(s) as knots, its switching
//! points and maximum velocity curve, and what the method that made it carries
//! besides ([`Method`]). Both solvers return it; the plan and the figures read it.

use super::phase_plane::Curve;
use serde::Serialize;

/// What kind of switching point.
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

/// A switching point of the profile: where it changes from one bound to the other.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SwitchPoint {
    /// Where.
    pub s: f64,
    /// ṡ at the switch.
    pub sd: f64,
    /// What kind.
    pub kind: SwitchKind,
}

/// A corner of the optimal profile: x = ṡ² and s̈ on either side.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Knot {
    /// Where.
    pub s: f64,
    /// ṡ² there.
    pub x: f64,
    /// s̈ just before.
    pub u_left: f64,
    /// s̈ just after.
    pub u_right: f64,
}

/// The time-optimal ṡ(s), whichever solver made it.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    /// x = ṡ² and s̈ at every corner; the profile between them is the solver's curve
    /// (integrated for the phase plane, constant s̈ per stage for reachability).
    pub knots: Vec<Knot>,
    /// Its switching points.
    pub switches: Vec<SwitchPoint>,
    /// Maximum velocity curve (as x = ṡ²) at the grid nodes; ∞ where unbounded.
    pub mvc: Vec<f64>,
    /// The method, and what it carries.
    pub method: Method,
}

/// How a profile was made, with what only that method produces.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Integration of the phase plane with switching points: limits met between
    /// knots to O(h⁴).
    PhasePlane {
        /// Every integral curve the search produced (the profile is their lower envelope).
        curves: Vec<Curve>,
        /// Whether s̈'s bounds have ṡ-linear (viscous) terms: next to rest x = ṡ² then
        /// has a √|s − s_rest| term, which the timing law models there.
        viscous: bool,
    },
    /// Discrete reachability (TOPP-RA): limits met at the grid points.
    Reachability {
        /// The controllable set [x_lo, x_hi] at every node.
        controllable: Vec<[f64; 2]>,
        /// With free variables (optimal load sharing): λ at the start and the end of
        /// every stage, 2m values per stage ([`Profile::internal_force`]); empty without.
        internal: Vec<f64>,
    },
}

impl Method {
    /// The phase plane's integral curves (none for reachability).
    pub fn into_curves(self) -> Vec<Curve> {
        match self {
            Method::PhasePlane { curves, .. } => curves,
            Method::Reachability { .. } => Vec::new(),
        }
    }
}

impl Profile {
    /// The phase plane's integral curves (none for reachability).
    pub fn curves(&self) -> &[Curve] {
        match &self.method {
            Method::PhasePlane { curves, .. } => curves,
            Method::Reachability { .. } => &[],
        }
    }

    /// The reachability solver's controllable sets (none for the phase plane).
    pub fn controllable(&self) -> &[[f64; 2]] {
        match &self.method {
            Method::Reachability { controllable, .. } => controllable,
            Method::PhasePlane { .. } => &[],
        }
    }

    /// The free variables λ per stage (see [`Method::Reachability`]); empty when none
    /// were chosen.
    pub fn internal(&self) -> &[f64] {
        match &self.method {
            Method::Reachability { internal, .. } => internal,
            Method::PhasePlane { .. } => &[],
        }
    }

    /// Free variable j (of `m`) within stage i at the fraction θ ∈ [0, 1] across it:
    /// linear between the values chosen at the stage's two ends; 0 when none were chosen.
    pub fn internal_force(&self, i: usize, theta: f64, j: usize, m: usize) -> f64 {
        let lam = self.internal();
        if m == 0 || lam.is_empty() {
            return 0.0;
        }
        let base = i * 2 * m;
        lam[base + j] * (1.0 - theta) + lam[base + m + j] * theta
    }

    /// Whether the method guarantees the limits between knots (the phase plane) or
    /// only at the grid points (reachability).
    pub fn exact_between_knots(&self) -> bool {
        matches!(self.method, Method::PhasePlane { .. })
    }
}

/// Cubic Hermite through (s0, x0) and (s1, x1) with slopes m0, m1, at s.
pub(crate) fn hermite(s0: f64, s1: f64, x0: f64, x1: f64, m0: f64, m1: f64, s: f64) -> f64 {
    let h = s1 - s0;
    let t = (s - s0) / h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * x0 + (t3 - 2.0 * t2 + t) * h * m0 + (-2.0 * t3 + 3.0 * t2) * x1 + (t3 - t2) * h * m1
}
