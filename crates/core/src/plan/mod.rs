//! A solved task: the time-optimal trajectory, sampled at any t with every arm's
//! q, q̇, q̈, τ and the object's position.

mod audit;
mod export;
pub mod layout;
mod refine;

pub use audit::{AuditHint, TOLERANCE as AUDIT_TOLERANCE};
pub use export::AUDITED_ROWS;
pub use layout::{Column, Layout};

use crate::math::{JVec, Vec6};
use crate::task::{ConstraintLabel, GridPoint, PathDynamics, RowKind, Task, TaskError};
use crate::topp::projection::Projected;
use crate::topp::{self, Profile, Solver, SwitchPoint, ToppError, Trajectory};

/// How the object's wrench is split between the arms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadSharing {
    /// The minimum-norm split F = W⁺·F_o (the paper's): no internal force.
    #[default]
    MinNorm,
    /// W⁺·F_o plus internal forces chosen per stage by the reachability solver to
    /// make the motion as fast as the torque (and grasp-force) limits allow.
    Optimal,
}

option_names!(LoadSharing, "load sharing", { MinNorm => "min-norm", Optimal => "optimal" });

/// Planning settings.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// Number of grid intervals N in s. Default 1000 (T within 1e-4 of its limit).
    pub grid: usize,
    /// Scales every torque limit (1 = as the robot states). Default 1.
    pub torque_scale: f64,
    /// Scales every joint speed limit. Default 1.
    pub velocity_scale: f64,
    /// Scales every joint acceleration limit. Default 1.
    pub acceleration_scale: f64,
    /// Phase plane (default) or reachability analysis.
    pub algorithm: Solver,
    /// How the arms share the object's wrench: min-norm (W⁺, default) or optimal.
    pub load_sharing: LoadSharing,
    /// Settings of the phase-plane solver.
    pub solver: topp::Options,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            grid: 1000,
            torque_scale: 1.0,
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            algorithm: Solver::PhasePlane,
            load_sharing: LoadSharing::MinNorm,
            solver: topp::Options::default(),
        }
    }
}

/// Why no plan is reported.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The task cannot be sampled (its path, an arm's IK, a grasp).
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The time-optimal solver failed: the message in the task's words, and the cause.
    #[error("{0}")]
    Topp(String, #[source] ToppError),
    /// A planning option is out of range.
    #[error("invalid option: {0}")]
    Option(#[from] OptionError),
    /// An arm at or too near a singular configuration: its joint path cannot be resolved.
    #[error("arm {arm} near s = {s:.6}: the joint path's derivatives grow faster than any grid can follow (|dq/ds| reaches {} rad per unit s, Jacobian conditioning {}): the arm is at or too near a singular configuration there; keep the path away from it", crate::math::human(*dq), crate::math::human(*conditioning))]
    Singular {
        /// Arm number (1-based).
        arm: usize,
        /// Where.
        s: f64,
        /// Largest |dq/ds| there \[rad].
        dq: f64,
        /// Jacobian conditioning (smallest over largest singular value).
        conditioning: f64,
    },
    /// The plan failed its final audit ([`Plan::audit`]).
    #[error("the plan fails its final audit at t = {} s (s = {s:.6}): {what}; no plan is reported ({hint})", crate::math::human(*t))]
    Audit {
        /// When \[s].
        t: f64,
        /// Where.
        s: f64,
        /// What fails.
        what: String,
        /// The likely cause (and whether a finer grid can mend it).
        hint: AuditHint,
    },
    /// The plan breaks a limit between grid points and no solver can stand in.
    #[error(
        "the plan breaks a limit: {what} reaches {ratio:.6} of its limit at s = {s:.6} (between grid points), and the reachability solver cannot stand in (viscous friction); try a finer grid"
    )]
    Unverified {
        /// The limit (arm, joint or grasp axis).
        what: String,
        /// Where.
        s: f64,
        /// |value| over the limit.
        ratio: f64,
    },
}

/// A planning option out of range. The library says what is wrong; the CLI and the
/// FMU name their own flag or variable for it ([`OptionError::option`]).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum OptionError {
    /// [`PlanOptions::torque_scale`] is not a finite positive number.
    #[error("torque scale must be > 0, got {}", crate::math::human(*.0))]
    TorqueScale(f64),
    /// [`PlanOptions::velocity_scale`] is not a finite positive number.
    #[error("velocity scale must be > 0, got {}", crate::math::human(*.0))]
    VelocityScale(f64),
    /// [`PlanOptions::acceleration_scale`] is not a finite positive number.
    #[error("acceleration scale must be > 0, got {}", crate::math::human(*.0))]
    AccelerationScale(f64),
    /// More grid intervals than [`MAX_GRID`] or than fit [`MEMORY_BUDGET`].
    #[error(
        "a grid of {grid} intervals is more than this task can plan within its memory budget of {} GiB (about {} KB per node): at most {most}",
        MEMORY_BUDGET >> 30,
        bytes_per_node.div_ceil(1024)
    )]
    Grid {
        /// The intervals asked for.
        grid: usize,
        /// The most this task can have.
        most: usize,
        /// Memory per grid node \[bytes].
        bytes_per_node: usize,
    },
    /// A sample interval that is not a finite positive number.
    #[error("the sample interval must be > 0 and finite, got {}", crate::math::human(*.0))]
    SampleInterval(f64),
    /// A sample interval that gives more than [`MAX_SAMPLES`] samples.
    #[error(
        "a sample interval of {} s gives {} samples of this {} s plan, more than {MAX_SAMPLES}: at least {} s",
        crate::math::human(*dt),
        crate::math::human(*count),
        crate::math::human(*duration),
        crate::math::human(*least)
    )]
    TooManySamples {
        /// The interval asked for \[s].
        dt: f64,
        /// The samples it would give.
        count: f64,
        /// The plan's T \[s].
        duration: f64,
        /// The smallest interval accepted \[s].
        least: f64,
    },
}

/// Which option an [`OptionError`] concerns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanOption {
    /// [`PlanOptions::grid`].
    Grid,
    /// [`PlanOptions::torque_scale`].
    TorqueScale,
    /// [`PlanOptions::velocity_scale`].
    VelocityScale,
    /// [`PlanOptions::acceleration_scale`].
    AccelerationScale,
    /// [`PlanOptions::algorithm`].
    Solver,
    /// The sample interval of [`Plan::sample_times`].
    SampleInterval,
}

