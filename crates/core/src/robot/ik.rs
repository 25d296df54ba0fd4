//! Inverse kinematics by Newton iteration (damped where ill-conditioned), and the
//! square task-Jacobian solve that the path derivatives share with it. Runs on the
//! moving-joint form of the arm ([`Chain`]).

use super::chain::{Chain, ChainFrames};
use super::lu::SmallLu;
use super::model::Robot;
use crate::math::{JVec, Jacobian, MAX_JOINTS, Mat3, Vec3, Vec6, rotation_vector};

/// What the tool must reach: a point (3 task coordinates) or a full pose (6).
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// A tool point (position only).
    Point(Vec3),
    /// A tool pose: position and rotation.
    Pose(Vec3, Mat3),
}

impl Target {
    /// Task coordinates it constrains: 3 or 6.
    pub fn dim(&self) -> usize {
        match self {
            Target::Point(_) => 3,
            Target::Pose(..) => 6,
        }
    }

    /// Task error (target − tool): position, then the rotation vector of R_target·R_toolᵀ.
    pub fn error(&self, tool_pos: &Vec3, tool_rot: &Mat3) -> Vec6 {
        let mut e = Vec6::zeros();
        match self {
            Target::Point(p) => e.fixed_rows_mut::<3>(0).copy_from(&(p - tool_pos)),
            Target::Pose(p, r) => {
                e.fixed_rows_mut::<3>(0).copy_from(&(p - tool_pos));
                e.fixed_rows_mut::<3>(3).copy_from(&rotation_vector(&(r * tool_rot.transpose())));
            }
        }
        e
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
/// Why the inverse kinematics found no configuration.
pub enum IkError {
    #[error(
        "no inverse-kinematics solution: residual {residual:.3e} after {iterations} iterations (target out of reach?)"
    )]
    /// Newton's iteration did not converge.
    NoConvergence {
        /// The task error left.
        residual: f64,
        /// Iterations spent.
        iterations: usize,
    },
    #[error("the Jacobian is singular (conditioning {conditioning:.2e})")]
    /// The Jacobian has no inverse there.
    Singular {
        /// Its conditioning.
        conditioning: f64,
    },
    #[error("joint {joint} at {value_deg:.3}° is outside its limits [{min_deg:.1}°, {max_deg:.1}°]")]
    /// The solution leaves a revolute joint's range.
    JointLimit {
        /// 1-based joint number.
        joint: usize,
        /// Its position [°].
        value_deg: f64,
        /// Its lower limit [°].
        min_deg: f64,
        /// Its upper limit [°].
        max_deg: f64,
    },
    #[error("joint {joint} at {value:.6} m is outside its limits [{min:.4} m, {max:.4} m]")]
    /// The solution leaves a prismatic joint's range.
    TravelLimit {
        /// 1-based joint number.
        joint: usize,
        /// Its position \[m].
        value: f64,
        /// Its lower limit \[m].
        min: f64,
        /// Its upper limit \[m].
        max: f64,
    },
    #[error(
        "{from_seed}; nor any within the joint limits from {starts} other starts across the joint ranges{}",
        if *redundant { " (on the arm's redundancy rule about its posture: another posture has other configurations)" } else { "" }
    )]
    /// [`solve_near`] found no solution from the seed nor from any other start.
    NoneNear {
        /// Why the seed's failed.
        from_seed: Box<IkError>,
        /// The other starts tried.
        starts: usize,
        /// Whether the arm is redundant (its configurations are its rule's).
        redundant: bool,
    },
    #[error("the arm has {active} moving joints but the grasp constrains {task} task coordinates; they must be equal")]
    /// Moving joints and task coordinates differ in number.
    Dimension {
        /// Moving joints.
        active: usize,
        /// Task coordinates.
        task: usize,
    },
}

