//! A cooperative task and its path dynamics: each arm's joint path q(s), q'(s), q''(s)
//! (paper eqs. 5–9), the object wrench F_o = F_o1·s̈ + F_o2·ṡ² + F_o3 (eq. 12), its
//! split between the arms (eqs. 13–16) and every joint torque as
//! a·s̈ + b·ṡ² + c + d·ṡ (eqs. 17–18), sampled on a grid of s.

use super::grasp::{Grasp, GraspMap};
use super::object::{Object, ObjectLimits};
use super::path::{ObjectPath, PathPoint};
use super::rows::{ArmTerms, FrictionRows, GraspForceRows, JointRateRows, NodeRows, ObjectRows, TorqueRows};
use crate::math::{JVec, Vec3, Vec6};
use crate::robot::chain::{BodyGeometry, Chain};
use crate::robot::dynamics::{friction, mass_geometry, rnea};
use crate::robot::ik::{self, Extra, IkData, IkError, IkOptions, Target, TaskSolve};
use crate::robot::kinematics::{forward, jacobian, velocity_product};
use crate::robot::{ModelError, Robot};
use crate::topp::Constraints;
use std::sync::Arc;

/// One arm of the task: the robot (placed by its base pose), its IK seed and its grasp.
#[derive(Clone, Debug)]
pub struct Arm {
    /// The robot, placed by its base pose.
    pub robot: Robot,
    /// Initial guess for the inverse kinematics at s_start, full chain \[rad].
    pub seed: JVec,
    /// How it holds the object.
    pub grasp: Grasp,
    /// Largest force the grasp may carry along each axis of the object frame \[N]
    /// (|f_x|, |f_y|, |f_z| ≤ limit); `None`: only the torque limits bound it.
    pub grasp_force_limit: Option<f64>,
    /// For an arm with more moving joints than its grasp needs: the posture of its
    /// redundancy rule ([`super::redundancy`]), full chain \[rad]; `None`: the seed.
    pub posture: Option<JVec>,
}

impl Arm {
    /// The arm's redundancy rule (none unless it is redundant).
    pub fn rule(&self) -> Result<Extra, String> {
        super::redundancy::rule(&self.robot, &self.grasp, self.posture.as_ref().unwrap_or(&self.seed))
    }

    /// Its moving-joint chain, whose inverse kinematics meets the redundancy rule.
    pub(crate) fn chain(&self) -> Chain {
        // Validated tasks have a rule that can be made (Task::validate).
        Chain::new(&self.robot).with_extra(self.rule().unwrap_or_default())
    }
}

/// Everything that defines a planning problem.
#[derive(Clone)]
pub struct Task {
    /// Its name, in messages and outputs.
    pub name: String,
    /// The arms, in order (arm 1 first).
    pub arms: Vec<Arm>,
    /// The object carried.
    pub object: Object,
    /// The object's path, a function of s.
    pub path: Arc<dyn ObjectPath>,
    /// Where the motion starts on the path.
    pub s_start: f64,
    /// Where it ends.
    pub s_end: f64,
    /// Boundary path speeds ṡ \[1/s] (0 for rest to rest): at the start…
    pub sd_start: f64,
    /// …and at the end.
    pub sd_end: f64,
    /// Viscous and Coulomb joint friction on or off.
    pub friction: bool,
    /// World gravity [m/s²].
    pub gravity: Vec3,
    /// Limits on the object's speed, acceleration and angular speed.
    pub object_limits: ObjectLimits,
}

/// The shortest s range a task may have, relative to 1 + |s| at its ends. The
/// solvers' tolerances in s are about 1e-12 absolute (tuned on s in [0, 1] and on
/// arc lengths in metres): over ranges below 1e-6 plans come out wrong — faster
/// than the optimum by 0.05 % at 1e-7 on a fine grid, or an empty profile (T = 0)
/// at 1e-14 — while ranges up to 1e9 plan as at 1 (`tests/task.rs`).
pub const MIN_RANGE: f64 = 1e-6;

#[derive(Debug, thiserror::Error, PartialEq)]
/// Why a task cannot be sampled.
pub enum TaskError {
    #[error("the task has no arms")]
    /// A task without arms.
    NoArms,
    #[error("arm {arm}: {source}")]
    /// An arm's robot description is unusable.
    Model {
        /// Arm number (1-based).
        arm: usize,
        /// Why.
        source: ModelError,
    },
    #[error("arm {arm}: {what}")]
    /// An arm's setup is wrong (grasp, seed, limits).
    Arm {
        /// Arm number (1-based).
        arm: usize,
        /// What is wrong.
        what: String,
    },
    #[error("arm {arm} at s = {s:.6}: {source}")]
    /// An arm's inverse kinematics fails on the path.
    Ik {
        /// Arm number (1-based).
        arm: usize,
        /// Where.
        s: f64,
        /// Why.
        source: IkError,
    },
    #[error(
        "arm {arm} at s = {s:.6}: the configuration it started in cannot follow the path here, though another holds the grasp (its inverse kinematics, continued from s = {from:.6}, finds none nearby: its branch runs out of reach); start the arm on another branch, with a seed near a configuration that holds the whole path"
    )]
    /// An arm's joint path cannot be continued where a configuration on another
    /// branch holds the grasp.
    BranchEnds {
        /// Arm number (1-based).
        arm: usize,
        /// Where.
        s: f64,
        /// The last s it reached.
        from: f64,
    },
    #[error(
        "arm {arm} at s = {s:.6}: the joint path jumps by {jump:.3} rad between grid points (a singularity or a change of IK branch)"
    )]
    /// An arm's joint path jumps between grid points.
    Jump {
        /// Arm number (1-based).
        arm: usize,
        /// Where.
        s: f64,
        /// By how much \[rad].
        jump: f64,
    },
    #[error("at s = {s:.6} the object needs a wrench the grasps cannot apply (residual {residual:.3e})")]
    /// The grasps cannot apply the object's wrench.
    Ungraspable {
        /// Where.
        s: f64,
        /// The part of the wrench left over.
        residual: f64,
    },
    #[error("the path is not finite at s = {s}")]
    /// The path is NaN or infinite.
    BadPath {
        /// Where.
        s: f64,
    },
    #[error("the path failed at s = {s}: {msg}")]
    /// The path function failed.
    PathFailed {
        /// Where.
        s: f64,
        /// Its message.
        msg: String,
    },
    #[error("the path jumps at s = {s:.6}: its {part} changes by {} {unit} at once (a discontinuity the object cannot follow); make the path continuous there", crate::math::human(*size))]
    /// The path jumps in value.
    PathJump {
        /// Where.
        s: f64,
        /// Position or orientation.
        part: &'static str,
        /// Unit of `size`.
        unit: &'static str,
        /// The jump.
        size: f64,
    },
    #[error(
        "the path has a corner at s = {s:.6}: its {part} derivative jumps from {} to {} (a tangent break: the object would have to stop there); round the corner, or plan [s_start, {s:.6}] and [{s:.6}, s_end] as two tasks that stop there",
        crate::math::human_vec(before),
        crate::math::human_vec(after)
    )]
    /// The path's tangent breaks (a corner or a reversal).
    PathCorner {
        /// Where.
        s: f64,
        /// Position or orientation.
        part: &'static str,
        /// The derivative before.
        before: [f64; 3],
        /// The derivative after.
        after: [f64; 3],
    },
    #[error(
        "the path's derivatives do not match its values at s = {s:.6}: its {part} changes at {} {unit} per unit s, but its jets say {} (is the path built from `s.value`, or from a function that drops derivatives?)",
        crate::math::human_vec(values),
        crate::math::human_vec(jets)
    )]
    /// The path's derivatives disagree with its values.
    PathJets {
        /// Where first seen.
        s: f64,
        /// Position or orientation.
        part: &'static str,
        /// Unit of the values.
        unit: &'static str,
        /// What the jets say, per unit s.
        jets: [f64; 3],
        /// What the values say, per unit s.
        values: [f64; 3],
    },
    #[error(
        "the path varies faster than its check can resolve after s = {s:.6} (its derivatives disagree with its values on a finer and finer grid); smooth it or give a finer grid"
    )]
    /// The path check could not settle within its budget.
    PathUnresolved {
        /// Where it stopped.
        s: f64,
    },
    #[error("s = {} is outside the path, which runs over [0, {}]: set s_start and s_end inside it", crate::math::human(*s), crate::math::human(*length))]
    /// s_start or s_end outside a native path.
    OutsidePath {
        /// The s given.
        s: f64,
        /// The path's length.
        length: f64,
    },
    #[error("the s range [{start}, {end}] is empty")]
    /// s_end is not after s_start.
    EmptyRange {
        /// s_start.
        start: f64,
        /// s_end.
        end: f64,
    },
    #[error(
        "the s range from {start} to {end} is {} long, shorter than {}·(1 + its largest |s|): the solvers resolve s to about 1e-12 (absolutely, not relative to the range), so a plan on it would not be exact; parametrise the path over a longer range of s (a native path: the object moves less than a micrometre)",
        crate::math::human(*end - *start),
        crate::math::human(MIN_RANGE)
    )]
    /// s_end − s_start below [`MIN_RANGE`]·(1 + |s|).
    ShortRange {
        /// s_start.
        start: f64,
        /// s_end.
        end: f64,
    },
    #[error(
        "the path does not move: its velocity (position and orientation per unit s) is zero all along [{}, {}]",
        crate::math::human(*start),
        crate::math::human(*end)
    )]
    /// A path whose velocity is zero at every grid point: nothing to plan.
    StillPath {
        /// s_start.
        start: f64,
        /// s_end.
        end: f64,
    },
    #[error(
        "the path's parameter comes to rest at s = {s:.6} inside the path, which goes on in its own direction there: its velocity per unit s vanishes (as where s is eased, s³ say), so the object need not stop there but ṡ would have to be unbounded; parameterise the path by s itself, not an easing of it: the timing is what the planner computes"
    )]
    /// The path's velocity vanishes at an inner s without the path turning there.
    ParameterAtRest {
        /// Where.
        s: f64,
    },
    #[error("invalid task: {0}")]
    /// Anything else wrong with the task.
    Invalid(String),
}