impl OptionError {
    /// The option to change.
    pub fn option(&self) -> PlanOption {
        match self {
            OptionError::TorqueScale(_) => PlanOption::TorqueScale,
            OptionError::VelocityScale(_) => PlanOption::VelocityScale,
            OptionError::AccelerationScale(_) => PlanOption::AccelerationScale,
            OptionError::Grid { .. } => PlanOption::Grid,
            OptionError::SampleInterval(_) | OptionError::TooManySamples { .. } => PlanOption::SampleInterval,
        }
    }
}

/// Largest grid accepted \[intervals].
pub const MAX_GRID: usize = 2_000_000;

/// Memory a plan may take: its grid (refinement included) is sized to fit \[bytes].
pub const MEMORY_BUDGET: usize = 4 << 30;

/// Most instants a plan is sampled at for one output file.
pub const MAX_SAMPLES: usize = 1_000_000;

/// How far the plan's own torques between its knots may exceed a limit before the
/// grid is refined there, and at last the plan refused (the phase plane meets the
/// limits at its knots exactly): half the final audit's tolerance
/// ([`audit::TOLERANCE`]), so that a plan the check passes is not one the audit fails.
pub const VERIFY_TOLERANCE: f64 = 1e-4;

/// Rounds in which a phase-plane plan that breaks a limit between its knots (or fails
/// the audit at some s) has the grid halved there and is planned again, before the
/// stand-in (or an error); as many again for a search that finds no switching point.
/// Beside a fold where speed limits bind (their MVC rises as 1/(s − s_fold)²) the
/// break moves one interval on per round: 14 rounds at N = 1 000 for a lift straight
/// up and down by two UR5e with 10⁴ times their torque and acceleration limits.
const CHECK_ROUNDS: usize = 16;

/// How much longer than a refused phase-plane plan the stand-in's may take before its
/// note says so (the first-order solver is 1e-4 to 1e-3 longer at N = 1000).
const STAND_IN_GAP: f64 = 0.01;

/// Where a phase-plane plan's own torques break a limit between its knots.
struct Violation {
    /// The worst row…
    row: usize,
    /// …where…
    s: f64,
    /// …and by how much (|value| over the limit).
    ratio: f64,
    /// Every grid interval with an excess, increasing.
    intervals: Vec<usize>,
}

/// Timing-law segments (knots, for the saturations) in a chunk of the check between
/// knots, spread over threads, each chunk with its own warm starts: with several
/// internal forces (each sample solves their QP)...
const CHECK_PART: usize = 512;

/// ...and without (a segment's three samples take about 1 µs, a thread tens of µs).
const CHECK_PART_NO_QP: usize = 4096;

/// Relative closeness to a torque limit that counts as "at the limit".
pub const ACTIVE_TOLERANCE: f64 = 1e-6;

/// Whether `value` is at row `label`'s limit (within [`ACTIVE_TOLERANCE`]).
fn at_limit(label: &ConstraintLabel, value: f64) -> bool {
    value.abs() >= label.limit * (1.0 - ACTIVE_TOLERANCE)
}

/// One arm at one instant; vectors over the arm's moving joints.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ArmSample {
    /// Joint positions \[rad].
    pub q: Vec<f64>,
    /// Joint velocities \[rad/s].
    pub qd: Vec<f64>,
    /// Joint accelerations \[rad/s²].
    pub qdd: Vec<f64>,
    /// Feed-forward joint torques \[N m].
    pub tau: Vec<f64>,
    /// Wrench the arm applies to the object at its grasp (force \[N], moment [N m]).
    pub wrench: [f64; 6],
}

/// The plan at one instant.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PlanSample {
    /// Time \[s].
    pub t: f64,
    /// Path parameter.
    pub s: f64,
    /// ṡ \[1/s].
    pub sd: f64,
    /// s̈ \[1/s²].
    pub sdd: f64,
    /// Every arm, in the task's order.
    pub arms: Vec<ArmSample>,
    /// The object's centre of mass, world frame \[m].
    pub object: [f64; 3],
    /// Constraint rows (see [`Plan::labels`]) at their torque limit.
    pub active: Vec<usize>,
}

/// A stretch of s where one limit binds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Saturation {
    /// Arm number (1-based; 0 for a limit of the object's motion).
    pub arm: usize,
    /// Joint number (grasp-force axis 1–3 when `kind` is a grasp force; 1 for the
    /// object's speeds, 0 for its acceleration).
    pub joint: usize,
    /// A joint torque or a grasp force.
    pub kind: RowKind,
    /// Where the stretch starts.
    pub s_from: f64,
    /// Where it ends.
    pub s_to: f64,
}

impl std::fmt::Display for Saturation {
    /// The limit's name, as the CLI's summary and a sweep's table give it
    /// (`arm 2 joint 3 speed`, `object speed`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.arm != 0 {
            write!(f, "arm {} ", self.arm)?;
        }
        match self.kind {
            RowKind::Torque => write!(f, "joint {}", self.joint),
            RowKind::GraspForce => write!(
                f,
                "grasp force {}",
                self.joint.checked_sub(1).and_then(|i| ["x", "y", "z"].get(i)).unwrap_or(&"?")
            ),
            RowKind::Velocity => write!(f, "joint {} speed", self.joint),
            RowKind::Acceleration => write!(f, "joint {} acceleration", self.joint),
            RowKind::ObjectSpeed => write!(f, "object speed"),
            RowKind::ObjectAngularSpeed => write!(f, "object angular speed"),
            RowKind::ObjectAcceleration => write!(f, "object acceleration"),
        }
    }
}

/// A time-optimal plan that passed its final audit: the task, its sampled path
/// dynamics, the profile ṡ(s) and its timing law s(t). Sample it at any t
/// ([`Plan::sample`], [`Plan::write_outputs`]).
pub struct Plan {
    /// The task planned.
    pub task: Task,
    /// Its path dynamics on the (refined) grid.
    pub dynamics: PathDynamics,
    /// The time-optimal ṡ(s).
    pub profile: Profile,
    /// s(t) along the profile.
    pub trajectory: Trajectory,
    /// Where planning spent its time.
    pub timing: Timing,
    /// Why the plan was made otherwise than asked (the phase-plane solver failed or
    /// its plan broke a limit between knots, and the reachability solver stood in).
    pub fallback: Option<String>,
    layout: Layout,
}