/// Rows A·q = b that complete a redundant arm's task (more moving joints than task
/// coordinates) to a square system: the redundancy rule ([`crate::task::redundancy`]).
/// A's rows are over the full chain (zero at locked joints); b is constant along the
/// path, so A·q′ = A·q″ = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Extra {
    /// How many rows (0: the arm is not redundant).
    pub n: usize,
    /// The rows of A.
    pub rows: [JVec; 4],
    /// b.
    pub values: [f64; 4],
}

impl Extra {
    /// b − A·q: how far q is from the rule.
    pub fn residual(&self, q: &JVec) -> [f64; 4] {
        std::array::from_fn(|k| if k < self.n { self.values[k] - self.rows[k].dot(q) } else { 0.0 })
    }
}

/// The square task Jacobian (task rows, then the redundancy rule's rows, × moving
/// joints), factored once.
pub struct TaskSolve {
    /// Point grasps without rule rows (m = 3): the 3×3 inverse.
    three: nalgebra::Matrix3<f64>,
    /// Every other square system (rigid grasps, redundant arms): its LU factors.
    lu: SmallLu,
    active: [usize; MAX_JOINTS],
    m: usize,
    /// Rows of the redundancy rule (0: square without).
    r: usize,
    /// The Hadamard ratio |det J| / Π‖columns‖ of the last factor (1: orthogonal
    /// columns, 0: singular).
    pub ratio: f64,
}

/// Below this Hadamard ratio |det J| / Π‖columns‖ the Jacobian counts as singular.
pub const SINGULAR_RATIO: f64 = 1e-9;

impl Default for TaskSolve {
    /// The identity on three task coordinates (a buffer for [`TaskSolve::factor`]).
    fn default() -> Self {
        Self {
            three: nalgebra::Matrix3::identity(),
            lu: SmallLu::identity(3),
            active: std::array::from_fn(|j| j),
            m: 3,
            r: 0,
            ratio: 1.0,
        }
    }
}

impl TaskSolve {
    /// Factors the columns `act` (chain indices of the moving joints) of `jac`'s first
    /// `m` rows (3 or 6, as many as `act`).
    pub fn new(act: &[usize], jac: &Jacobian, m: usize) -> Result<Self, IkError> {
        Self::new_with(act, jac, m, &Extra::default())
    }

    /// [`TaskSolve::new`] with the redundancy rule's rows `extra` below the task's
    /// (m + extra.n rows, as many as `act`).
    pub fn new_with(act: &[usize], jac: &Jacobian, m: usize, extra: &Extra) -> Result<Self, IkError> {
        let mut ts = Self::default();
        ts.factor_with(act, jac, m, extra)?;
        Ok(ts)
    }

    /// [`TaskSolve::new`] in place; after an error `self` must be factored again before use.
    pub fn factor(&mut self, act: &[usize], jac: &Jacobian, m: usize) -> Result<(), IkError> {
        self.factor_with(act, jac, m, &Extra::default())
    }

    /// [`TaskSolve::new_with`] in place; after an error `self` must be factored again.
    pub fn factor_with(&mut self, act: &[usize], jac: &Jacobian, m: usize, extra: &Extra) -> Result<(), IkError> {
        let n = act.len();
        if n != m + extra.n || !(m == 3 || m == 6) || n > MAX_JOINTS {
            return Err(IkError::Dimension { active: n, task: m + extra.n });
        }
        self.active[..n].copy_from_slice(act);
        (self.m, self.r) = (m, extra.n);
        let active = &self.active;
        let (det, colnorm2) = if m == 3 && extra.n == 0 {
            // The inverse from the cofactors, which give the determinant too.
            let (c0, c1, c2) = (
                jac.fixed_view::<3, 1>(0, active[0]),
                jac.fixed_view::<3, 1>(0, active[1]),
                jac.fixed_view::<3, 1>(0, active[2]),
            );
            let (r0, r1, r2) = (c1.cross(&c2), c2.cross(&c0), c0.cross(&c1));
            let det = c0.dot(&r0);
            if det != 0.0 {
                self.three = nalgebra::Matrix3::from_rows(&[r0.transpose(), r1.transpose(), r2.transpose()]) / det;
            }
            (det, c0.norm_squared() * c1.norm_squared() * c2.norm_squared())
        } else {
            // The square system: the task rows of the moving joints' columns, then the rule's.
            let mut a = [[0.0; MAX_JOINTS]; MAX_JOINTS];
            for (c, &j) in act.iter().enumerate() {
                let col = jac.column(j);
                for r in 0..m {
                    a[r][c] = col[r];
                }
                for t in 0..extra.n {
                    a[m + t][c] = extra.rows[t][j];
                }
            }
            let colnorm2: f64 = (0..n).map(|c| a[..n].iter().map(|row| row[c] * row[c]).sum::<f64>()).product();
            self.lu.factor(n, &a);
            (self.lu.determinant(), colnorm2)
        };
        let ratio = if colnorm2 > 0.0 { det.abs() / colnorm2.sqrt() } else { 0.0 };
        self.ratio = ratio;
        if ratio > SINGULAR_RATIO { Ok(()) } else { Err(IkError::Singular { conditioning: ratio }) }
    }