/// What a constraint row limits; written by its kebab-case name (`grasp-force`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// A joint torque [N m]; `joint` is the joint number.
    Torque,
    /// A component of the grasp force along an object axis \[N]; `joint` is the axis 1–3.
    GraspForce,
    /// A joint's speed: the row is q̇² = q′²·ṡ², its limit v² [rad²/s²] (the solvers'
    /// form is linear in ṡ²; [`ConstraintLabel::physical_limit`] is v).
    Velocity,
    /// A joint's acceleration q̈ = q′·s̈ + q″·ṡ² [rad/s²].
    Acceleration,
    /// The object's speed: the row is |ṗ|² = |P′|²·ṡ², its limit v² [m²/s²].
    ObjectSpeed,
    /// The object's angular speed: |ω|² = |Ω|²·ṡ², its limit w² [rad²/s²].
    ObjectAngularSpeed,
    /// One side `joint` (1-based) of the polygon that bounds the object's acceleration
    /// ([`super::ACCELERATION_SIDES`]); its limit a·cos(π/(2·sides)) [m/s²].
    ObjectAcceleration,
}

option_names!(RowKind, "row kind", {
    Torque => "torque", GraspForce => "grasp-force", Velocity => "velocity", Acceleration => "acceleration",
    ObjectSpeed => "object-speed", ObjectAngularSpeed => "object-angular-speed", ObjectAcceleration => "object-acceleration",
});

// One table of names: JSON files write a kind as Display does.
impl serde::Serialize for RowKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Which arm and joint (or grasp-force axis) a constraint row belongs to.
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct ConstraintLabel {
    /// 1-based arm number.
    pub arm: usize,
    /// 1-based joint number in the arm's chain (axis 1–3 for a grasp force).
    pub joint: usize,
    /// The row's bound, ±limit (torque \[N m], force \[N], speed² [rad²/s²] or
    /// acceleration [rad/s²]).
    pub limit: f64,
    /// What the row limits.
    pub kind: RowKind,
}

impl ConstraintLabel {
    /// The limit in the quantity's own unit: v for a speed row (whose bound is v²),
    /// else the row's bound.
    pub fn physical_limit(&self) -> f64 {
        match self.kind {
            RowKind::Velocity | RowKind::ObjectSpeed | RowKind::ObjectAngularSpeed => self.limit.sqrt(),
            RowKind::ObjectAcceleration => self.limit / super::object::acceleration_inscribed(),
            _ => self.limit,
        }
    }

    /// The quantity's unit.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            RowKind::Torque => "N m",
            RowKind::GraspForce => "N",
            RowKind::Velocity => "rad/s",
            RowKind::Acceleration => "rad/s²",
            RowKind::ObjectSpeed => "m/s",
            RowKind::ObjectAngularSpeed => "rad/s",
            RowKind::ObjectAcceleration => "m/s²",
        }
    }
}

impl std::fmt::Display for ConstraintLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            RowKind::Torque => write!(f, "arm {} joint {}", self.arm, self.joint),
            RowKind::GraspForce => {
                write!(f, "arm {} grasp force along object {}", self.arm, ["x", "y", "z"][self.joint - 1])
            }
            RowKind::Velocity => write!(f, "arm {} joint {} speed", self.arm, self.joint),
            RowKind::Acceleration => write!(f, "arm {} joint {} acceleration", self.arm, self.joint),
            RowKind::ObjectSpeed => write!(f, "object speed"),
            RowKind::ObjectAngularSpeed => write!(f, "object angular speed"),
            RowKind::ObjectAcceleration => write!(f, "object acceleration"),
        }
    }
}

/// One arm's joint path at the grid nodes (full chain vectors).
#[derive(Clone, Debug, Default)]
pub struct JointPath {
    /// q at each node.
    pub q: Vec<JVec>,
    /// dq/ds…
    pub dq: Vec<JVec>,
    /// …and d²q/ds².
    pub ddq: Vec<JVec>,
    /// The Jacobian's Hadamard ratio at each node (1: orthogonal columns, 0: singular).
    pub conditioning: Vec<f64>,
    /// Chain joints that do not move along the whole path (their q′ is rounding, below
    /// 10⁻¹⁰ of the arm's fastest, as the base joint on a vertical path): q′ is zero
    /// at every node, and they have no kinetic friction and no reversals.
    pub still: Vec<bool>,
    /// Per interval and joint, the sign q′ keeps across it, or 0 where it may change
    /// ([`crate::topp::hermite5_slope_sign`]): Coulomb friction's sign between the
    /// nodes without evaluating the joint path (empty without friction).
    pub slope_sign: Vec<[i8; crate::math::MAX_JOINTS]>,
}

/// A joint's |q′| over the arm's fastest up to which it does not move: far above the
/// rounding of a still joint's rate (10⁻¹⁷), far below any motion.
const STILL: f64 = 1e-10;

/// The task sampled on the grid: what the solver needs and what the plan reports.
#[derive(Clone, Debug)]
pub struct PathDynamics {
    /// The grid.
    pub s: Vec<f64>,
    /// Every arm's joint path.
    pub joints: Vec<JointPath>,
    /// What each constraint row is.
    pub labels: Vec<ConstraintLabel>,
    /// The solver's view: every joint torque as a·s̈ + b·ṡ² + c + d·ṡ within its limits,
    /// Coulomb friction folded into c (for ṡ > 0) except next to a joint reversal,
    /// where c is rigid-body only and the bounds are tightened for both signs.
    pub constraints: Constraints,
    /// c without Coulomb friction (node-major like `constraints.c`).
    pub(crate) c_rigid: Vec<f64>,
    /// Joint-side Coulomb torque (moving +, moving −) of every row; zero without friction.
    pub(crate) coulomb: Vec<(f64, f64)>,
    /// Chain index of every row's joint (its arm is `labels[k].arm`).
    pub(crate) row_joint: Vec<usize>,
    /// The object's path at the nodes as evaluated (before folds are snapped), for
    /// sampling the object without evaluating it and for a refined grid's sampling
    /// ([`Task::refine`]).
    pub(crate) path: Vec<PathPoint>,
    /// Per arm, per node: wrench coefficients (w1, w2, w3) so that the wrench the arm
    /// applies at its grasp is w1·s̈ + w2·ṡ² + w3 (world frame; force, then moment).
    pub(crate) grasp_wrench: Vec<Vec<[Vec6; 3]>>,
    /// Number m of internal forces (null space of W): 1 for two point grasps, 6 for two rigid ones.
    pub(crate) internal_dim: usize,
    /// Every row's coefficients of the internal forces λ, node-major like
    /// `Constraints::e`; the optimal load sharing hands them to the solver.
    pub(crate) internal_rows: Vec<f64>,
    /// Wrench each arm applies for a unit internal force j at node i:
    /// `internal_wrench[(i * arms + a) * m + j]` (world frame).
    pub(crate) internal_wrench: Vec<Vec6>,
    /// Joint friction on: the rows carry viscous (d) and Coulomb terms.
    pub(crate) friction: bool,
}

/// A grid, the path at its nodes as evaluated and with its folds snapped, and the
/// intervals that bracket a curvature break.
type CheckedPath = (Vec<f64>, Vec<PathPoint>, Vec<PathPoint>, Vec<usize>);

/// A value of s on the sampled grid: its interval i and the interpolation weights
/// there ([`Constraints::weights_in`]), found once for every row and wrench
/// evaluated at s.
#[derive(Clone, Copy, Debug)]
pub struct GridPoint {
    /// The grid interval [s_i, s_{i+1}] that holds s.
    pub i: usize,
    /// s itself.
    pub s: f64,
    /// (first node, nodes, weights) of the interpolation stencil.
    pub w: (usize, usize, [f64; 4]),
}