/// Where planning spent its time (wall clock).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Timing {
    /// Sampling the path dynamics: IK, Newton–Euler, load split \[s].
    pub coefficients: f64,
    /// The time-optimal solve, its timing law and its check between knots \[s].
    pub solve: f64,
    /// All of [`plan`], end to end \[s].
    pub total: f64,
}

/// Plans `task`: samples its path dynamics, solves with the solver asked for, refines
/// the grid where needed, times the profile and checks it. If the phase-plane solver
/// finds no profile, cannot take the constraints (internal forces too many to project
/// out), or its plan breaks a limit between knots, the reachability solver stands in
/// on the same samples (when it can: no viscous friction).
pub fn plan(task: &Task, opt: &PlanOptions) -> Result<Plan, PlanError> {
    let start = std::time::Instant::now();
    let mut p = plan_untimed(task, opt)?;
    p.timing.total = start.elapsed().as_secs_f64();
    Ok(p)
}

fn plan_untimed(task: &Task, opt: &PlanOptions) -> Result<Plan, PlanError> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !positive(opt.torque_scale) {
        return Err(OptionError::TorqueScale(opt.torque_scale).into());
    }
    if !positive(opt.velocity_scale) {
        return Err(OptionError::VelocityScale(opt.velocity_scale).into());
    }
    if !positive(opt.acceleration_scale) {
        return Err(OptionError::AccelerationScale(opt.acceleration_scale).into());
    }
    // The plan is of the task with its rate limits scaled (what it reports and audits).
    let scaled;
    let task = if (opt.velocity_scale, opt.acceleration_scale) == (1.0, 1.0) {
        task
    } else {
        scaled = task.with_rate_scales(opt.velocity_scale, opt.acceleration_scale);
        &scaled
    };
    task.path.begin_plan();
    let per_node = task.bytes_per_node();
    if opt.grid > MAX_GRID || (opt.grid + 1).saturating_mul(per_node) > MEMORY_BUDGET {
        let most = (MEMORY_BUDGET / per_node).saturating_sub(1).min(MAX_GRID);
        return Err(OptionError::Grid { grid: opt.grid, most, bytes_per_node: per_node }.into());
    }
    let clock = std::time::Instant::now();
    // Min-norm sharing never asks for the internal forces' rows: not sampled.
    let internal = opt.load_sharing == LoadSharing::Optimal;
    let first = task.sample_with(opt.grid, opt.torque_scale, internal)?;
    let mut dynamics = refine::resolve_joint_paths(task, first, opt.torque_scale)?;
    let mut timing = Timing { coefficients: clock.elapsed().as_secs_f64(), ..Timing::default() };
    // The reachability solver takes Coulomb friction (a term of c), not viscous (of ṡ).
    let viscous = dynamics.constraints.d.iter().any(|&d| d != 0.0);
    let can_stand_in = opt.algorithm == Solver::PhasePlane && !viscous;
    let cap = refinement_cap(task, opt);
    // The check's rounds (a limit broken between knots, the audit) and the search's
    // (no switching point), each with room from the nodes it first saw: a search's
    // halvings must not leave the check no room.
    let (mut first_checked, mut first_searched) = (None, None);
    let (mut round, mut search_round) = (0, 0);
    // T of a phase-plane plan the check or the audit refused, for the stand-in's note.
    let mut attempt = None;
    let mut projected = None;
    let (why, refused) = loop {
        match solve_on(task, opt, opt.algorithm, &mut dynamics, &mut timing, &mut projected) {
            Ok((profile, trajectory)) => {
                let mut p = Plan::new(task, dynamics, profile, trajectory, timing, None);
                let verdict = match p.checked() {
                    None => match p.audited() {
                        Ok(()) => return Ok(p),
                        // The first-principles values part from the plan's interpolated
                        // ones at s (a grid too coarse there): halve the grid around s
                        // and plan again.
                        Err(PlanError::Audit { s, hint, .. })
                            if round < CHECK_ROUNDS
                                && hint == AuditHint::Grid
                                && s.is_finite()
                                && may_refine(
                                    p.dynamics.s.len(),
                                    &mut first_checked,
                                    cap,
                                    task,
                                    projected.as_ref(),
                                ) =>
                        {
                            let c = &p.dynamics.constraints;
                            let i = c.interval(s);
                            let around: Vec<usize> = (i.saturating_sub(1)..=(i + 1).min(c.nodes() - 2))
                                .filter(|&j| !c.is_break(j))
                                .collect();
                            timing = p.timing;
                            dynamics = halved_timed(task, &p.dynamics, &around, opt, &mut timing)?;
                            round += 1;
                            continue;
                        }
                        Err(e) => (format!("the phase-plane plan failed its audit: {e}"), e),
                    },
                    // The timing law missed the field between knots (it changes fast
                    // there: a row of almost zero inertia, a reversal): halve the grid
                    // there and plan again.
                    Some(v)
                        if round < CHECK_ROUNDS
                            && may_refine(p.dynamics.s.len(), &mut first_checked, cap, task, projected.as_ref()) =>
                    {
                        timing = p.timing;
                        dynamics = halved_timed(task, &p.dynamics, &v.intervals, opt, &mut timing)?;
                        round += 1;
                        continue;
                    }
                    Some(Violation { row, s, ratio, .. }) => {
                        let what = p.dynamics.labels[row].to_string();
                        let why =
                            format!("the phase-plane plan reached {ratio:.6} of the limit of {what} at s = {s:.6}");
                        (why, PlanError::Unverified { what, s, ratio })
                    }
                };
                // The samples (refined) and the time spent go on to the stand-in.
                attempt = Some(p.duration());
                (dynamics, timing) = (p.dynamics, p.timing);
                break verdict;
            }
            // A coarse grid can hide the switching point between its nodes (the MVC's
            // dip between them): halve the stretch searched and plan again.
            Err(PlanError::Topp(_, ToppError::NoSwitchPoint { from, to }))
                if search_round < CHECK_ROUNDS
                    && may_refine(dynamics.s.len(), &mut first_searched, cap, task, projected.as_ref()) =>
            {
                let c = &dynamics.constraints;
                let stretch: Vec<usize> =
                    (0..c.s.len() - 1).filter(|&i| c.s[i + 1] > from && c.s[i] < to && !c.is_break(i)).collect();
                dynamics = halved_timed(task, &dynamics, &stretch, opt, &mut timing)?;
                search_round += 1;
            }
            Err(PlanError::Topp(
                msg,
                e @ (ToppError::NoSwitchPoint { .. }
                | ToppError::Stalled { .. }
                | ToppError::ParameterAtRest { .. }
                | ToppError::CannotProject(_)),
            )) if can_stand_in => {
                break (format!("the phase-plane solver failed: {msg}"), PlanError::Topp(msg, e));
            }
            Err(e) => return Err(e),
        }
    };
    if !can_stand_in {
        return Err(refused);
    }
    let (profile, trajectory) = solve_on(task, opt, Solver::Reachability, &mut dynamics, &mut timing, &mut projected)?;
    let mut p = Plan::new(task, dynamics, profile, trajectory, timing, None);
    let mut note = format!("{why}; planned with the reachability solver instead");
    // What the stand-in gives away against the refused profile (a hair beyond a
    // limit, so a hair fast): where that is much, it is said (a path whose parameter
    // nearly comes to rest: 38 %).
    if let Some(t) = attempt.filter(|&t| p.duration() > t * (1.0 + STAND_IN_GAP)) {
        note += &format!(", whose plan takes {:.1} % longer than the refused one", 100.0 * (p.duration() / t - 1.0));
    }
    p.fallback = Some(note);
    p.audited()?;
    Ok(p)
}