    /// Joint vector x (full chain, zeros at locked joints) with J_task·x = rhs (and,
    /// for a redundant arm, A·x = 0: a rate or acceleration along the rule).
    pub fn solve(&self, rhs: &Vec6) -> JVec {
        self.solve_with(rhs, &[0.0; 4])
    }

    /// [`TaskSolve::solve`] with A·x = `extra` for a redundant arm's rule rows.
    pub fn solve_with(&self, rhs: &Vec6, extra: &[f64; 4]) -> JVec {
        let mut q = JVec::zeros();
        if self.m == 3 && self.r == 0 {
            let x = self.three * rhs.fixed_rows::<3>(0);
            for c in 0..3 {
                q[self.active[c]] = x[c];
            }
            return q;
        }
        let n = self.m + self.r;
        let b = std::array::from_fn(|row| match row {
            r if r < self.m => rhs[r],
            r if r < n => extra[r - self.m],
            _ => 0.0,
        });
        // (A factor that passed the conditioning check has no zero pivot.)
        if let Some(x) = self.lu.solve(&b) {
            for c in 0..n {
                q[self.active[c]] = x[c];
            }
        }
        q
    }

    /// Task coordinates (rows).
    pub fn dim(&self) -> usize {
        self.m
    }
}

/// Options of the Newton iteration.
#[derive(Clone, Debug)]
pub struct IkOptions {
    /// Converged when the task error is below this [m, rad]. Default 1e-12.
    pub tolerance: f64,
    /// Iteration cap. Default 100.
    pub max_iterations: usize,
    /// Largest joint step per iteration \[rad]; keeps far starts from jumping branches. Default 0.3.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 100, max_step: 0.3 }
    }
}

/// The buffers an IK solve writes (Pinocchio's data); after a successful
/// [`solve_in`] they hold the frames, the Jacobian and its factors at the solution.
#[derive(Default)]
pub struct IkData {
    /// The chain's frames at the solution.
    pub frames: ChainFrames,
    /// Its world Jacobian there.
    pub jacobian: Jacobian,
    /// The factored task Jacobian there.
    pub solve: TaskSolve,
}

/// Solves for the configuration reaching `target`, starting from `start` (full chain).
/// Newton steps where the Jacobian is well-conditioned, damped least squares elsewhere;
/// the result is checked against the joint limits.
pub fn solve(robot: &Robot, target: &Target, start: &JVec, opt: &IkOptions) -> Result<JVec, IkError> {
    let chain = Chain::new(robot);
    solve_in(&chain, target, start, opt, &mut IkData::default())
}

/// [`solve`] on the chain's moving-joint form, in the buffers of `data`: returns the
/// configuration (locked entries as in `start`).
pub fn solve_in(
    chain: &Chain,
    target: &Target,
    start: &JVec,
    opt: &IkOptions,
    data: &mut IkData,
) -> Result<JVec, IkError> {
    let (q, conditioned) = converge(chain, target, start, opt, data)?;
    check_limits(chain, &q)?;
    // The solution itself must be well-conditioned.
    conditioned.map(|()| q)
}