/// One node's a, b, c (rigid part) and d of a range of rows.
type StencilNode<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64]);

/// [`PathDynamics::rows_without_coulomb`] on a four-node stencil without internal
/// forces, the four nodes side by side: per node w·(a·s̈ + b·ṡ² + c), then with
/// `VISCOUS` w·d·ṡ.
#[inline(always)]
fn four_nodes<const VISCOUS: bool>(nodes: &[StencilNode; 4], wt: &[f64; 4], sd: f64, sdd: f64, out: &mut [f64]) {
    let x = sd * sd;
    let [n0, n1, n2, n3] = *nodes;
    for j in 0..out.len() {
        let add = |v: f64, w: f64, (a, b, c, d): StencilNode| {
            let v = v + w * (a[j] * sdd + b[j] * x + c[j]);
            if VISCOUS { v + w * d[j] * sd } else { v }
        };
        out[j] = add(add(add(add(0.0, wt[0], n0), wt[1], n1), wt[2], n2), wt[3], n3);
    }
}

impl PathDynamics {
    /// The grid point of s in interval i.
    pub fn at(&self, i: usize, s: f64) -> GridPoint {
        GridPoint { i, s, w: self.constraints.weights_in(i, s) }
    }

    /// Arm `a`'s joint path at s in grid interval i: (q, dq/ds, d²q/ds²) of the chain
    /// joints `joints` (the others left 0), quintic Hermite between the nodes.
    pub fn joint_at(&self, a: usize, i: usize, s: f64, joints: &[usize]) -> (JVec, JVec, JVec) {
        let (jp, h, tau) = (&self.joints[a], self.s[i + 1] - self.s[i], s - self.s[i]);
        let mut out = (JVec::zeros(), JVec::zeros(), JVec::zeros());
        for &j in joints {
            let (y, d, dd) = crate::topp::hermite5(
                h,
                jp.q[i][j],
                jp.dq[i][j],
                jp.ddq[i][j],
                jp.q[i + 1][j],
                jp.dq[i + 1][j],
                jp.ddq[i + 1][j],
                tau,
            );
            (out.0[j], out.1[j], out.2[j]) = (y, d, dd);
        }
        out
    }

    /// The object's position at s in grid interval i (quintic Hermite of the path's
    /// nodes, so sampling needs no path evaluation).
    pub fn object_at(&self, i: usize, s: f64) -> Vec3 {
        let (p, h, tau) = (&self.path, self.s[i + 1] - self.s[i], s - self.s[i]);
        Vec3::from_fn(|r, _| {
            let (a, b) = (&p[i], &p[i + 1]);
            crate::topp::hermite5(h, a.pos[r], a.dpos[r], a.ddpos[r], b.pos[r], b.dpos[r], b.ddpos[r], tau).0
        })
    }

    /// Constraint rows `rows` at the grid point `g` and (ṡ, s̈) with the internal
    /// forces `lambda` (empty: none), into `out`: the coefficients interpolated, plus
    /// Coulomb friction of the sign of q̇_j = q'_j(s)·ṡ ([`PathDynamics::coulomb_at`]);
    /// at rest (ṡ = 0, or q'_j = 0 at a fold) static friction, none unless the limits
    /// need it (the least static friction that keeps the limit).
    pub fn rows_at(
        &self,
        g: &GridPoint,
        sd: f64,
        sdd: f64,
        rows: std::ops::Range<usize>,
        lambda: &[f64],
        out: &mut [f64],
    ) {
        self.rows_without_coulomb(g, sd, sdd, rows.clone(), lambda, out);
        if self.friction {
            self.coulomb_into(g, sd, rows, out, true);
        }
    }

    /// The static friction of rows `rows` at rest added to `out` (rows without Coulomb
    /// friction where their joints are at rest, as [`PathDynamics::rows_at`] adds it).
    pub fn add_static_friction(&self, g: &GridPoint, sd: f64, rows: std::ops::Range<usize>, out: &mut [f64]) {
        self.coulomb_into(g, sd, rows, out, false);
    }

    /// Coulomb friction added to `out`: static at rest, and that of moving joints when
    /// `moving_too` is set.
    fn coulomb_into(&self, g: &GridPoint, sd: f64, rows: std::ops::Range<usize>, out: &mut [f64], moving_too: bool) {
        let c = &self.constraints;
        let &GridPoint { i, s, .. } = g;
        for (o, row) in out.iter_mut().zip(rows) {
            let (moving, at_rest) = self.coulomb_at(g, row, sd);
            if moving == 0.0 {
                continue;
            }
            if !at_rest {
                if moving_too {
                    *o += moving;
                }
                continue;
            }
            // At rest: static friction, at the node nearest s (a rest end and a fold
            // are nodes).
            let node = if s - c.s[i] <= c.s[i + 1] - s { i } else { i + 1 };
            let idx = c.index(node, row);
            *o += FrictionRows::at_rest(*o, moving, c.lo[idx], c.hi[idx]);
        }
    }

    /// [`PathDynamics::rows_at`] without Coulomb friction (viscous friction included).
    pub fn rows_without_coulomb(
        &self,
        g: &GridPoint,
        sd: f64,
        sdd: f64,
        rows: std::ops::Range<usize>,
        lambda: &[f64],
        out: &mut [f64],
    ) {
        let c = &self.constraints;
        let (i0, nw, wt) = g.w;
        let x = sd * sd;
        let out = &mut out[..rows.len()];
        let n = out.len();
        if nw == 4 && lambda.is_empty() {
            // The four nodes side by side, one pass (the same sums in the same order as
            // the loop below).
            let at = |p: usize| {
                let r = c.range(i0 + p, rows.clone());
                (&c.a[r.clone()][..n], &c.b[r.clone()][..n], &self.c_rigid[r.clone()][..n], &c.d[r][..n])
            };
            let nodes = std::array::from_fn(at);
            if self.friction {
                four_nodes::<true>(&nodes, &wt, sd, sdd, out);
            } else {
                four_nodes::<false>(&nodes, &wt, sd, sdd, out);
            }
            return;
        }
        out.fill(0.0);
        for (p, &w) in wt.iter().enumerate().take(nw) {
            let r = c.range(i0 + p, rows.clone());
            // Slices of the output's length, indexed alike: the loops vectorise.
            let (a, b, cr) = (&c.a[r.clone()][..n], &c.b[r.clone()][..n], &self.c_rigid[r.clone()][..n]);
            for j in 0..n {
                out[j] += w * (a[j] * sdd + b[j] * x + cr[j]);
            }
            // The viscous terms exist only with friction.
            if self.friction {
                let dd = &c.d[r][..n];
                for j in 0..n {
                    out[j] += w * dd[j] * sd;
                }
            }
            if !lambda.is_empty() {
                for (o, row) in out.iter_mut().zip(rows.clone()) {
                    for (l, e) in lambda.iter().zip(c.free(i0 + p, row)) {
                        *o += w * e * l;
                    }
                }
            }
        }
    }

    /// Row `row`'s Coulomb friction at the grid point `g` for forward motion: that of
    /// the sign of q'_j(s) (at a node where it is exactly zero, the side's:
    /// `FrictionRows::moving`). Inside a break's bracket (a millionth
    /// of a step; at a joint reversal q'_j passes zero there, the joint is at its
    /// reversal and its friction static) the blend of the two sides the solver
    /// planned with. Also whether the joint is at rest at ṡ = `sd` there, its friction
    /// static: ṡ = 0, or q'_j = 0 (a fold, at rest whatever ṡ is).
    pub fn coulomb_at(&self, g: &GridPoint, row: usize, sd: f64) -> (f64, bool) {
        let (pos, neg) = self.coulomb[row];
        if (pos, neg) == (0.0, 0.0) {
            return (0.0, false);
        }
        let c = &self.constraints;
        let &GridPoint { i, s, .. } = g;
        let j = self.row_joint[row];
        let arm = self.labels[row].arm - 1;
        if self.joints[arm].still[j] {
            return (0.0, false);
        }
        let of = |sign: i8| match sign {
            1 => pos,
            -1 => neg,
            _ => 0.0,
        };
        let dq = |n: usize| self.joints[arm].dq[n][j];
        let node = |n: usize| of(FrictionRows::moving(c, dq, n));
        let (moving, fold) = if c.inside_break(i, s) {
            let th = (s - c.s[i]) / (c.s[i + 1] - c.s[i]);
            ((1.0 - th) * node(i) + th * node(i + 1), dq(i) == 0.0 && dq(i + 1) == 0.0)
        } else if s == c.s[i] || s == c.s[i + 1] {
            let n = if s == c.s[i] { i } else { i + 1 };
            (node(n), dq(n) == 0.0)
        } else if let sign @ (1 | -1) = self.joints[arm].slope_sign[i][j] {
            (of(sign), false)
        } else {
            let v = self.joint_at(arm, i, s, &[j]).1[j];
            (of(FrictionRows::sign(v)), v == 0.0)
        };
        (moving, !(sd > 0.0) || fold)
    }