/// [`refine::halved`], its time added to the coefficients'.
fn halved_timed(
    task: &Task,
    d: &PathDynamics,
    intervals: &[usize],
    opt: &PlanOptions,
    timing: &mut Timing,
) -> Result<PathDynamics, TaskError> {
    let clock = std::time::Instant::now();
    let out = refine::halved(task, d, intervals, opt.torque_scale);
    timing.coefficients += clock.elapsed().as_secs_f64();
    out
}

/// Whether the check's (or the search's) rounds may refine a grid of `nodes` further:
/// up to the refinement cap, or twice the nodes of the first plan they saw (`first`,
/// set by the first call) where refining the coefficients (or the search's rounds)
/// already went past it (a round adds nodes only in the intervals it flags), within
/// the memory budget.
fn may_refine(nodes: usize, first: &mut Option<usize>, cap: usize, task: &Task, projected: Option<&Projected>) -> bool {
    let first = *first.get_or_insert(nodes);
    nodes < cap.max(2 * first).min(MEMORY_BUDGET / node_bytes(task, projected))
}

/// Bytes a grid node takes: the task's sampling and the solvers' data
/// ([`Task::bytes_per_node`]), and the rows several internal forces were projected
/// into, once known.
fn node_bytes(task: &Task, projected: Option<&Projected>) -> usize {
    task.bytes_per_node() + projected.map_or(0, |p| p.constraints.k * topp::projection::ROW_BYTES)
}

/// The most nodes refinement may reach: 8× those asked for (256 for coarse grids),
/// within the memory budget.
fn refinement_cap(task: &Task, opt: &PlanOptions) -> usize {
    (8 * (opt.grid + 1)).max(256).min(MEMORY_BUDGET / task.bytes_per_node())
}

/// Solves sampled path dynamics with `algorithm`, refining the grid where the
/// coefficients curve too fast for it (`dynamics` becomes the refined sampling, so
/// a stand-in solver can start from it); the time spent is added to `timing`.
/// Several internal forces are projected out here rather than in the solver, so that
/// each refinement (`projected`, across calls too) searches only its new nodes for
/// the rows that bound ([`topp::projection::project_many_from`]).
fn solve_on(
    task: &Task,
    opt: &PlanOptions,
    algorithm: Solver,
    dynamics: &mut PathDynamics,
    timing: &mut Timing,
    projected: &mut Option<Projected>,
) -> Result<(Profile, Trajectory), PlanError> {
    let timed = |t: &mut f64, clock: std::time::Instant| *t += clock.elapsed().as_secs_f64();
    let (x0, x1) = (task.sd_start * task.sd_start, task.sd_end * task.sd_end);
    let mut round = 0;
    let mut cap = refinement_cap(task, opt);
    let solver = algorithm.with(&opt.solver);
    let mut kink_rounds = 0;
    let profile = loop {
        if opt.load_sharing == LoadSharing::Optimal {
            dynamics.constraints = dynamics.with_free_internal_forces();
        }
        let clock = std::time::Instant::now();
        let c = &dynamics.constraints;
        // The memory budget, for the projected rows besides each node's own data (an
        // error before they are filled where it cannot hold them).
        let budget = topp::projection::Budget { total: MEMORY_BUDGET, per_node: task.bytes_per_node() };
        let solved = match (c.m >= 2).then(|| topp::projection::project_many_from(c, projected.take(), budget)) {
            Some(Ok(p)) => {
                cap = cap.min(MEMORY_BUDGET / node_bytes(task, Some(&p)));
                // A node at every kink of a projected row (two rounds: the first
                // leaves each kink within O(h²) of its node), before solving.
                if kink_rounds < refine::KINK_ROUNDS
                    && dynamics.s.len() < cap
                    && let Some(d) = refine::with_nodes(task, dynamics, &p.kinks, opt.torque_scale)
                {
                    *projected = Some(p);
                    kink_rounds += 1;
                    timed(&mut timing.solve, clock);
                    let clock = std::time::Instant::now();
                    *dynamics = d?;
                    timed(&mut timing.coefficients, clock);
                    continue;
                }
                let solved = solver.solve(&p.constraints, x0, x1).map_err(|e| p.named(e));
                *projected = Some(p);
                solved
            }
            // Rows the memory budget cannot hold (the solver would project them anew).
            Some(Err(e @ ToppError::TooLarge { .. })) => Err(e),
            // Where they cannot be projected the solver says why (or, reachability,
            // solves its general LP).
            _ => solver.solve(c, x0, x1),
        };
        let profile = solved.map_err(|e| {
            timed(&mut timing.solve, clock);
            PlanError::Topp(explain(&e, dynamics), e)
        })?;
        // Refine where the coefficients curve too fast for the grid (a few rounds,
        // at most 8× the nodes), then plan again on the finer grid.
        let rough = if round == refine::ROUNDS || dynamics.s.len() > cap {
            Vec::new()
        } else {
            refine::rough_intervals(dynamics, &profile, refine::TOLERANCE)
        };
        timed(&mut timing.solve, clock);
        if rough.is_empty() {
            break profile;
        }
        round += 1;
        let clock = std::time::Instant::now();
        *dynamics = refine::split(task, dynamics, &rough, opt.torque_scale)?;
        timed(&mut timing.coefficients, clock);
    };
    let clock = std::time::Instant::now();
    let trajectory = Trajectory::from_profile(&profile).map_err(|e| PlanError::Topp(explain(&e, dynamics), e))?;
    timed(&mut timing.solve, clock);
    Ok((profile, trajectory))
}