/// Newton's iteration from `start` to the target, without the joint limits: the
/// configuration and whether its task Jacobian is well-conditioned (`data` factored
/// there).
fn converge(
    chain: &Chain,
    target: &Target,
    start: &JVec,
    opt: &IkOptions,
    data: &mut IkData,
) -> Result<(JVec, Result<(), IkError>), IkError> {
    let m = target.dim();
    let act = chain.joints;
    let extra = &chain.extra;
    if act.len() != m + extra.n {
        return Err(IkError::Dimension { active: act.len(), task: m + extra.n });
    }
    let mut q = *start;
    let mut residual = f64::INFINITY;
    for _ in 0..opt.max_iterations {
        chain.forward(&q, &mut data.frames);
        let e = target.error(&data.frames.tool_pos, &data.frames.tool_rot);
        let off = if extra.n > 0 { extra.residual(&q) } else { [0.0; 4] };
        residual = (e.rows(0, m).norm_squared() + off.iter().map(|v| v * v).sum::<f64>()).sqrt();
        chain.jacobian(&data.frames, &mut data.jacobian);
        let ts = data.solve.factor_with(&act, &data.jacobian, m, extra);
        if residual < opt.tolerance {
            return Ok((q, ts));
        }
        let dq = match ts {
            Ok(()) => data.solve.solve_with(&e, &off),
            Err(_) => damped_step(&data.jacobian, &act, m, &e, extra, &off),
        };
        let big = dq.amax();
        let scale = if big > opt.max_step { opt.max_step / big } else { 1.0 };
        q += dq * scale;
        if !q.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    Err(IkError::NoConvergence { residual, iterations: opt.max_iterations })
}

/// Starts [`solve_near`] tries besides the seed.
pub const RESTARTS: usize = 128;

/// The configuration reaching `target` within the joint limits nearest `seed` that
/// Newton's iteration finds: from the seed itself when that converges to one (a
/// seed near the solution wanted keeps its branch); else from [`RESTARTS`] starts
/// spread over the joint ranges (a Halton sequence: the same every run), each
/// solution's revolute joints turned by whole turns to the equivalent nearest the
/// seed within the limits (but a redundant arm's, whose rule a turn would break),
/// the nearest of them in joint space. A seed at a
/// singular configuration, on a branch outside the limits or far from any solution
/// thus still finds one where the arm can reach; none found is the seed's error.
pub fn solve_near(
    chain: &Chain,
    target: &Target,
    seed: &JVec,
    opt: &IkOptions,
    data: &mut IkData,
) -> Result<JVec, IkError> {
    let from_seed = match solve_in(chain, target, seed, opt, data) {
        Ok(q) => return Ok(q),
        Err(e @ IkError::Dimension { .. }) => return Err(e),
        Err(e) => e,
    };
    let ranges: Vec<(f64, f64)> = (0..chain.joints.len())
        .map(|k| {
            let (lo, hi) = chain.limits[k];
            let at = seed[chain.joints[k]];
            // Unbounded ranges: a turn (or a metre) about the seed.
            let half = if chain.slides(k) { 1.0 } else { std::f64::consts::PI };
            if lo.is_finite() && hi.is_finite() && hi - lo <= 2.0 * half { (lo, hi) } else { (at - half, at + half) }
        })
        .collect();
    let mut found: Vec<(f64, JVec)> = Vec::new();
    // The seed's own solution first: turned into the limits, it may be the one.
    for r in 0..=RESTARTS {
        let mut start = *seed;
        for (k, &(lo, hi)) in ranges.iter().enumerate().filter(|_| r > 0) {
            start[chain.joints[k]] = lo + (hi - lo) * halton(r, PRIMES[k]);
        }
        let Ok((q, Ok(()))) = converge(chain, target, &start, opt, data) else { continue };
        let Some(q) = nearest_turn(chain, &q, seed) else { continue };
        found.push((chain.joints.iter().map(|&j| (q[j] - seed[j]).powi(2)).sum::<f64>(), q));
    }
    // Nearest first, each factored there (and checked) as a solution from the seed
    // would be.
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    found.iter().find_map(|(_, q)| solve_in(chain, target, q, opt, data).ok()).ok_or(IkError::NoneNear {
        from_seed: Box::new(from_seed),
        starts: RESTARTS,
        redundant: chain.extra.n > 0,
    })
}

/// The first primes: one Halton base per joint.
const PRIMES: [usize; MAX_JOINTS] = [2, 3, 5, 7, 11, 13, 17];

/// The r-th element of the van der Corput sequence in `base`, in [0, 1).
fn halton(mut r: usize, base: usize) -> f64 {
    let (mut f, mut out) = (1.0, 0.0);
    while r > 0 {
        f /= base as f64;
        out += f * (r % base) as f64;
        r /= base;
    }
    out
}

/// `q` with each revolute joint turned by whole turns to the equivalent within its
/// limits nearest `seed`'s; None where a joint has none. (Not for a redundant arm: a
/// turn would leave its redundancy rule, linear in q.)
fn nearest_turn(chain: &Chain, q: &JVec, seed: &JVec) -> Option<JVec> {
    let turn = 2.0 * std::f64::consts::PI;
    let mut out = *q;
    for (k, &j) in chain.joints.iter().enumerate() {
        let (lo, hi) = chain.limits[k];
        if !chain.slides(k) && chain.extra.n == 0 {
            // The equivalent nearest the seed, then moved by turns into the limits.
            let mut v = q[j] - turn * ((q[j] - seed[j]) / turn).round();
            if v > hi {
                v -= turn * ((v - hi) / turn).ceil();
            } else if v < lo {
                v += turn * ((lo - v) / turn).ceil();
            }
            out[j] = v;
        }
        if !(out[j] >= lo && out[j] <= hi) {
            return None;
        }
    }
    Some(out)
}

/// Damped least squares: Δq = Jᵀ(JJᵀ + λ²I)⁻¹e, for steps near singularities (J the
/// task rows and the redundancy rule's, e their errors).
fn damped_step(jac: &Jacobian, act: &[usize], m: usize, e: &Vec6, extra: &Extra, off: &[f64; 4]) -> JVec {
    const LAMBDA2: f64 = 1e-4;
    let rows = m + extra.n;
    let entry = |row: usize, j: usize| if row < m { jac[(row, j)] } else { extra.rows[row - m][j] };
    let mut jj = nalgebra::SMatrix::<f64, MAX_JOINTS, MAX_JOINTS>::identity();
    for r in 0..rows {
        for c in 0..rows {
            jj[(r, c)] =
                act.iter().map(|&j| entry(r, j) * entry(c, j)).sum::<f64>() + if r == c { LAMBDA2 } else { 0.0 };
        }
    }
    let b = JVec::from_fn(|r, _| match r {
        r if r < m => e[r],
        r if r < rows => off[r - m],
        _ => 0.0,
    });
    let y = jj.lu().solve(&b).unwrap_or_else(JVec::zeros);
    let mut dq = JVec::zeros();
    for &j in act {
        dq[j] = (0..rows).map(|r| entry(r, j) * y[r]).sum();
    }
    dq
}

/// Error naming the first moving joint outside its limits.
pub fn check_limits(chain: &Chain, q: &JVec) -> Result<(), IkError> {
    for (k, &j) in chain.joints.iter().enumerate() {
        let (lo, hi) = chain.limits[k];
        if !(q[j] >= lo && q[j] <= hi) {
            let joint = j + 1;
            return Err(if chain.slides(k) {
                IkError::TravelLimit { joint, value: q[j], min: lo, max: hi }
            } else {
                IkError::JointLimit {
                    joint,
                    value_deg: q[j].to_degrees(),
                    min_deg: lo.to_degrees(),
                    max_deg: hi.to_degrees(),
                }
            });
        }
    }
    Ok(())
}
