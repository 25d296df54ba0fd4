//! The constraint rows a task contributes, one writer per kind (toppra's one class
//! per constraint): [`TorqueRows`] (rigid body, armature and the arm's share of the
//! object's wrench), [`FrictionRows`] (viscous and Coulomb, onto the torque rows) and
//! [`GraspForceRows`] (the grasp force along the object's axes), [`JointRateRows`]
//! (joint speed and acceleration) and [`ObjectRows`] (the object's speed, angular
//! speed and acceleration). Each writes the
//! canonical coefficients `a·s̈ + b·ṡ² + c + d·ṡ` and the free-variable (internal
//! force) coefficients of its own rows at one node, from the [`NodeTerms`] the task's
//! sampling computed there; the rows' order is [`super::Task::labels`]'s. A new kind of
//! limit is a new writer here.

use crate::math::{JVec, Jacobian, Mat3, Vec3, Vec6};
use crate::robot::Robot;
use crate::topp::Constraints;

/// One arm at one node: what its rows are made of.
pub(crate) struct ArmTerms<'a> {
    pub robot: &'a Robot,
    /// Chain indices of the moving joints, in row order.
    pub joints: &'a [usize],
    /// World Jacobian at the tool point.
    pub jacobian: &'a Jacobian,
    /// Joint-space torque coefficients of the arm's own motion: (of s̈, of ṡ², rest).
    pub rigid: &'a [JVec; 3],
    /// q'(s).
    pub dq: &'a JVec,
    /// The wrench the arm applies at its grasp: (of s̈, of ṡ², rest).
    pub share: [&'a Vec6; 3],
    /// The wrench it applies for each unit internal force.
    pub internal: &'a [Vec6],
}

/// The node's rows of `cons` (and of the internal-force coefficients), for writers.
pub(crate) struct NodeRows<'a> {
    pub cons: &'a mut Constraints,
    /// Free-variable coefficients, node-major: `[(i·k + row)·m + j]`.
    pub internal: &'a mut [f64],
    /// Number of internal forces m.
    pub m: usize,
    /// The node.
    pub i: usize,
}

impl NodeRows<'_> {
    fn index(&self, row: usize) -> usize {
        self.cons.index(self.i, row)
    }

    /// Sets row `row`'s a, b, c and its internal-force coefficients.
    fn set(&mut self, row: usize, abc: [f64; 3], internal: impl Iterator<Item = f64>) {
        let idx = self.index(row);
        self.cons.a[idx] = abc[0];
        self.cons.b[idx] = abc[1];
        self.cons.c[idx] = abc[2];
        for (e, v) in self.internal[idx * self.m..(idx + 1) * self.m].iter_mut().zip(internal) {
            *e = v;
        }
    }
}

/// Joint torques: τ = rigid-body terms + Jᵀ·(the arm's share of the object's wrench).
pub(crate) struct TorqueRows;

impl TorqueRows {
    /// Writes the arm's rows from `first` on; returns the next free row.
    pub fn write(arm: &ArmTerms, rows: &mut NodeRows, first: usize) -> usize {
        let mut row = first;
        for &j in arm.joints {
            let col = arm.jacobian.column(j);
            let abc = [0, 1, 2].map(|t| arm.rigid[t][j] + col.dot(arm.share[t]));
            rows.set(row, abc, arm.internal.iter().map(|w| col.dot(w)));
            row += 1;
        }
        row
    }
}

/// Joint friction on the torque rows: viscous d = B·G²·q'(s) at every node; the
/// Coulomb torque, whose sign follows q̇, once the whole path is sampled
/// ([`FrictionRows::coulomb`]).
pub(crate) struct FrictionRows;

impl FrictionRows {
    /// Writes the viscous coefficient of the arm's torque rows from `first` on.
    pub fn viscous(arm: &ArmTerms, rows: &mut NodeRows, first: usize) {
        for (r, &j) in arm.joints.iter().enumerate() {
            let idx = rows.index(first + r);
            rows.cons.d[idx] = arm.robot.links[j].viscous_torque(arm.dq[j]);
        }
    }

    /// Folds every moving joint's Coulomb torque into its torque row along the path
    /// ([`FrictionRows::coulomb`]), recording (moving +, moving −) per row in `coulomb`.
    pub fn fold_coulomb(
        task: &super::Task,
        joints: &[super::JointPath],
        cons: &mut Constraints,
        coulomb: &mut [(f64, f64)],
    ) {
        let mut row = 0;
        for (a, arm) in task.arms.iter().enumerate() {
            for j in arm.robot.active_joints() {
                let l = &arm.robot.links[j];
                coulomb[row] = (l.coulomb(1.0), l.coulomb(-1.0));
                Self::coulomb(cons, row, coulomb[row], |i| joints[a].dq[i][j]);
                row += 1;
            }
        }
    }