    /// The wrench arm `a` applies at its grasp (world frame, force then moment) for
    /// (ṡ, s̈) at the grid point `g`, without internal forces.
    pub fn grasp_wrench_at(&self, a: usize, g: &GridPoint, sd: f64, sdd: f64) -> Vec6 {
        let (i0, nw, wt) = g.w;
        let mut wr = Vec6::zeros();
        for p in 0..nw {
            let [w1, w2, w3] = &self.grasp_wrench[a][i0 + p];
            wr += (w1 * sdd + w2 * sd * sd + w3) * wt[p];
        }
        wr
    }

    /// Chain indices of the joints of constraint rows `rows` (torque rows: one arm's
    /// moving joints, in order).
    pub fn row_joints(&self, rows: std::ops::Range<usize>) -> &[usize] {
        &self.row_joint[rows]
    }

    /// The wrench coefficients (of s̈, of ṡ², rest) arm `a` applies at node i.
    pub fn grasp_wrench_terms(&self, a: usize, i: usize) -> &[Vec6; 3] {
        &self.grasp_wrench[a][i]
    }

    /// Row `row`'s c at node i without Coulomb friction.
    pub fn rigid_c(&self, i: usize, row: usize) -> f64 {
        self.c_rigid[self.constraints.index(i, row)]
    }

    /// Row `row`'s joint-side Coulomb torque (moving +, moving −); zero without friction.
    pub fn coulomb(&self, row: usize) -> (f64, f64) {
        self.coulomb[row]
    }

    /// Number m of internal forces (the null space of W).
    pub fn internal_dim(&self) -> usize {
        self.internal_dim
    }

    /// The wrench arm `a` applies at its grasp for each unit internal force, at node i.
    pub fn internal_wrench(&self, i: usize, a: usize) -> &[Vec6] {
        let at = (i * self.joints.len() + a) * self.internal_dim;
        &self.internal_wrench[at..at + self.internal_dim]
    }

    /// The solver's constraints with the internal forces as free variables (optimal
    /// load sharing): the min-norm rows plus each internal force's coefficients.
    pub fn with_free_internal_forces(&self) -> Constraints {
        let mut c = self.constraints.clone();
        c.m = self.internal_dim;
        c.e = self.internal_rows.clone();
        c
    }

    /// The intervals (s_i, s_{i+1}) that bracket a curvature break of the path, for
    /// [`Task::resample`] on a refined grid.
    pub fn break_brackets(&self) -> Vec<(f64, f64)> {
        self.constraints.breaks.iter().map(|&i| (self.s[i], self.s[i + 1])).collect()
    }
}

/// Motion and torque of one arm at one instant (full chain vectors).
#[derive(Clone, Debug)]
pub struct ArmState {
    /// Joint positions.
    pub q: JVec,
    /// Joint velocities.
    pub qd: JVec,
    /// Joint accelerations.
    pub qdd: JVec,
    /// Joint torques.
    pub tau: JVec,
}

/// Target, and task-space first and second derivatives in s, of one arm's tool.
pub(super) struct ArmTarget {
    pub target: Target,
    pub dx: Vec6,
    ddx: Vec6,
}

pub(super) fn arm_target(grasp: &Grasp, p: &PathPoint) -> ArmTarget {
    let r = p.rot * grasp.position();
    let pos = p.pos + r;
    let dpos = p.dpos + p.omega.cross(&r);
    let ddpos = p.ddpos + p.domega.cross(&r) + p.omega.cross(&p.omega.cross(&r));
    let mut dx = Vec6::zeros();
    let mut ddx = Vec6::zeros();
    dx.fixed_rows_mut::<3>(0).copy_from(&dpos);
    ddx.fixed_rows_mut::<3>(0).copy_from(&ddpos);
    let target = match grasp {
        Grasp::Point(_) => Target::Point(pos),
        Grasp::Rigid(_, r_oi) => {
            dx.fixed_rows_mut::<3>(3).copy_from(&p.omega);
            ddx.fixed_rows_mut::<3>(3).copy_from(&p.domega);
            Target::Pose(pos, p.rot * r_oi)
        }
    };
    ArmTarget { target, dx, ddx }
}

/// Sub-steps of the IK continuation between two nodes ([`Task::follow_ik`]).
const FOLLOW_STEPS: usize = 16;

/// The IK start at node i: the Taylor series of q from node i − 1, with q''' and
/// q'''' from the parabola through the last three nodes' q''. Its error is O(h⁵),
/// mostly within the IK tolerance, so most nodes need no Newton step. Not through a
/// bracket (two nodes a millionth of a step apart, across which q″ may jump: the
/// parabola's q‴ would be the jump over the bracket's width, and the step on from
/// it radians off): there the series stops at q″.
fn predict(jp: &JointPath, s: &[f64], i: usize) -> JVec {
    let h = s[i] - s[i - 1];
    let mut q = jp.q[i - 1] + jp.dq[i - 1] * h + jp.ddq[i - 1] * (0.5 * h * h);
    let spaced = |k: usize| s[k] - s[k - 1] >= 0.25 * h;
    if i >= 3 && spaced(i - 1) && spaced(i - 2) {
        // q''(s_{i-1} + t) ≈ q''_{i-1} + B·t + C·t² through nodes i − 2 and i − 3.
        let (t1, t2) = (s[i - 2] - s[i - 1], s[i - 3] - s[i - 1]);
        let d1 = (jp.ddq[i - 2] - jp.ddq[i - 1]) * (1.0 / t1);
        let d2 = (jp.ddq[i - 3] - jp.ddq[i - 1]) * (1.0 / t2);
        let c = (d1 - d2) * (1.0 / (t1 - t2));
        let b = d1 - c * t1;
        q += b * (h * h * h / 6.0) + c * (h * h * h * h / 12.0);
    }
    q
}

fn wrench(lin: Vec3, ang: Vec3) -> Vec6 {
    let mut w = Vec6::zeros();
    w.fixed_rows_mut::<3>(0).copy_from(&lin);
    w.fixed_rows_mut::<3>(3).copy_from(&ang);
    w
}

/// What the CLI and Python say where friction is on but [`Task::has_friction`] is not.
pub const FRICTION_WITHOUT_ANY: &str = "friction is on, but no joint of this task has any (no viscous or Coulomb coefficient): the plan is the one without friction";