/// A solver error in the task's own words (arm and joint instead of row numbers).
fn explain(e: &ToppError, dynamics: &PathDynamics) -> String {
    let labels = &dynamics.labels;
    match e {
        ToppError::InfeasibleAtRest { s, constraint, with: None } => {
            let label = &labels[*constraint];
            let load = if label.kind == RowKind::GraspForce { "force" } else { "torque" };
            format!(
                "{label} cannot hold the motion even at rest at s = {s:.6}: the static {load} (gravity) exceeds its limit of {} {}",
                crate::math::human(label.physical_limit()),
                label.unit()
            )
        }
        // Each could be met by some s̈ (the path accelerating to take load off it), not
        // both by one.
        ToppError::InfeasibleAtRest { s, constraint, with: Some(q) } => {
            let c = &dynamics.constraints;
            // The rows' static terms, where they are the loads (no free variables).
            let node = c.s.iter().position(|x| x == s).filter(|_| c.m == 0);
            let row = |j: usize| {
                let l = &labels[j];
                let limit = format!("its limit {} {}", crate::math::human(l.physical_limit()), l.unit());
                match node.map(|i| c.c[c.index(i, j)]) {
                    // (A load of rounding, as a joint about the vertical has, is none.)
                    Some(load) if load.abs() > 1e-9 * l.physical_limit() => {
                        let what = if l.kind == RowKind::GraspForce { "force" } else { "torque" };
                        format!("{l}: static {what} {} {}, {limit}", crate::math::human(load), l.unit())
                    }
                    _ => format!("{l}: {limit}"),
                }
            };
            format!(
                "{} and {} cannot both hold the motion even at rest at s = {s:.6}: with their static loads (gravity), no path acceleration s̈ keeps both within their limits ({}; {})",
                labels[*constraint],
                labels[*q],
                row(*constraint),
                row(*q)
            )
        }
        ToppError::InfeasibleTogether { s, constraints } => format!(
            "{} cannot hold the object at rest at s = {s:.6}, however the arms share its load: together their static loads (gravity) exceed some of their limits",
            constraints.iter().map(|&j| labels[j].to_string()).collect::<Vec<_>>().join(", ")
        ),
        ToppError::LinearInSpeed { s, constraint } => {
            format!(
                "{} has viscous friction (a torque term linear in ṡ) at s = {s:.6}: {}",
                labels[*constraint],
                topp::REACHABILITY_FORM
            )
        }
        ToppError::NonFinite { s, constraint } => format!(
            "{}: its constraint at s = {s:.6} has a NaN or infinite coefficient (numbers beyond floating-point range: is a mass, inertia, gear or limit far out of any physical scale?)",
            labels[*constraint]
        ),
        other => other.to_string(),
    }
}

/// Rows at one instant, on the stack for up to 64 constraints (two seven-joint arms with
/// speed, acceleration and grasp-force rows): the FMU's step allocates nothing.
type Rows = smallvec::SmallVec<[f64; 64]>;

/// The internal forces' coefficients at one instant, row-major (k × m).
type FreeRows = smallvec::SmallVec<[f64; 384]>;

/// The internal forces λ at one instant.
type Lambda = smallvec::SmallVec<[f64; 6]>;

/// The rows the internal forces λ were chosen for at one instant: without λ (Coulomb
/// friction of moving joints included), their coefficients E, and λ.
struct InternalParts {
    tau: Rows,
    e: FreeRows,
    lambda: Lambda,
    m: usize,
}

impl InternalParts {
    /// Rows `rows` with λ, as [`PathDynamics::rows_at`] gives them: the rows λ was
    /// chosen for, so they are the ones its QP kept within the limits; static friction
    /// at rest as there ([`PathDynamics::add_static_friction`]).
    fn rows_into(&self, d: &PathDynamics, g: &GridPoint, sd: f64, rows: std::ops::Range<usize>, out: &mut [f64]) {
        let m = self.m;
        for (o, row) in out.iter_mut().zip(rows.clone()) {
            let e = &self.e[row * m..(row + 1) * m];
            *o = self.tau[row] + e.iter().zip(&self.lambda).map(|(e, l)| e * l).sum::<f64>();
        }
        if d.friction {
            d.add_static_friction(g, sd, rows, out);
        }
    }
}

impl Plan {
    fn new(
        task: &Task,
        dynamics: PathDynamics,
        profile: Profile,
        trajectory: Trajectory,
        timing: Timing,
        fallback: Option<String>,
    ) -> Self {
        Plan { layout: Layout::of(task), task: task.clone(), dynamics, profile, trajectory, timing, fallback }
    }

    /// The worst excess of any constraint row between the knots (at ¼, ½, ¾ of every
    /// timing-law segment) beyond [`VERIFY_TOLERANCE`], for phase-plane plans: the
    /// solver meets the limits at its knots, and this checks that the timing law
    /// between them does too. (Reachability plans meet them at the grid points only,
    /// by construction.)
    fn violation(&self) -> Option<Violation> {
        self.profile.exact_between_knots().then(|| self.worst_between_knots()).flatten()
    }

    /// [`Plan::audit`], its time counted into `timing.solve`.
    fn audited(&mut self) -> Result<(), PlanError> {
        let clock = std::time::Instant::now();
        let r = self.audit();
        self.timing.solve += clock.elapsed().as_secs_f64();
        r
    }

    /// [`Plan::violation`], its time counted into `timing.solve`.
    fn checked(&mut self) -> Option<Violation> {
        let clock = std::time::Instant::now();
        let v = self.violation();
        self.timing.solve += clock.elapsed().as_secs_f64();
        v
    }

    /// [`Plan::violation`]'s search, the segments in parts on threads of their own
    /// ([`crate::par`]), merged as one pass in order would find it.
    fn worst_between_knots(&self) -> Option<Violation> {
        let part = if self.dynamics.constraints.m >= 2 { CHECK_PART } else { CHECK_PART_NO_QP };
        // In fixed chunks, each with its own warm starts: the same verdict on any number
        // of cores (see Plan::saturations).
        let parts = crate::par::map_chunks(self.trajectory.segment_count(), part, |r| self.worst_in(r));
        let mut worst: Option<Violation> = None;
        for v in parts.into_iter().flatten() {
            match &mut worst {
                None => worst = Some(v),
                Some(w) => {
                    if v.ratio > w.ratio {
                        (w.row, w.s, w.ratio) = (v.row, v.s, v.ratio);
                    }
                    let skip = usize::from(w.intervals.last() == v.intervals.first());
                    w.intervals.extend_from_slice(&v.intervals[skip..]);
                }
            }
        }
        worst
    }