    /// Folds the Coulomb torque f = (moving +, moving −) of torque row `row` into the
    /// constraints along the path. The motion's direction is that of q'(s) (ṡ > 0
    /// inside the motion), so c takes the friction of that sign — at a rest end its
    /// limit from inside the motion, on either side of a joint reversal that is
    /// bracketed ([`super::reversal`]; its two nodes are a break of `cons`). Where the
    /// sign changes between two nodes that are not a bracket (a reversal that could
    /// not be located) it is unknown between them: c stays rigid-body and the bounds
    /// tighten so both signs fit (lo − f⁻ ≤ τ_rigid ≤ hi − f⁺).
    pub fn coulomb(cons: &mut Constraints, row: usize, f: (f64, f64), dq: impl Fn(usize) -> f64) {
        let k = cons.k;
        let n = cons.nodes();
        // Found before the arrays change (the breaks are read by `moving` too).
        let signs: Vec<i8> = (0..n).map(|i| Self::moving(cons, &dq, i)).collect();
        let sign = |i: usize| signs[i];
        let breaks = cons.breaks.clone();
        let bracket = |i: usize| breaks.binary_search(&i).is_ok();
        for i in 0..n {
            let si = sign(i);
            let reversal =
                (i > 0 && sign(i - 1) != si && !bracket(i - 1)) || (i + 1 < n && sign(i + 1) != si && !bracket(i));
            let idx = i * k + row;
            if reversal {
                cons.hi[idx] -= f.0;
                cons.lo[idx] -= f.1;
            } else if si > 0 {
                cons.c[idx] += f.0;
            } else if si < 0 {
                cons.c[idx] += f.1;
            }
        }
    }

    /// The sign of a joint rate: 1, −1 or 0.
    pub fn sign(v: f64) -> i8 {
        i8::from(v > 0.0) - i8::from(v < 0.0)
    }

    /// The direction (1, −1 or 0) the joint of q′ = `dq` moves in at node i for ṡ > 0.
    /// Where q′ is exactly zero — a fold, at rest whatever ṡ is ([`super::fold`]) —
    /// that of the motion it belongs to: of the next node inside the path at an end,
    /// of the node beyond at a bracket's end; else none.
    pub fn moving(cons: &Constraints, dq: impl Fn(usize) -> f64, i: usize) -> i8 {
        let of = Self::sign;
        let here = of(dq(i));
        let last = cons.nodes() - 1;
        if here != 0 {
            here
        } else if i == 0 || (i < last && cons.is_break(i - 1)) {
            of(dq(i + 1))
        } else if i == last || cons.is_break(i) {
            of(dq(i - 1))
        } else {
            0
        }
    }

    /// The friction of a joint at rest (q̇ = 0), whose torque without it is `tau`,
    /// and which the motion around the instant moves with friction `moving` (the
    /// kinetic value of q'(s)'s sign). Static friction is set-valued: anything between
    /// 0 and `moving` holds the joint in the motion's direction. The model's friction
    /// acts on moving joints only, so the answer is 0 unless that puts the torque
    /// outside [lo, hi]; then the value nearest 0 that keeps it within (`moving`
    /// itself does: the solver met the limits with it). Where none does (a torque at
    /// its limit to rounding), the one nearest to doing so.
    pub fn at_rest(tau: f64, moving: f64, lo: f64, hi: f64) -> f64 {
        let wanted = if lo - tau <= hi - tau { 0.0f64.clamp(lo - tau, hi - tau) } else { 0.5 * (lo + hi) - tau };
        wanted.clamp(moving.min(0.0), moving.max(0.0))
    }
}

/// The force an arm's grasp carries, along each axis of the object frame (the
/// object's rotation `rot` at the node).
pub(crate) struct GraspForceRows;

impl GraspForceRows {
    /// Writes the three rows of an arm whose grasp wrench is `share` (of s̈, of ṡ², rest)
    /// and `internal` per unit internal force, from `first` on; returns the next free row.
    pub fn write(share: [&Vec6; 3], internal: &[Vec6], rot: &Mat3, rows: &mut NodeRows, first: usize) -> usize {
        let rt = rot.transpose();
        let local = |w: &Vec6| rt * w.fixed_rows::<3>(0);
        let (f1, f2, f3) = (local(share[0]), local(share[1]), local(share[2]));
        for axis in 0..3 {
            rows.set(first + axis, [f1[axis], f2[axis], f3[axis]], internal.iter().map(|w| local(w)[axis]));
        }
        first + 3
    }
}

/// A joint's speed and acceleration along the path: q̇ = q′·ṡ, so q̇² = q′²·x within
/// v² (a = 0: a bound on x alone, the velocity limit's MVC), and q̈ = q′·s̈ + q″·x
/// within ±a. Only joints with a finite limit get a row.
pub(crate) struct JointRateRows;