impl Task {
    /// Checks the description before any planning.
    pub fn validate(&self) -> Result<(), TaskError> {
        if self.arms.is_empty() {
            return Err(TaskError::NoArms);
        }
        if !(self.s_end > self.s_start) {
            return Err(TaskError::EmptyRange { start: self.s_start, end: self.s_end });
        }
        if self.s_end - self.s_start < MIN_RANGE * (1.0 + self.s_start.abs().max(self.s_end.abs())) {
            return Err(TaskError::ShortRange { start: self.s_start, end: self.s_end });
        }
        if let Some((lo, hi)) = self.path.domain() {
            // Past its ends a native path would be extrapolated (the position held, a
            // slerp still turning): no path the user drew.
            let slack = 1e-12 * (1.0 + hi.abs());
            for s in [self.s_start, self.s_end] {
                if s < lo - slack || s > hi + slack {
                    return Err(TaskError::OutsidePath { s, length: hi });
                }
            }
        }
        if !(self.object.mass >= 0.0 && self.object.mass.is_finite()) {
            return Err(TaskError::Invalid(format!("object mass {} must be finite and ≥ 0", self.object.mass)));
        }
        let i = &self.object.inertia;
        if !i.iter().all(|v| v.is_finite())
            || (i - i.transpose()).abs().max() > 1e-12
            || i.symmetric_eigenvalues().min() < -1e-12
        {
            return Err(TaskError::Invalid(
                "object inertia must be finite, symmetric and positive semi-definite".into(),
            ));
        }
        for v in [self.sd_start, self.sd_end] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(TaskError::Invalid(format!("boundary speed ṡ = {v} must be finite and ≥ 0")));
            }
            // The solvers work in ṡ²: beyond 1e154 it is not a number.
            if !(v * v).is_finite() {
                return Err(TaskError::Invalid(format!(
                    "boundary speed ṡ = {} 1/s is beyond floating-point range squared (the solvers work in ṡ²)",
                    crate::math::human(v)
                )));
            }
        }
        if !self.gravity.iter().all(|v| v.is_finite()) {
            return Err(TaskError::Invalid("gravity must be finite".into()));
        }
        let ol = &self.object_limits;
        for (what, v) in [("speed", ol.speed), ("acceleration", ol.acceleration), ("angular speed", ol.angular_speed)] {
            if v.is_some_and(|v| !(v > 0.0 && v.is_finite())) {
                return Err(TaskError::Invalid(format!("the object's {what} limit must be finite and > 0, got {v:?}")));
            }
        }
        for (k, arm) in self.arms.iter().enumerate() {
            arm.robot.validate().map_err(|source| TaskError::Model { arm: k + 1, source })?;
            let bad = |what: &str| Err(TaskError::Arm { arm: k + 1, what: what.into() });
            if !arm.seed.iter().all(|v| v.is_finite()) {
                return bad("the IK seed is not finite");
            }
            let turned = match arm.grasp {
                Grasp::Point(_) => true,
                Grasp::Rigid(_, r) => crate::math::is_rotation(&r),
            };
            if !(arm.grasp.position().iter().all(|v| v.is_finite()) && turned) {
                return bad("the grasp is not finite or its orientation is not a rotation");
            }
            if arm.grasp_force_limit.is_some_and(|f| !(f > 0.0 && f.is_finite())) {
                return bad("the grasp force limit must be finite and > 0");
            }
            let active = arm.robot.active_joints().len();
            if active < arm.grasp.dim() {
                return Err(TaskError::Arm {
                    arm: k + 1,
                    what: format!(
                        "{} moving joints cannot hold a {} grasp ({} task coordinates); \
                         a point grasp needs at least 3 moving joints, a rigid grasp 6",
                        active,
                        if arm.grasp.dim() == 3 { "point" } else { "rigid" },
                        arm.grasp.dim()
                    ),
                });
            }
            if arm.posture.is_some_and(|p| !p.iter().all(|v| v.is_finite())) {
                return bad("the posture is not finite");
            }
            arm.rule().map_err(|what| TaskError::Arm { arm: k + 1, what })?;
        }
        Ok(())
    }

    /// Constraint labels, arm-major, moving joints in chain order.
    /// Torque rows first, then three grasp-force rows for every arm with a grasp-force
    /// limit, then a speed and an acceleration row for every moving joint with a finite
    /// limit (written by `rows::JointRateRows`).
    pub fn labels(&self) -> Vec<ConstraintLabel> {
        let mut v = Vec::new();
        for (k, arm) in self.arms.iter().enumerate() {
            for j in arm.robot.active_joints() {
                v.push(ConstraintLabel {
                    arm: k + 1,
                    joint: j + 1,
                    limit: arm.robot.links[j].torque_limit,
                    kind: RowKind::Torque,
                });
            }
        }
        for (k, arm) in self.arms.iter().enumerate() {
            if let Some(limit) = arm.grasp_force_limit {
                for axis in 1..=3 {
                    v.push(ConstraintLabel { arm: k + 1, joint: axis, limit, kind: RowKind::GraspForce });
                }
            }
        }
        for (k, arm) in self.arms.iter().enumerate() {
            for (j, kind, limit) in super::rows::JointRateRows::limits(&arm.robot) {
                v.push(ConstraintLabel { arm: k + 1, joint: j + 1, limit, kind });
            }
        }
        // The object's own rows: arm 0.
        for (kind, joint, limit) in ObjectRows::limits(&self.object_limits) {
            v.push(ConstraintLabel { arm: 0, joint, limit, kind });
        }
        v
    }

    /// The task with every joint speed limit times `velocity` and every acceleration
    /// limit times `acceleration` (a global scale, like the torque scale of sampling).
    pub fn with_rate_scales(&self, velocity: f64, acceleration: f64) -> Task {
        let mut t = self.clone();
        for l in t.arms.iter_mut().flat_map(|a| a.robot.links.iter_mut()) {
            l.velocity_limit *= velocity;
            l.acceleration_limit *= acceleration;
        }
        t
    }

    /// Whether some joint of some arm has friction (viscous or Coulomb): what
    /// [`Task::friction`] turns on; without any it changes nothing
    /// ([`FRICTION_WITHOUT_ANY`] says so).
    pub fn has_friction(&self) -> bool {
        let moves = |l: &crate::robot::Link| l.viscous != 0.0 || l.coulomb_pos != 0.0 || l.coulomb_neg != 0.0;
        self.arms.iter().flat_map(|a| &a.robot.links).any(moves)
    }

    /// [`FRICTION_WITHOUT_ANY`] where friction is on and no joint has any.
    pub fn friction_note(&self) -> Option<&'static str> {
        (self.friction && !self.has_friction()).then_some(FRICTION_WITHOUT_ANY)
    }

    /// Number m of internal forces of the grasps (the null space of the grasp map): 0
    /// for one arm, 1 for two point grasps, 6 for two rigid ones.
    pub fn internal_dim(&self) -> usize {
        GraspMap::new(&self.arms.iter().map(|a| a.grasp).collect::<Vec<_>>()).internal_dim()
    }

    /// Bytes one grid node of [`Task::sample`] takes, with the solver's and the plan's
    /// per-node data (an upper estimate: measured 1.8 KB for the reference task,
    /// 3.4 KB with rigid grasps).
    pub fn bytes_per_node(&self) -> usize {
        let k = self.labels().len();
        let m = self.internal_dim();
        let na = self.arms.len();
        let floats = 1 + 7 * k + 2 * k * m + na * (4 * crate::math::MAX_JOINTS + 18 + 6 * m) + 48;
        (8 * floats + 256) * 3 / 2
    }

    /// Samples the path dynamics at `intervals + 1` equally spaced s, with every
    /// torque limit multiplied by `torque_scale`.
    pub fn sample(&self, intervals: usize, torque_scale: f64) -> Result<PathDynamics, TaskError> {
        self.sample_with(intervals, torque_scale, true)
    }

    /// [`Task::sample`], with the internal forces' rows only if `internal_forces`
    /// (without them, as a plan with min-norm sharing needs, the sampling has none:
    /// `internal_dim` 0, and so have its refinements).
    pub fn sample_with(
        &self,
        intervals: usize,
        torque_scale: f64,
        internal_forces: bool,
    ) -> Result<PathDynamics, TaskError> {
        if intervals < 2 {
            return Err(TaskError::Invalid(format!("the grid needs at least 2 intervals, got {intervals}")));
        }
        let h = (self.s_end - self.s_start) / intervals as f64;
        let s: Vec<f64> =
            (0..=intervals).map(|i| if i == intervals { self.s_end } else { self.s_start + h * i as f64 }).collect();
        self.resample_from(s, &[], torque_scale, None, internal_forces)
    }

    /// [`Task::sample`] on any grid from s_start to s_end, strictly increasing.
    pub fn sample_at(&self, s: Vec<f64>, torque_scale: f64) -> Result<PathDynamics, TaskError> {
        self.resample(s, &[], torque_scale)
    }

    /// `d` on the grid `s` that refines its own (every node of `d` kept, its breaks'
    /// brackets too): only the new nodes are sampled, the others copied from `d`
    /// (their IK, Newton–Euler and load split depend on s alone), so a refinement
    /// costs what its new nodes do.
    pub fn refine(&self, d: &PathDynamics, s: Vec<f64>, torque_scale: f64) -> Result<PathDynamics, TaskError> {
        self.resample_from(s, &d.break_brackets(), torque_scale, Some(d), d.internal_dim > 0)
    }

    /// [`Task::sample_at`] on a grid refined from an earlier sampling, whose curvature
    /// breaks and joint reversals (`known`, from [`PathDynamics::break_brackets`]) are
    /// nodes of `s`. With friction, joint reversals not bracketed yet are located and
    /// bracketed (two nodes a millionth of a step apart), and the grid sampled again.
    pub fn resample(&self, s: Vec<f64>, known: &[(f64, f64)], torque_scale: f64) -> Result<PathDynamics, TaskError> {
        self.resample_from(s, known, torque_scale, None, true)
    }

    /// [`Task::resample`], the nodes that `reuse` has copied from it; the internal
    /// forces' rows only if `internal` (`reuse` must agree).
    fn resample_from(
        &self,
        s: Vec<f64>,
        known: &[(f64, f64)],
        torque_scale: f64,
        reuse: Option<&PathDynamics>,
        internal: bool,
    ) -> Result<PathDynamics, TaskError> {
        let d = self.resample_once(s, known, torque_scale, reuse, internal)?;
        if !self.friction {
            return Ok(d);
        }
        let found = super::reversal::unbracketed(self, &d);
        if found.is_empty() {
            return Ok(d);
        }
        let mut brackets = d.break_brackets();
        brackets.extend_from_slice(&found);
        self.resample_once(super::reversal::with_brackets(&d.s, &found), &brackets, torque_scale, Some(&d), internal)
    }

    fn resample_once(
        &self,
        s: Vec<f64>,
        known: &[(f64, f64)],
        torque_scale: f64,
        reuse: Option<&PathDynamics>,
        internal: bool,
    ) -> Result<PathDynamics, TaskError> {
        self.validate()?;
        let ok = s.len() >= 3
            && s[0] == self.s_start
            && *s.last().unwrap() == self.s_end
            && s.windows(2).all(|w| w[1] > w[0]);
        if !ok {
            return Err(TaskError::Invalid(
                "the grid must run strictly increasing from s_start to s_end with at least 2 intervals".into(),
            ));
        }
        if !(torque_scale > 0.0 && torque_scale.is_finite()) {
            return Err(TaskError::Invalid(format!("torque scale must be finite and > 0, got {torque_scale}")));
        }
        let mut labels = self.labels();
        for l in labels.iter_mut().filter(|l| l.kind == RowKind::Torque) {
            l.limit *= torque_scale;
        }
        let hi: Vec<f64> = labels.iter().map(|l| l.limit).collect();
        let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
        let k = labels.len();
        let knots: Vec<f64> = self.path.knots().into_iter().filter(|&x| x > self.s_start && x < self.s_end).collect();
        let (s, path, points, breaks) = self.checked_path(with_knots(s, &knots), known, reuse)?;
        // The node of `reuse` at this grid's s, if any (both grids increase).
        let mut from = 0;
        let mut reused = |si: f64| {
            let d = reuse?;
            from += d.s[from..].partition_point(|&x| x < si);
            (d.s.get(from) == Some(&si)).then_some((d, from))
        };
        let mut cons = Constraints::new(s.clone(), lo, hi);
        cons.breaks = breaks;
        // A knot that is a node (not one a fold or break took) bounds the stencils.
        cons.kinks = knots
            .iter()
            .filter_map(|x| s.binary_search_by(|v| v.total_cmp(x)).ok())
            .filter(|&i| i > 0 && i + 1 < s.len() && !cons.is_break(i - 1) && !cons.is_break(i))
            .collect();
        let na = self.arms.len();
        let nodes = s.len();
        let mut joints: Vec<JointPath> = (0..na)
            .map(|_| JointPath {
                still: Vec::new(),
                slope_sign: Vec::new(),
                q: Vec::with_capacity(nodes),
                dq: Vec::with_capacity(nodes),
                ddq: Vec::with_capacity(nodes),
                conditioning: Vec::with_capacity(nodes),
            })
            .collect();
        let mut grasp_wrench: Vec<Vec<[Vec6; 3]>> = (0..na).map(|_| Vec::with_capacity(nodes)).collect();
        let gmap = GraspMap::new(&self.arms.iter().map(|a| a.grasp).collect::<Vec<_>>());
        let m_int = if internal { gmap.internal_dim() } else { 0 };
        debug_assert!(reuse.is_none_or(|d| d.internal_dim == m_int), "a reused sampling with other internal forces");
        let mut internal_rows = vec![0.0; s.len() * k * m_int];
        let mut internal_wrench = Vec::with_capacity(s.len() * na * m_int);
        let mut iw = vec![vec![Vec6::zeros(); na]; m_int];
        let chains: Vec<Chain> = self.arms.iter().map(Arm::chain).collect();
        let mut ik_data = IkData::default();
        let mut geo = BodyGeometry::default();
        let mut w1 = vec![Vec6::zeros(); na];
        let mut w2 = vec![Vec6::zeros(); na];
        let mut w3 = vec![Vec6::zeros(); na];
        for (i, &si) in s.iter().enumerate() {
            if let Some((d, j)) = reused(si) {
                let (node, rows) = (cons.range(i, 0..k), d.constraints.range(j, 0..k));
                cons.a[node.clone()].copy_from_slice(&d.constraints.a[rows.clone()]);
                cons.b[node.clone()].copy_from_slice(&d.constraints.b[rows.clone()]);
                cons.c[node.clone()].copy_from_slice(&d.c_rigid[rows.clone()]);
                cons.d[node].copy_from_slice(&d.constraints.d[rows]);
                internal_rows[i * k * m_int..(i + 1) * k * m_int]
                    .copy_from_slice(&d.internal_rows[j * k * m_int..(j + 1) * k * m_int]);
                internal_wrench.extend_from_slice(&d.internal_wrench[j * na * m_int..(j + 1) * na * m_int]);
                for (a, jp) in joints.iter_mut().enumerate() {
                    let from = &d.joints[a];
                    jp.q.push(from.q[j]);
                    jp.dq.push(from.dq[j]);
                    jp.ddq.push(from.ddq[j]);
                    jp.conditioning.push(from.conditioning[j]);
                    grasp_wrench[a].push(d.grasp_wrench[a][j]);
                }
                continue;
            }
            let p = points[i];
            if !crate::math::is_rotation(&p.rot) {
                return Err(TaskError::PathFailed {
                    s: si,
                    msg: "the orientation is not a rotation matrix (RᵀR ≠ I or det R < 0)".into(),
                });
            }
            let [f1, f2, f3] = self.object_wrench_terms(&p);
            let misses = gmap.distribute_each(&p.rot, [&f1, &f2, &f3], [&mut w1, &mut w2, &mut w3]);
            for (f, miss) in [&f1, &f2, &f3].into_iter().zip(misses) {
                if miss.norm() > 1e-9 * (1.0 + f.norm()) {
                    return Err(TaskError::Ungraspable { s: si, residual: miss.norm() });
                }
            }
            for (j, w) in iw.iter_mut().enumerate() {
                gmap.internal(&p.rot, j, w);
            }
            for a in 0..na {
                internal_wrench.extend(iw.iter().map(|w| w[a]));
            }
            // Arm a's wrench per unit internal force at this node.
            let unit_internal = |a: usize| (i * na + a) * m_int..(i * na + a + 1) * m_int;
            let mut rows = NodeRows { cons: &mut cons, internal: &mut internal_rows, m: m_int, i };
            let mut row = 0;
            for (a, arm) in self.arms.iter().enumerate() {
                let robot = &arm.robot;
                let tg = arm_target(&arm.grasp, &p);
                let jp = &mut joints[a];
                let chain = &chains[a];
                let q = self.arm_ik(a, chain, jp, &s, i, &tg.target, &mut ik_data)?;
                let (fr, jac, ts) = (&ik_data.frames, &ik_data.jacobian, &ik_data.solve);
                let dq = ts.solve(&tg.dx);
                let (bl, ba) = chain.velocity_product(fr, &dq);
                let ddq = ts.solve(&(tg.ddx - wrench(bl, ba)));
                chain.geometry(fr, &mut geo);
                let rigid = chain.rnea_path(fr, &geo, &dq, &ddq, &self.gravity);
                let terms = ArmTerms {
                    robot,
                    joints: &chain.joints,
                    jacobian: jac,
                    rigid: &rigid,
                    dq: &dq,
                    share: [&w1[a], &w2[a], &w3[a]],
                    internal: &internal_wrench[unit_internal(a)],
                };
                if self.friction {
                    FrictionRows::viscous(&terms, &mut rows, row);
                }
                row = TorqueRows::write(&terms, &mut rows, row);
                jp.q.push(q);
                jp.dq.push(dq);
                jp.ddq.push(ddq);
                jp.conditioning.push(ts.ratio);
                grasp_wrench[a].push([w1[a], w2[a], w3[a]]);
            }
            for (a, arm) in self.arms.iter().enumerate() {
                if arm.grasp_force_limit.is_some() {
                    let share = [&w1[a], &w2[a], &w3[a]];
                    row = GraspForceRows::write(share, &internal_wrench[unit_internal(a)], &p.rot, &mut rows, row);
                }
            }
            for (arm, jp) in self.arms.iter().zip(&joints) {
                row = JointRateRows::write(&arm.robot, &jp.dq[i], &jp.ddq[i], &mut rows, row);
            }
            if self.object_limits.any() {
                ObjectRows::write(&self.object_limits, &points, i, &mut rows, row);
            }
        }
        // A joint that does not move (q′ ≡ 0 but for rounding, as the base joint on a
        // vertical path) must not look as if it reversed at every node.
        for jp in &mut joints {
            let fastest = jp.dq.iter().map(|v| v.amax()).fold(0.0, f64::max);
            jp.still =
                (0..crate::math::MAX_JOINTS).map(|j| jp.dq.iter().all(|v| v[j].abs() <= STILL * fastest)).collect();
            for v in &mut jp.dq {
                for (x, &still) in v.iter_mut().zip(&jp.still) {
                    if still {
                        *x = 0.0;
                    }
                }
            }
            // Only Coulomb friction asks for the sign between nodes.
            if !self.friction {
                continue;
            }
            jp.slope_sign = s
                .windows(2)
                .enumerate()
                .map(|(i, w)| {
                    let (q, dq, ddq) = (&jp.q, &jp.dq, &jp.ddq);
                    std::array::from_fn(|j| {
                        let h = w[1] - w[0];
                        crate::topp::hermite5_slope_sign(
                            h,
                            q[i][j],
                            dq[i][j],
                            ddq[i][j],
                            q[i + 1][j],
                            dq[i + 1][j],
                            ddq[i + 1][j],
                        )
                    })
                })
                .collect();
        }
        // A still joint's speed and acceleration rows are rounding too (an acceleration
        // row's a = q′ of 1e-17 bounded s̈ by 1e17): they bound nothing.
        for (row, l) in labels.iter().enumerate() {
            if matches!(l.kind, RowKind::Velocity | RowKind::Acceleration) && joints[l.arm - 1].still[l.joint - 1] {
                for i in 0..s.len() {
                    let at = cons.index(i, row);
                    (cons.a[at], cons.b[at]) = (0.0, 0.0);
                }
            }
        }
        let c_rigid = cons.c.clone();
        let mut coulomb = vec![(0.0, 0.0); k];
        if self.friction {
            FrictionRows::fold_coulomb(self, &joints, &mut cons, &mut coulomb);
        }
        let mut row_joint: Vec<usize> = self.arms.iter().flat_map(|arm| arm.robot.active_joints()).collect();
        row_joint.resize(k, 0);
        Ok(PathDynamics {
            s,
            joints,
            labels,
            constraints: cons,
            c_rigid,
            coulomb,
            row_joint,
            path,
            grasp_wrench,
            internal_dim: m_int,
            internal_rows,
            internal_wrench,
            friction: self.friction,
        })
    }

    /// Object wrench coefficients (eq. 12, corrected; inertia in world axes): the
    /// wrench the arms must apply is f1·s̈ + f2·ṡ² + f3 (cf. [`Task::object_wrench`],
    /// which evaluates it directly for the audit).
    fn object_wrench_terms(&self, p: &PathPoint) -> [Vec6; 3] {
        let m = self.object.mass;
        let d_w = p.rot * self.object.inertia * p.rot.transpose();
        [
            wrench(p.dpos * m, d_w * p.omega),
            wrench(p.ddpos * m, d_w * p.domega + p.omega.cross(&(d_w * p.omega))),
            wrench(-self.gravity * m, Vec3::zeros()),
        ]
    }

    /// Arm `a`'s configuration at node i reaching `target`: the one nearest its seed
    /// at the first node ([`ik::solve_near`]), else from the joint path's prediction; if that lands on another IK
    /// branch or fails (a coarse step), by continuation from the previous node.
    /// Leaves `ik_data` factored at the solution.
    #[allow(
        clippy::too_many_arguments,
        reason = "the arm, its chain and path so far, the grid position and the buffers"
    )]
    fn arm_ik(
        &self,
        a: usize,
        chain: &Chain,
        jp: &JointPath,
        s: &[f64],
        i: usize,
        target: &Target,
        ik_data: &mut IkData,
    ) -> Result<JVec, TaskError> {
        let si = s[i];
        let ik_err = |source| TaskError::Ik { arm: a + 1, s: si, source };
        if i == 0 {
            return ik::solve_near(chain, target, &self.arms[a].seed, &IkOptions::default(), ik_data).map_err(ik_err);
        }
        let start = predict(jp, s, i);
        match ik::solve_in(chain, target, &start, &IkOptions::default(), ik_data) {
            Ok(q) => {
                let jump = (q - start).amax();
                let step = (q - jp.q[i - 1]).amax();
                if jump > 0.05 + 0.5 * step {
                    // The prediction landed on another IK branch: follow the arm instead.
                    self.follow_ik(a, chain, jp, s[i - 1], si, target, ik_data).ok_or(TaskError::Jump {
                        arm: a + 1,
                        s: si,
                        jump,
                    })
                } else {
                    Ok(q)
                }
            }
            // A coarse grid step may be too long for the prediction: walk there. Where
            // that fails too but another branch holds the grasp, say so.
            Err(e) => self.follow_ik(a, chain, jp, s[i - 1], si, target, ik_data).ok_or_else(|| {
                let elsewhere = matches!(e, IkError::NoConvergence { .. })
                    && ik::solve_near(chain, target, &self.arms[a].seed, &IkOptions::default(), ik_data).is_ok();
                if elsewhere { TaskError::BranchEnds { arm: a + 1, s: si, from: s[i - 1] } } else { ik_err(e) }
            }),
        }
    }

    /// Inverse kinematics at `s1` by continuation from the arm's last node at `s0`:
    /// [`FOLLOW_STEPS`] sub-steps along the path, each started from the one before
    /// (with its first-order prediction), so the arm stays on the branch it is on.
    /// Leaves `data` factored at the target; None if a sub-step fails.
    #[allow(clippy::too_many_arguments)]
    fn follow_ik(
        &self,
        a: usize,
        chain: &Chain,
        jp: &JointPath,
        s0: f64,
        s1: f64,
        target: &Target,
        data: &mut IkData,
    ) -> Option<JVec> {
        let arm = &self.arms[a];
        let (mut q, mut dq) = (*jp.q.last()?, *jp.dq.last()?);
        let mut prev = s0;
        for k in 1..=FOLLOW_STEPS {
            let sk = if k == FOLLOW_STEPS { s1 } else { s0 + (s1 - s0) * k as f64 / FOLLOW_STEPS as f64 };
            // The sub-step's target, and its tangent for the next prediction.
            let (tk, dx) = if k == FOLLOW_STEPS {
                (*target, None)
            } else {
                let at = arm_target(&arm.grasp, &self.path.eval(sk).ok()?);
                (at.target, Some(at.dx))
            };
            let guess = q + dq * (sk - prev);
            let next = ik::solve_in(chain, &tk, &guess, &IkOptions::default(), data).ok()?;
            if (next - guess).amax() > 0.05 + 0.5 * (next - q).amax() {
                return None;
            }
            if let Some(dx) = dx {
                dq = data.solve.solve(&dx);
            }
            (q, prev) = (next, sk);
        }
        Some(q)
    }

    /// The path at the grid nodes `s`: `reuse`'s where it has the node, the others
    /// evaluated (in one batch).
    fn eval_path(&self, s: &[f64], reuse: Option<&PathDynamics>) -> Result<Vec<PathPoint>, TaskError> {
        let failed = |(s, msg)| TaskError::PathFailed { s, msg };
        let Some(d) = reuse else { return self.path.eval_many(s).map_err(failed) };
        let old: Vec<Option<usize>> = s.iter().map(|x| d.s.binary_search_by(|v| v.total_cmp(x)).ok()).collect();
        let new: Vec<f64> = s.iter().zip(&old).filter(|(_, o)| o.is_none()).map(|(&x, _)| x).collect();
        let mut fresh = self.path.eval_many(&new).map_err(failed)?.into_iter();
        Ok(old.iter().map(|o| o.map_or_else(|| fresh.next().unwrap(), |j| d.path[j])).collect())
    }

    /// The path at the grid nodes `s`, checked ([`super::path_check`]). Curvature
    /// breaks it locates become nodes; returns the grid, the path there, and the
    /// intervals that bracket a break (these and the `known` ones).
    fn checked_path(
        &self,
        mut s: Vec<f64>,
        known: &[(f64, f64)],
        reuse: Option<&PathDynamics>,
    ) -> Result<CheckedPath, TaskError> {
        let mut brackets = known.to_vec();
        let (mut first, mut folds_found) = (true, false);
        loop {
            let mut points = self.eval_path(&s, reuse)?;
            if let Some(i) = points.iter().position(|p| !super::path_check::finite(p)) {
                return Err(TaskError::BadPath { s: s[i] });
            }
            // An interval `reuse` has whole was checked there, and a bracket when it was
            // made (it holds a break: its residuals are the break's).
            let checked = |i: usize| {
                brackets.contains(&(s[i], s[i + 1]))
                    || reuse.is_some_and(|d| {
                        let j = d.s.partition_point(|&x| x < s[i]);
                        d.s.get(j) == Some(&s[i]) && d.s.get(j + 1) == Some(&s[i + 1])
                    })
            };
            let found = super::path_check::check(&*self.path, &s, &points, checked)?;
            if found.is_empty() {
                // A parameter at rest where the path goes straight on, before the folds
                // (a node at rest would be taken for one); on the task's first grid
                // only: a refinement's adds no such point.
                if !folds_found
                    && reuse.is_none()
                    && let Some(s) = super::fold::at_rest(&*self.path, &s, &points)
                {
                    return Err(TaskError::ParameterAtRest { s });
                }
                // Folds become brackets (once: then they are), each side at rest with
                // its own friction, where the path is split (super::fold).
                let mut folds =
                    if folds_found { Vec::new() } else { super::fold::locate(&*self.path, &s, &points, &brackets) };
                if !folds_found {
                    // A fold on a node is bracketed too: the node goes.
                    let on_nodes = super::fold::inner_nodes(&s, &points, &brackets);
                    folds.extend(on_nodes.iter().map(|&i| s[i]));
                    s = s.iter().enumerate().filter(|(i, _)| !on_nodes.contains(i)).map(|(_, &x)| x).collect();
                }
                if !folds.is_empty() {
                    super::fold::clear_near(&mut s, &folds, &brackets);
                    let sides: Vec<(f64, f64)> = folds.iter().map(|&r| super::fold::bracket(&s, r)).collect();
                    s.extend(sides.iter().flat_map(|&(l, r)| [l, r]));
                    s.sort_by(f64::total_cmp);
                    s.extend(super::fold::sides(&s, &sides));
                    brackets.extend(sides);
                    s.sort_by(f64::total_cmp);
                    s.dedup();
                    folds_found = true;
                    continue;
                }
                if super::fold::still(&points) {
                    return Err(TaskError::StillPath { start: s[0], end: s[s.len() - 1] });
                }
                let mut breaks: Vec<usize> = brackets
                    .iter()
                    .filter_map(|&(l, r)| {
                        let i = s.partition_point(|&x| x < l);
                        (i + 1 < s.len() && s[i] == l && s[i + 1] == r).then_some(i)
                    })
                    .collect();
                breaks.sort_unstable();
                breaks.dedup();
                let path = points.clone();
                super::fold::snap(&mut points, &breaks);
                return Ok((s, path, points, breaks));
            }
            if !first {
                // The brackets are nodes now; a second find means the check cannot settle.
                return Err(TaskError::PathUnresolved { s: found[0].0 });
            }
            s.extend(found.iter().flat_map(|&(l, r)| [l, r]));
            s.sort_by(f64::total_cmp);
            s.dedup();
            brackets.extend(found);
            first = false;
        }
    }

    /// The wrench the grasps must apply to the object at path point `p` moving at
    /// (ṡ, s̈), from the path alone (Newton–Euler of the object, inertia in world axes;
    /// world frame, force then moment about the object's origin):
    /// m(a − g), D·ω̇ + ω × D·ω.
    pub fn object_wrench(&self, p: &PathPoint, sd: f64, sdd: f64) -> Vec6 {
        let d_w = p.rot * self.object.inertia * p.rot.transpose();
        let acc = p.dpos * sdd + p.ddpos * sd * sd;
        let (w, wd) = (p.omega * sd, p.omega * sdd + p.domega * sd * sd);
        wrench((acc - self.gravity) * self.object.mass, d_w * wd + w.cross(&(d_w * w)))
    }

    /// Re-evaluates every arm's motion and torque at (s, ṡ, s̈) from first principles:
    /// inverse kinematics (started from `guess`), joint rates through the Jacobian,
    /// one full Newton–Euler pass with the actual velocities, friction with the actual
    /// signs, and the object's actual wrench split by W⁺. It shares no coefficient
    /// with [`Task::sample`], so it checks the a·s̈ + b·ṡ² + c decomposition.
    /// `internal` adds internal forces λ (the null space of W; empty for none).
    pub fn evaluate(
        &self,
        s: f64,
        sd: f64,
        sdd: f64,
        guess: &[JVec],
        internal: &[f64],
    ) -> Result<Vec<ArmState>, TaskError> {
        self.evaluator()?.evaluate(s, sd, sdd, guess, internal)
    }

    /// What [`Task::evaluate`] needs that does not change along the path (the grasp
    /// map, each arm's redundancy rule), made once for many instants (the audit's).
    pub fn evaluator(&self) -> Result<Evaluator<'_>, TaskError> {
        let gmap = GraspMap::new(&self.arms.iter().map(|a| a.grasp).collect::<Vec<_>>());
        let rules: Vec<Extra> = (self.arms.iter().enumerate())
            .map(|(a, arm)| arm.rule().map_err(|what| TaskError::Arm { arm: a + 1, what }))
            .collect::<Result<_, _>>()?;
        let chains = self.arms.iter().zip(&rules).map(|(arm, rule)| Chain::new(&arm.robot).with_extra(*rule)).collect();
        Ok(Evaluator { task: self, gmap, rules, chains })
    }
}