    /// The worst excess in the timing-law segments `segments`.
    fn worst_in(&self, segments: std::ops::Range<usize>) -> Option<Violation> {
        let c = &self.dynamics.constraints;
        let tr = &self.trajectory;
        let mut worst: Option<Violation> = None;
        let mut row = vec![0.0; c.k];
        let allowed: Vec<f64> = self.dynamics.labels.iter().map(|l| l.limit * (1.0 + VERIFY_TOLERANCE)).collect();
        let mut warm = topp::projection::WarmStart::default();
        // s rises along the motion, so the grid interval only moves on.
        let mut i = match segments.start {
            0 => 0,
            first => c.interval(tr.sample_in(first, 0.0).s).saturating_sub(1),
        };
        for seg in segments {
            for f in [0.25, 0.5, 0.75] {
                let smp = tr.sample_in(seg, f);
                while i + 2 < c.nodes() && smp.s > c.s[i + 1] {
                    i += 1;
                }
                let (g, sd, sdd) = self.state_in(i, smp.s, smp.sd, smp.sdd);
                self.rows_in(&g, sd, sdd, 0..c.k, &mut row, &mut warm);
                for (k, (v, lim)) in row.iter().zip(&allowed).enumerate() {
                    if v.abs() > *lim {
                        let ratio = v.abs() / self.dynamics.labels[k].limit;
                        let w = worst.get_or_insert(Violation { row: k, s: smp.s, ratio, intervals: Vec::new() });
                        if ratio > w.ratio {
                            (w.row, w.s, w.ratio) = (k, smp.s, ratio);
                        }
                        if w.intervals.last() != Some(&g.i) {
                            w.intervals.push(g.i);
                        }
                    }
                }
            }
        }
        worst
    }

    /// The travel time T \[s].
    pub fn duration(&self) -> f64 {
        self.trajectory.duration
    }

    /// The profile's switching points.
    pub fn switches(&self) -> &[SwitchPoint] {
        &self.profile.switches
    }

    /// What each constraint row is (arm, joint or grasp axis, limit).
    pub fn labels(&self) -> &[ConstraintLabel] {
        &self.dynamics.labels
    }

    /// Joint path of every arm at s: (q, dq/ds, d²q/ds²), quintic Hermite between nodes.
    pub fn joint_path(&self, s: f64) -> Vec<(JVec, JVec, JVec)> {
        let i = self.dynamics.constraints.interval(s);
        let all: [usize; crate::math::MAX_JOINTS] = std::array::from_fn(|j| j);
        (0..self.dynamics.joints.len()).map(|a| self.dynamics.joint_at(a, i, s, &all)).collect()
    }

    /// What the plan writes at a point (s, ṡ, s̈) of its trajectory: the grid point and
    /// (ṡ, s̈). Inside a break's bracket (a millionth of a step around a curvature break,
    /// a joint reversal or a fold) the torques and s̈ of the time-optimal motion jump,
    /// and at a fold ṡ too; there the state is the nearer node's, with the ṡ and s̈
    /// the profile has on that side, so both sides of the jump are written as the
    /// solver planned them.
    fn state(&self, s: f64, sd: f64, sdd: f64) -> (GridPoint, f64, f64) {
        self.state_in(self.dynamics.constraints.interval(s), s, sd, sdd)
    }

    /// [`Plan::state`] with the interval i of s known.
    fn state_in(&self, i: usize, s: f64, sd: f64, sdd: f64) -> (GridPoint, f64, f64) {
        let c = &self.dynamics.constraints;
        if !c.inside_break(i, s) {
            return (self.dynamics.at(i, s), sd, sdd);
        }
        let left = s - c.s[i] <= c.s[i + 1] - s;
        let node = if left { i } else { i + 1 };
        let knots = &self.profile.knots;
        let k = knots.partition_point(|k| k.s < c.s[node]);
        // The side's own ṡ and s̈, outside the bracket (inside it the timing law may
        // take the mean, phase_plane::envelope and topp::split).
        let (sd, sdd) = match knots.get(k) {
            Some(kn) if kn.s == c.s[node] => (kn.x.max(0.0).sqrt(), if left { kn.u_left } else { kn.u_right }),
            _ => (sd, sdd),
        };
        (self.dynamics.at(i, c.s[node]), sd, sdd)
    }

    /// Constraint rows `rows` (torques, or grasp-force components) at (s, ṡ, s̈), s at
    /// grid point `g`, into `out` (one entry per row): coefficients cubic-interpolated
    /// between nodes, plus the plan's internal forces, plus Coulomb friction of the sign
    /// of q̇_j = q'_j(s)·ṡ, none where q̇_j = 0 ([`PathDynamics::rows_at`]).
    /// The internal forces' QP starts from `warm` (see [`topp::projection::WarmStart`]).
    fn rows_in(
        &self,
        g: &GridPoint,
        sd: f64,
        sdd: f64,
        rows: std::ops::Range<usize>,
        out: &mut [f64],
        warm: &mut topp::projection::WarmStart,
    ) {
        match self.internal_parts(g, sd, sdd, warm) {
            Some(parts) => parts.rows_into(&self.dynamics, g, sd, rows, out),
            None => self.dynamics.rows_at(g, sd, sdd, rows, &[], out),
        }
    }

    /// The internal forces λ at (s, ṡ, s̈), s at grid point `g` (none for min-norm
    /// sharing), chosen at every instant: the least |λ| that keeps every row within
    /// its limit (one internal force, two point grasps: [`topp::projection::least_free`];
    /// several, rigid grasps: [`topp::projection::least_norm`]), so the limits hold
    /// wherever the solver's profile allows some λ, between knots too. At rest each
    /// row's static friction may take up its share (see [`PathDynamics::rows_at`]).
    fn internal_in(&self, g: &GridPoint, sd: f64, sdd: f64, warm: &mut topp::projection::WarmStart) -> Lambda {
        self.internal_parts(g, sd, sdd, warm).map(|p| p.lambda).unwrap_or_default()
    }