impl JointRateRows {
    /// The rows of `robot`, in order: (chain joint, kind, the row's bound). Speed rows
    /// of every moving joint with a finite limit, then acceleration rows.
    pub fn limits(robot: &Robot) -> impl Iterator<Item = (usize, super::RowKind, f64)> + '_ {
        use super::RowKind::{Acceleration, Velocity};
        let joints = robot.active_joints();
        let speed = joints.into_iter().map(|j| (j, Velocity, robot.links[j].velocity_limit.powi(2)));
        let accel = joints.into_iter().map(|j| (j, Acceleration, robot.links[j].acceleration_limit));
        speed.chain(accel).filter(|r| r.2.is_finite())
    }

    /// Writes the arm's rows from `first` on, its q′ = `dq` and q″ = `ddq` at the node;
    /// returns the next free row.
    pub fn write(robot: &Robot, dq: &JVec, ddq: &JVec, rows: &mut NodeRows, first: usize) -> usize {
        let mut row = first;
        for (j, kind, _) in Self::limits(robot) {
            let abc = match kind {
                super::RowKind::Velocity => [0.0, dq[j] * dq[j], 0.0],
                _ => [dq[j], ddq[j], 0.0],
            };
            rows.set(row, abc, std::iter::repeat(0.0));
            row += 1;
        }
        row
    }
}

/// The path's unit tangent at node i of `points`: P′/|P′|; where the path stops
/// (P′ = 0: a fold's bracket, an end or a corner eased to rest, where ṡ need not be
/// 0) its limit on the side the node belongs to, the side whose neighbour moves:
/// ±P″/|P″| signed as that neighbour's P′ (a fixed direction there broke the
/// acceleration rows' continuity with the side's, and the phase plane stalled).
fn tangent(points: &[super::PathPoint], i: usize) -> Vec3 {
    let p = &points[i];
    let speed = p.dpos.norm();
    if speed > 0.0 {
        return p.dpos / speed;
    }
    let moving = |j: Option<usize>| j.and_then(|j| points.get(j)).filter(|q| q.dpos.norm() > 0.0);
    let Some(side) = moving(i.checked_sub(1)).or_else(|| moving(Some(i + 1))) else { return Vec3::x() };
    let curve = p.ddpos.norm();
    if curve > 0.0 { p.ddpos * (p.ddpos.dot(&side.dpos).signum() / curve) } else { side.dpos / side.dpos.norm() }
}

/// The object's speed |ṗ| = |P′|·ṡ (a row |P′|²·x within v²), angular speed
/// |ω| = |Ω|·ṡ (|Ω|²·x within w²) and acceleration (the polygon of
/// [`super::object::ACCELERATION_SIDES`] rows on (a_t, a_n)), at the path point `p`.
pub(crate) struct ObjectRows;

impl ObjectRows {
    /// The rows of `limits`, in order: (kind, index, the row's bound).
    pub fn limits(limits: &super::ObjectLimits) -> impl Iterator<Item = (super::RowKind, usize, f64)> {
        use super::RowKind::{ObjectAcceleration, ObjectAngularSpeed, ObjectSpeed};
        let (sides, inscribed) = (super::object::ACCELERATION_SIDES, super::object::acceleration_inscribed());
        let speed = limits.speed.map(|v| (ObjectSpeed, 1, v * v));
        let angular = limits.angular_speed.map(|w| (ObjectAngularSpeed, 1, w * w));
        let accel = limits
            .acceleration
            .into_iter()
            .flat_map(move |a| (0..sides).map(move |k| (ObjectAcceleration, k + 1, a * inscribed)));
        speed.into_iter().chain(angular).chain(accel)
    }

    /// Writes node i's rows (the path's nodes `points`) from `first` on; returns the
    /// next free row.
    pub fn write(
        limits: &super::ObjectLimits,
        points: &[super::PathPoint],
        i: usize,
        rows: &mut NodeRows,
        first: usize,
    ) -> usize {
        let mut row = first;
        let p = &points[i];
        let speed = p.dpos.norm();
        let t = tangent(points, i);
        let along = p.ddpos.dot(&t);
        let normal = (p.ddpos - t * along).norm();
        let sides = super::object::ACCELERATION_SIDES;
        for (kind, k, _) in Self::limits(limits) {
            let abc = match kind {
                super::RowKind::ObjectSpeed => [0.0, speed * speed, 0.0],
                super::RowKind::ObjectAngularSpeed => [0.0, p.omega.norm_squared(), 0.0],
                _ => {
                    let phi = (k as f64 - 0.5) * std::f64::consts::PI / sides as f64;
                    let (sn, cs) = phi.sin_cos();
                    [cs * speed, cs * along + sn * normal, 0.0]
                }
            };
            rows.set(row, abc, std::iter::repeat(0.0));
            row += 1;
        }
        row
    }
}