/// [`Task::evaluate`] with its constant parts made once ([`Task::evaluator`]).
pub struct Evaluator<'a> {
    task: &'a Task,
    gmap: GraspMap,
    /// Each arm's redundancy rule, and its chain that keeps it.
    rules: Vec<Extra>,
    chains: Vec<Chain>,
}

impl Evaluator<'_> {
    /// [`Task::evaluate`].
    pub fn evaluate(
        &self,
        s: f64,
        sd: f64,
        sdd: f64,
        guess: &[JVec],
        internal: &[f64],
    ) -> Result<Vec<ArmState>, TaskError> {
        let (this, gmap) = (self.task, &self.gmap);
        let p = this.path.eval(s).map_err(|msg| TaskError::PathFailed { s, msg })?;
        let r = p.rot;
        let acc_o = p.dpos * sdd + p.ddpos * sd * sd;
        let w = p.omega * sd;
        let wd = p.omega * sdd + p.domega * sd * sd;
        let f_o = this.object_wrench(&p, sd, sdd);
        let mut shares = vec![Vec6::zeros(); this.arms.len()];
        gmap.distribute(&r, &f_o, &mut shares);
        let mut unit = vec![Vec6::zeros(); this.arms.len()];
        for (j, &lam) in internal.iter().enumerate() {
            gmap.internal(&r, j, &mut unit);
            for (sh, u) in shares.iter_mut().zip(&unit) {
                *sh += u * lam;
            }
        }
        let mut out = Vec::with_capacity(this.arms.len());
        for (a, arm) in this.arms.iter().enumerate() {
            let robot = &arm.robot;
            let rel = r * arm.grasp.position();
            let pos = p.pos + rel;
            let vel = p.dpos * sd + w.cross(&rel);
            let acc = acc_o + wd.cross(&rel) + w.cross(&w.cross(&rel));
            let (target, xd, xdd) = match arm.grasp {
                Grasp::Point(_) => (Target::Point(pos), wrench(vel, Vec3::zeros()), wrench(acc, Vec3::zeros())),
                Grasp::Rigid(_, r_oi) => (Target::Pose(pos, r * r_oi), wrench(vel, w), wrench(acc, wd)),
            };
            let err = |source| TaskError::Ik { arm: a + 1, s, source };
            let rule = self.rules[a];
            let q = ik::solve_in(&self.chains[a], &target, &guess[a], &IkOptions::default(), &mut IkData::default())
                .map_err(err)?;
            let fr = forward(robot, &q);
            let jac = jacobian(robot, &fr);
            let ts = TaskSolve::new_with(&robot.active_joints(), &jac, target.dim(), &rule).map_err(err)?;
            let qd = ts.solve(&xd);
            let (bl, ba) = velocity_product(&fr, &qd);
            let qdd = ts.solve(&(xdd - wrench(bl, ba)));
            let geo = mass_geometry(robot, &fr);
            let mut tau = rnea(robot, &fr, &geo, &qd, &qdd, &this.gravity);
            if this.friction && sd > 0.0 {
                // Friction of the moving joints only (the model's); at rest (ṡ = 0) it
                // is static, anywhere within the Coulomb values: the caller's to bound.
                // A joint whose rate is rounding next to the arm's fastest does not move
                // ([`JointPath::still`]): static friction, none needed. (Pointwise, so
                // only rounding: 10⁻¹⁴, not to catch a moving joint at its reversal.)
                let still = 1e-14 * qd.amax();
                let moving = qd.map(|v| if v.abs() <= still { 0.0 } else { v });
                tau += friction(robot, &moving);
            }
            for j in robot.active_joints() {
                tau[j] += jac.column(j).dot(&shares[a]);
            }
            out.push(ArmState { q, qd, qdd, tau });
        }
        Ok(out)
    }
}