    /// [`Plan::internal_in`] with the rows it was chosen for (None for min-norm sharing).
    fn internal_parts(
        &self,
        g: &GridPoint,
        sd: f64,
        sdd: f64,
        warm: &mut topp::projection::WarmStart,
    ) -> Option<InternalParts> {
        let d = &self.dynamics;
        let c = &d.constraints;
        let (k, m) = (c.k, c.m);
        if m == 0 {
            return None;
        }
        let mut tau = Rows::from_elem(0.0, k);
        d.rows_without_coulomb(g, sd, sdd, 0..k, &[], &mut tau);
        let (i0, nw, wt) = g.w;
        // Each node's k × m block of E is contiguous (node-major): one axpy per node.
        let mut e = FreeRows::from_elem(0.0, k * m);
        for (p, w) in wt.iter().enumerate().take(nw) {
            let block = &c.e[(i0 + p) * k * m..(i0 + p + 1) * k * m];
            for (o, v) in e.iter_mut().zip(block) {
                *o += w * v;
            }
        }
        let mut lo: Rows = d.labels.iter().map(|l| -l.limit).collect();
        let mut hi: Rows = d.labels.iter().map(|l| l.limit).collect();
        if d.friction {
            for row in 0..k {
                let (moving, at_rest) = d.coulomb_at(g, row, sd);
                if at_rest {
                    // Static friction anywhere between 0 and `moving` widens the bounds.
                    lo[row] -= moving.max(0.0);
                    hi[row] -= moving.min(0.0);
                } else {
                    tau[row] += moving;
                }
            }
        }
        let lambda = if m == 1 {
            smallvec::smallvec![topp::projection::least_free(&tau, &e, &lo, &hi)]
        } else {
            let mut lambda = Lambda::from_elem(0.0, m);
            topp::projection::least_norm_widened(&tau, &e, &lo, &hi, &mut lambda, warm);
            lambda
        };
        Some(InternalParts { tau, e, lambda, m })
    }

    /// The internal forces λ at (s, ṡ, s̈) (empty for min-norm sharing).
    pub fn internal_forces(&self, s: f64, sd: f64, sdd: f64) -> Vec<f64> {
        let g = self.dynamics.at(self.dynamics.constraints.interval(s), s);
        self.internal_in(&g, sd, sdd, &mut Default::default()).to_vec()
    }

    /// The wrench arm `a` applies to the object at s (world frame, force then moment):
    /// its share of the object's wrench plus the internal forces, the node
    /// coefficients interpolated like the torques' (cubic Lagrange, O(h⁴)).
    pub fn grasp_wrench(&self, a: usize, s: f64, sd: f64, sdd: f64) -> Vec6 {
        let g = self.dynamics.at(self.dynamics.constraints.interval(s), s);
        self.grasp_wrench_in(&g, a, sd, sdd, &self.internal_in(&g, sd, sdd, &mut Default::default()))
    }

    /// [`Plan::grasp_wrench`] at a [`GridPoint`].
    fn grasp_wrench_in(&self, g: &GridPoint, a: usize, sd: f64, sdd: f64, lambda: &[f64]) -> Vec6 {
        let d = &self.dynamics;
        let (i0, nw, wt) = g.w;
        let mut wr = d.grasp_wrench_at(a, g, sd, sdd);
        for (j, l) in lambda.iter().enumerate() {
            for p in 0..nw {
                wr += d.internal_wrench(i0 + p, a)[j] * (l * wt[p]);
            }
        }
        wr
    }