/// The grid with a node at each of `knots`: the nearest node moved there where it
/// is within a thousandth of a step (no sliver of an interval), else one added.
fn with_knots(mut s: Vec<f64>, knots: &[f64]) -> Vec<f64> {
    for &x in knots {
        let at = s.partition_point(|&v| v < x);
        if s.get(at) == Some(&x) || at == 0 || at == s.len() {
            continue;
        }
        let (l, r) = (at - 1, at);
        let gap = 1e-3 * (s[r] - s[l]);
        if x - s[l] < gap && l > 0 {
            s[l] = x;
        } else if s[r] - x < gap && r + 1 < s.len() {
            s[r] = x;
        } else {
            s.insert(at, x);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_knot_moves_a_node_next_to_it_and_is_added_elsewhere() {
        let s: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
        // 0.3 + 1e-6 moves node 3; 0.45 is added; an end or a node itself changes nothing.
        let out = super::with_knots(s.clone(), &[0.0, 0.3 + 1e-6, 0.45, 0.6, 1.0]);
        assert_eq!(out.len(), 12);
        assert_eq!(out[3], 0.3 + 1e-6);
        assert_eq!(out[5], 0.45);
        assert!(out.windows(2).all(|w| w[1] > w[0]));
        assert_eq!((out[0], out[11]), (0.0, 1.0));
    }
}