    /// Torques of every constraint row at (s, ṡ, s̈): interpolated coefficients, internal
    /// forces and Coulomb friction of the sign of q̇.
    pub fn torques(&self, s: f64, sd: f64, sdd: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.dynamics.constraints.k];
        self.torques_into(s, sd, sdd, &mut out);
        out
    }

    /// [`Plan::torques`] into `out`.
    fn torques_into(&self, s: f64, sd: f64, sdd: f64, out: &mut [f64]) {
        self.torques_warm(s, sd, sdd, out, &mut Default::default());
    }

    /// [`Plan::torques_into`], the internal forces' QP started from `warm`.
    fn torques_warm(&self, s: f64, sd: f64, sdd: f64, out: &mut [f64], warm: &mut topp::projection::WarmStart) {
        let i = self.dynamics.constraints.interval(s);
        self.rows_in(&self.dynamics.at(i, s), sd, sdd, 0..self.dynamics.constraints.k, out, warm);
    }

    /// The plan at time t (clamped: the start pose before 0, the final pose after T).
    pub fn sample(&self, t: f64) -> PlanSample {
        let mut out = vec![0.0; self.layout.len()];
        self.write_outputs(t, &mut out);
        let (s, sd, sdd) = (out[0], out[1], out[2]);
        let mut row = 0;
        let mut arms = Vec::with_capacity(self.task.arms.len());
        let mut active = Vec::new();
        for a in 0..self.task.arms.len() {
            let cols = self.layout.arm(a);
            let n = cols.joints;
            let part = |first: usize| out[first..first + n].to_vec();
            let tau = part(cols.tau());
            for (jj, t) in tau.iter().enumerate() {
                if at_limit(&self.dynamics.labels[row + jj], *t) {
                    active.push(row + jj);
                }
            }
            let wr = self.grasp_wrench(a, s, sd, sdd);
            arms.push(ArmSample {
                q: part(cols.q),
                qd: part(cols.qd()),
                qdd: part(cols.qdd()),
                tau,
                wrench: [wr[0], wr[1], wr[2], wr[3], wr[4], wr[5]],
            });
            row += n;
        }
        let o = self.layout.object();
        PlanSample { t, s, sd, sdd, arms, object: [out[o], out[o + 1], out[o + 2]], active }
    }

    /// Writes every output of [`Plan::layout`] at time t into `out` (at least
    /// `layout().len()` long), without allocating: the FMU's step, the CSV's rows and
    /// the core of [`Plan::sample`]. Returns whether the motion is complete (t ≥ T).
    pub fn write_outputs(&self, t: f64, out: &mut [f64]) -> bool {
        let smp = self.trajectory.sample(t);
        let d = &self.dynamics;
        let (g, sd, sdd) = self.state(smp.s.clamp(self.task.s_start, self.task.s_end), smp.sd, smp.sdd);
        let GridPoint { i, s, .. } = g;
        out[0] = smp.s.clamp(self.task.s_start, self.task.s_end);
        out[1] = sd;
        out[2] = sdd;
        let parts = self.internal_parts(&g, sd, sdd, &mut Default::default());
        let lambda: &[f64] = parts.as_ref().map_or(&[], |p| &p.lambda);
        let mut row = 0;
        for a in 0..self.task.arms.len() {
            let cols = self.layout.arm(a);
            let n = cols.joints;
            // The arm's torque rows name its moving joints (no allocation on this path).
            let active = d.row_joints(row..row + n);
            let (q, dq, ddq) = d.joint_at(a, i, s, active);
            for (jj, &j) in active.iter().enumerate() {
                out[cols.q + jj] = q[j];
                out[cols.qd() + jj] = dq[j] * sd;
                out[cols.qdd() + jj] = dq[j] * sdd + ddq[j] * sd * sd;
            }
            let tau = &mut out[cols.tau()..cols.tau() + n];
            match &parts {
                Some(p) => p.rows_into(d, &g, sd, row..row + n, tau),
                None => d.rows_at(&g, sd, sdd, row..row + n, &[], tau),
            }
            row += n;
        }
        let o = self.layout.object();
        out[o..o + 3].copy_from_slice(d.object_at(i, s).as_slice());
        for a in 0..self.task.arms.len() {
            let f = self.grasp_wrench_in(&g, a, sd, sdd, lambda);
            let o = self.layout.force(a);
            out[o..o + 3].copy_from_slice(&[f[0], f[1], f[2]]);
        }
        t >= self.duration()
    }

    /// Times 0, dt, 2dt, … and always T itself; at most [`MAX_SAMPLES`].
    pub fn sample_times(&self, dt: f64) -> Result<Vec<f64>, PlanError> {
        let t_end = self.duration();
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(OptionError::SampleInterval(dt).into());
        }
        let count = t_end / dt;
        if !(count < MAX_SAMPLES as f64) {
            let (count, least) = (count.floor() + 2.0, t_end / (MAX_SAMPLES - 2) as f64);
            return Err(OptionError::TooManySamples { dt, count, duration: t_end, least }.into());
        }
        let n = count.floor() as usize;
        let mut v: Vec<f64> = (0..=n).map(|i| i as f64 * dt).filter(|&t| t < t_end - 1e-12).collect();
        v.push(t_end);
        Ok(v)
    }

    /// Where each joint is at its torque limit, from the profile's knots.
    pub fn saturations(&self) -> Vec<Saturation> {
        let c = &self.dynamics.constraints;
        let mut open: Vec<Option<f64>> = vec![None; c.k];
        let mut out = Vec::new();
        let knots = &self.profile.knots;
        // A knot is saturated for row k if either side's value is at the limit: each
        // knot's rows on their own, in chunks on threads where each solves the internal
        // forces' QP, its warm starts from the chunk's start (their solution is unique,
        // but where a warm start begins moves its rounding: fixed chunks keep the
        // result the same on any number of cores).
        let part = if c.m >= 2 { CHECK_PART } else { CHECK_PART_NO_QP };
        let at_limit: Vec<bool> = crate::par::map_chunks(knots.len(), part, |r| {
            let (mut left, mut right) = (vec![0.0; c.k], vec![0.0; c.k]);
            let (mut warm_left, mut warm_right) = Default::default();
            let mut on = Vec::with_capacity(r.len() * c.k);
            for kn in &knots[r] {
                let sd = kn.x.sqrt();
                self.torques_warm(kn.s, sd, kn.u_left, &mut left, &mut warm_left);
                self.torques_warm(kn.s, sd, kn.u_right, &mut right, &mut warm_right);
                let labels = self.dynamics.labels.iter();
                on.extend(labels.zip(left.iter().zip(&right)).map(|(l, (&a, &b))| at_limit(l, a) || at_limit(l, b)));
            }
            on
        })
        .concat();
        for (n, kn) in knots.iter().enumerate() {
            for k in 0..c.k {
                let on = at_limit[n * c.k + k];
                match (open[k], on) {
                    (None, true) => open[k] = Some(kn.s),
                    (Some(s0), false) => {
                        out.push(self.saturation(k, s0, knots[n - 1].s));
                        open[k] = None;
                    }
                    _ => {}
                }
            }
        }
        for k in 0..c.k {
            if let Some(s0) = open[k] {
                out.push(self.saturation(k, s0, knots.last().unwrap().s));
            }
        }
        out.retain(|s| s.s_to > s.s_from);
        out.sort_by(|a, b| a.s_from.total_cmp(&b.s_from));
        // One limit's rows (the object acceleration's polygon sides) report as one,
        // where one takes over from another (across a break's bracket at most: a
        // millionth of a grid step, far below a millionth of the path).
        let gap = 1e-6 * (self.task.s_end - self.task.s_start);
        let mut merged: Vec<Saturation> = Vec::with_capacity(out.len());
        for s in out {
            let same =
                |m: &Saturation| (m.arm, m.joint, m.kind) == (s.arm, s.joint, s.kind) && s.s_from <= m.s_to + gap;
            match merged.iter_mut().rev().find(|m| same(m)) {
                Some(m) => m.s_to = m.s_to.max(s.s_to),
                None => merged.push(s),
            }
        }
        merged
    }

    /// The largest force any arm applies to the object \[N] (the norm of its grasp
    /// wrench's force part), over the profile's knots, either side of each: where
    /// s̈ switches, so where the force peaks up to the grid's resolution.
    pub fn peak_grasp_force(&self) -> f64 {
        let mut peak: f64 = 0.0;
        let (mut warm_left, mut warm_right) = Default::default();
        for kn in &self.profile.knots {
            let sd = kn.x.max(0.0).sqrt();
            let g = self.dynamics.at(self.dynamics.constraints.interval(kn.s), kn.s);
            for (sdd, warm) in [(kn.u_left, &mut warm_left), (kn.u_right, &mut warm_right)] {
                let lambda = self.internal_in(&g, sd, sdd, warm);
                for a in 0..self.task.arms.len() {
                    let w = self.grasp_wrench_in(&g, a, sd, sdd, &lambda);
                    peak = peak.max((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt());
                }
            }
        }
        peak
    }

    fn saturation(&self, k: usize, s_from: f64, s_to: f64) -> Saturation {
        let l = &self.dynamics.labels[k];
        let joint = if l.kind == RowKind::ObjectAcceleration { 0 } else { l.joint };
        Saturation { arm: l.arm, joint, kind: l.kind, s_from, s_to }
    }

    /// Where each output sits, with names and units ([`layout::Layout`]).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
}
