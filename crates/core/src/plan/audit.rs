//! The final audit: before a plan is reported or written, its own outputs must pass
//! what a reader would check. Every output finite; q, q̇, q̈ integrating into each
//! other between instants; and at fewer instants, everything re-evaluated from first
//! principles by [`Task::evaluate`] (inverse kinematics on the full chain, one
//! Newton–Euler pass with the actual rates, the object's actual wrench), sharing no
//! coefficient with the plan: the arms on the object's path, the written q̇ and τ
//! equal to the re-evaluated ones, every torque, grasp force, joint speed and joint
//! acceleration within its limit,
//! and the grasp wrenches balancing the object's Newton–Euler equations. A plan
//! that fails is an error ([`PlanError::Audit`]), never a success with a note.

use super::{Plan, PlanError};
use crate::math::{Vec3, all_finite, human};
use crate::task::{ArmState, Evaluator, PathPoint, RowKind, Task};

/// Excess over a limit, and gap between written and re-evaluated torque, allowed
/// per limit (the phase plane meets its limits to ~1e-8, the first-order
/// reachability solver at its grid points, ≤ 1e-4 between them).
pub const TOLERANCE: f64 = 2e-4;

/// Instants checked for self-consistency (cheap), and re-evaluated (≈ 10 µs each).
pub const CONSISTENCY_INSTANTS: usize = 1024;
pub const REEVALUATED_INSTANTS: usize = 48;

/// Written q against the re-evaluated (IK) one [rad].
const Q_TOLERANCE: f64 = 1e-5;

/// The likely cause of an audit failure, which also says whether a finer grid can
/// mend it: the planner then halves the grid there and plans again; any other
/// failure is final.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AuditHint {
    /// The values part from first principles, or do not integrate: a grid too coarse
    /// there (a finer one can mend it).
    Grid,
    /// An output beyond floating-point range (no grid mends it).
    OutOfRange,
}

impl std::fmt::Display for AuditHint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AuditHint::Grid => "the grid may not resolve the task there",
            AuditHint::OutOfRange => {
                "numbers beyond floating-point range: is a mass, inertia or limit far out of any physical scale?"
            }
        })
    }
}

impl Plan {
    /// The audit at `REEVALUATED_INSTANTS` and `CONSISTENCY_INSTANTS` equally spaced
    /// instants from 0 to T (see the module doc).
    pub fn audit(&self) -> Result<(), PlanError> {
        let t_end = self.duration();
        let at = |n: usize| (0..=n).map(move |k| t_end * k as f64 / n as f64);
        let times: Vec<f64> = at(CONSISTENCY_INSTANTS).collect();
        let values = self.outputs_at(&times);
        let n = self.layout().len();
        self.audit_ends(&values[..n], &values[values.len() - n..])?;
        self.audit_consistency(&times, &values)?;
        let ev = self.evaluator()?;
        for t in at(REEVALUATED_INSTANTS) {
            self.audit_instant(&ev, t)?;
        }
        Ok(())
    }

    /// The audit of the instants `times` (ascending) a file is about to be written
    /// at: all of them for consistency, at most `most` of them re-evaluated. Returns
    /// the outputs audited ([`Plan::outputs_at`]), for the file to write.
    pub fn audit_samples(&self, times: &[f64], most: usize) -> Result<Vec<f64>, PlanError> {
        let rows = self.outputs_at(times);
        self.audit_consistency(times, &rows)?;
        let ev = self.evaluator()?;
        let step = times.len().div_ceil(most.max(1)).max(1);
        for (k, &t) in times.iter().enumerate() {
            if k % step == 0 || k + 1 == times.len() {
                self.audit_instant(&ev, t)?;
            }
        }
        Ok(rows)
    }

    /// The task's evaluator for the re-evaluated instants.
    fn evaluator(&self) -> Result<Evaluator<'_>, PlanError> {
        let t = self.duration();
        self.task
            .evaluator()
            .map_err(|e| self.fail(t, self.task.s_start, format!("its motion cannot be re-evaluated: {e}")))
    }

    /// How far the written s may miss where it should be: rounding at the path's scale.
    fn s_slack(&self) -> f64 {
        1e-9 * (1.0 + self.task.s_start.abs().max(self.task.s_end.abs()))
    }

    fn fail(&self, t: f64, s: f64, what: String) -> PlanError {
        PlanError::Audit { t, s, what, hint: AuditHint::Grid }
    }

    /// The motion runs the whole path and leaves and reaches its ends as the task says:
    /// at t = 0 and T (outputs `first` and `last`) it is at s_start and s_end, and each
    /// joint moves at q′·ṡ with the task's ṡ there (at a rest end every joint is still;
    /// at a fold, where q′ = 0, whatever ṡ the profile has).
    fn audit_ends(&self, first: &[f64], last: &[f64]) -> Result<(), PlanError> {
        let (task, layout) = (&self.task, self.layout());
        let ends = [
            (0.0, first, task.s_start, task.sd_start, "start"),
            (self.duration(), last, task.s_end, task.sd_end, "end"),
        ];
        for &(t, row, want, _, which) in &ends {
            if !((row[0] - want).abs() <= self.s_slack()) {
                let what = format!(
                    "its motion is at s = {} at its {which}, not at the path's {which} s = {}",
                    human(row[0]),
                    human(want)
                );
                return Err(self.fail(t, row[0], what));
            }
        }
        for (t, row, s, sd, which) in ends {
            let paths = self.joint_path(s);
            for (a, arm) in task.arms.iter().enumerate() {
                for (jj, &j) in arm.robot.active_joints().iter().enumerate() {
                    let (want, got) = (paths[a].1[j] * sd, row[layout.arm(a).qd() + jj]);
                    if !((got - want).abs() <= TOLERANCE * (1e-3 + want.abs())) {
                        let what = format!(
                            "arm {} joint {}: moves at {} rad/s at the motion's {which}, where the task's ṡ = {} 1/s has it at {} rad/s",
                            a + 1,
                            j + 1,
                            human(got),
                            human(sd),
                            human(want)
                        );
                        return Err(self.fail(t, row[0], what));
                    }
                }
            }
        }
        Ok(())
    }

    /// Outputs `values` (row-major, [`Plan::outputs_at`] of `times`) finite, and each
    /// arm's q, q̇, q̈ consistent between consecutive instants: Δq = ∫q̇ (trapezoid) and
    /// |Δq̇| = |∫q̈| within what q̈ at and around them allows.
    fn audit_consistency(&self, times: &[f64], values: &[f64]) -> Result<(), PlanError> {
        let layout = self.layout();
        let n = layout.len();
        let rows: Vec<&[f64]> = values.chunks_exact(n.max(1)).collect();
        // Which entry is not finite is looked for only when one is not.
        if !all_finite(values) {
            for (row, &t) in rows.iter().zip(times) {
                if let Some(k) = row.iter().position(|v| !v.is_finite()) {
                    let what = format!("{} is {}", layout.columns()[k].name, human(row[k]));
                    return Err(PlanError::Audit { t, s: row[0], what, hint: AuditHint::OutOfRange });
                }
            }
        }
        // A joint's first step where columns (q, qd, qdd) do not integrate, and the
        // largest |q̈| around it; each column gathered once, the steps read them in order.
        let column = |c: usize| -> Vec<f64> { rows.iter().map(|r| r[c]).collect() };
        // The largest |value| of column c around each step k, rows k − 1 to k + 2 (a
        // switch makes q̈ and s̈ jump).
        let around = |c: usize| -> Vec<f64> {
            let abs: Vec<f64> = rows.iter().map(|r| r[c].abs()).collect();
            let last = abs.len().saturating_sub(1);
            (0..times.len().saturating_sub(1))
                .map(|k| abs[k.saturating_sub(1)].max(abs[k]).max(abs[k + 1]).max(abs[(k + 2).min(last)]))
                .collect()
        };
        let first_gap = |(q, qd, qdd): (usize, usize, usize)| {
            let (pos, vel, acc_around) = (column(q), column(qd), around(qdd));
            (0..times.len().saturating_sub(1)).find_map(|k| {
                let ((ra, rb), acc) = (((pos[k], vel[k]), (pos[k + 1], vel[k + 1])), acc_around[k]);
                let fits = integrate(ra, rb, times[k + 1] - times[k], acc)
                    || integrate_finer(
                        &|t| self.outputs_at(&[t]),
                        (times[k], rows[k]),
                        (times[k + 1], rows[k + 1]),
                        (q, qd, qdd),
                        FINER_DEPTH,
                    );
                (!fits).then_some((k, ra, rb, acc))
            })
        };
        // The path parameter first: s moves on as ṡ integrates (trapezoid), or the
        // motion skips part of the path. ṡ itself may jump (at a fold, at rest whatever
        // ṡ is), which moves the trapezoid by up to τ·|Δṡ|/2.
        let slack = self.s_slack();
        for (k, acc) in around(2).into_iter().enumerate() {
            let (ra, rb, tau) = (rows[k], rows[k + 1], times[k + 1] - times[k]);
            let (ds, trapezoid) = (rb[0] - ra[0], 0.5 * tau * (ra[1] + rb[1]));
            let allowed = slack + 1e-3 * tau * ra[1].max(rb[1]) + tau * tau * acc + 0.5 * tau * (rb[1] - ra[1]).abs();
            if !(ds >= -slack && (ds - trapezoid).abs() <= allowed) {
                let what = format!(
                    "s moves by {} between t = {} s and {} s, where ṡ from {} to {} 1/s moves it by {}: the motion skips part of the path",
                    human(ds),
                    human(times[k]),
                    human(times[k + 1]),
                    human(ra[1]),
                    human(rb[1]),
                    human(trapezoid)
                );
                return Err(self.fail(times[k], ra[0], what));
            }
        }
        for (a, arm) in self.task.arms.iter().enumerate() {
            let cols = layout.arm(a);
            for (jj, &j) in arm.robot.active_joints().iter().enumerate() {
                if let Some((k, ra, rb, acc)) = first_gap((cols.q + jj, cols.qd() + jj, cols.qdd() + jj)) {
                    let what = format!(
                        "arm {} joint {}: q, q̇ and q̈ do not integrate into each other between t = {} s and {} s (q changes by {} rad, q̇ from {} to {} rad/s, |q̈| ≤ {} rad/s²)",
                        a + 1,
                        j + 1,
                        human(times[k]),
                        human(times[k + 1]),
                        human(rb.0 - ra.0),
                        human(ra.1),
                        human(rb.1),
                        human(acc)
                    );
                    return Err(self.fail(times[k], rows[k][0], what));
                }
            }
        }
        Ok(())
    }

    /// One instant re-evaluated from first principles.
    fn audit_instant(&self, ev: &Evaluator, t: f64) -> Result<(), PlanError> {
        let task: &Task = &self.task;
        let smp = self.sample(t);
        let (s, sd, sdd) = (smp.s, smp.sd, smp.sdd);
        let guess: Vec<_> = self.joint_path(s).iter().map(|j| j.0).collect();
        let lambda = self.internal_forces(s, sd, sdd);
        let states = ev
            .evaluate(s, sd, sdd, &guess, &lambda)
            .map_err(|e| self.fail(t, s, format!("its motion cannot be re-evaluated: {e}")))?;
        let mut row = 0;
        for (a, arm) in task.arms.iter().enumerate() {
            let out = &smp.arms[a];
            for (jj, j) in arm.robot.active_joints().into_iter().enumerate() {
                let st = &states[a];
                let label = &self.dynamics.labels[row];
                let lim = label.limit;
                if (out.q[jj] - st.q[j]).abs() > Q_TOLERANCE {
                    return Err(self.fail(
                        t,
                        s,
                        format!(
                            "{label} is written at {} rad, but the object's path puts it at {} rad",
                            human(out.q[jj]),
                            human(st.q[j])
                        ),
                    ));
                }
                if (out.qd[jj] - st.qd[j]).abs() > TOLERANCE * (1e-3 + st.qd.amax()) {
                    return Err(self.fail(
                        t,
                        s,
                        format!(
                            "{label} is written moving at {} rad/s, but the path's motion moves it at {} rad/s",
                            human(out.qd[jj]),
                            human(st.qd[j])
                        ),
                    ));
                }
                // At rest (ṡ = 0, or q̇_j written as exactly 0: a fold) friction is
                // static: anywhere within the Coulomb values, so the written torque may
                // differ from the re-evaluated one without Coulomb friction (at a fold
                // the path's velocity is zero only to rounding: the re-evaluation may
                // see a q̇ of 1e-16 and add it) by up to those, and is the one that
                // must be within the limit.
                let at_rest = task.friction && (sd <= 0.0 || out.qd[jj] == 0.0);
                let (pos, neg, tau) = if at_rest {
                    let (pos, neg) = self.dynamics.coulomb(row);
                    (pos, neg, st.tau[j] - arm.robot.links[j].coulomb(st.qd[j]))
                } else {
                    (0.0, 0.0, st.tau[j])
                };
                let need = out.tau[jj].clamp(tau + neg.min(pos), tau + neg.max(pos));
                if need.abs() > lim * (1.0 + TOLERANCE) {
                    return Err(self.fail(
                        t,
                        s,
                        format!(
                            "{label} needs {} N m (re-evaluated from the motion), beyond its limit of {} N m",
                            human(need),
                            human(lim)
                        ),
                    ));
                }
                if (out.tau[jj] - need).abs() > TOLERANCE * lim {
                    return Err(self.fail(
                        t,
                        s,
                        format!(
                            "{label}'s torque is written as {} N m, but the motion needs {} N m",
                            human(out.tau[jj]),
                            human(need)
                        ),
                    ));
                }
                row += 1;
            }
        }
        self.audit_rates(t, s, &smp, &states)?;
        // The object on its path, and moved by what the arms apply (Newton–Euler).
        let p = task.path.eval(s).map_err(|e| self.fail(t, s, format!("the path fails there: {e}")))?;
        self.audit_object_motion(t, s, &p, sd, sdd)?;
        let obj = Vec3::from(smp.object);
        if (obj - p.pos).norm() > 1e-6 * (1.0 + p.pos.norm()) {
            return Err(self.fail(
                t,
                s,
                format!(
                    "the object is written at {:?} m, off its path at {:?} m",
                    smp.object,
                    [p.pos.x, p.pos.y, p.pos.z]
                ),
            ));
        }
        let need = task.object_wrench(&p, sd, sdd);
        let (need_f, need_n) = (need.fixed_rows::<3>(0).into_owned(), need.fixed_rows::<3>(3).into_owned());
        let (mut f, mut n) = (Vec3::zeros(), Vec3::zeros());
        for (a, arm) in task.arms.iter().enumerate() {
            let wr = &smp.arms[a].wrench;
            let fa = Vec3::new(wr[0], wr[1], wr[2]);
            f += fa;
            n += (p.rot * arm.grasp.position()).cross(&fa) + Vec3::new(wr[3], wr[4], wr[5]);
        }
        let scale = 1.0 + need_f.norm() + need_n.norm();
        if (f - need_f).norm() + (n - need_n).norm() > TOLERANCE * scale {
            return Err(self.fail(
                t,
                s,
                format!(
                    "the grasp wrenches do not move the object as its path needs (off by {} N)",
                    human((f - need_f).norm() + (n - need_n).norm())
                ),
            ));
        }
        for l in self.dynamics.labels.iter().filter(|l| l.kind == RowKind::GraspForce) {
            let wr = &smp.arms[l.arm - 1].wrench;
            let local = p.rot.transpose() * Vec3::new(wr[0], wr[1], wr[2]);
            if local[l.joint - 1].abs() > l.limit * (1.0 + TOLERANCE) {
                return Err(self.fail(
                    t,
                    s,
                    format!("{l} is {} N, beyond its limit of {} N", human(local[l.joint - 1]), human(l.limit)),
                ));
            }
        }
        Ok(())
    }

    /// Every joint speed and acceleration limit at one instant, on both the written
    /// q̇, q̈ and the ones re-evaluated from the path's motion (`states`).
    fn audit_rates(&self, t: f64, s: f64, smp: &super::PlanSample, states: &[ArmState]) -> Result<(), PlanError> {
        for l in &self.dynamics.labels {
            let (written, evaluated) = match l.kind {
                RowKind::Velocity => (&smp.arms[l.arm - 1].qd, &states[l.arm - 1].qd),
                RowKind::Acceleration => (&smp.arms[l.arm - 1].qdd, &states[l.arm - 1].qdd),
                _ => continue,
            };
            let j = l.joint - 1;
            // The written columns are the moving joints in chain order.
            let column = self.task.arms[l.arm - 1].robot.active_joints().iter().position(|&k| k == j);
            let written = column.map_or(0.0, |c| written[c]);
            let lim = l.physical_limit();
            for (v, how) in [(written, "is written as"), (evaluated[j], "re-evaluated from the motion is")] {
                if v.abs() > lim * (1.0 + TOLERANCE) {
                    let (what, unit) = (l.to_string(), l.unit());
                    return Err(self.fail(
                        t,
                        s,
                        format!("{what} {how} {} {unit}, beyond its limit of {} {unit}", human(v), human(lim)),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The object's speed, angular speed and acceleration at one instant, from the
    /// path point `p` itself (the true norms: the plan met the acceleration on a polygon inside).
    fn audit_object_motion(&self, t: f64, s: f64, p: &PathPoint, sd: f64, sdd: f64) -> Result<(), PlanError> {
        let lim = &self.task.object_limits;
        let checks = [
            ("speed", "m/s", lim.speed, p.dpos.norm() * sd),
            ("angular speed", "rad/s", lim.angular_speed, p.omega.norm() * sd),
            ("acceleration", "m/s²", lim.acceleration, (p.dpos * sdd + p.ddpos * sd * sd).norm()),
        ];
        for (what, unit, limit, v) in checks {
            if let Some(limit) = limit
                && v > limit * (1.0 + TOLERANCE)
            {
                let what =
                    format!("the object's {what} is {} {unit}, beyond its limit of {} {unit}", human(v), human(limit));
                return Err(self.fail(t, s, what));
            }
        }
        Ok(())
    }
}

/// Most halvings of a step whose q, q̇ and q̈ do not integrate before the audit refuses
/// it (a 1024th of the step).
const FINER_DEPTH: usize = 10;

/// Whether the step from (ta, ra) to (tb, rb) integrates when split in halves (the
/// outputs at its midpoint from `rows_at`), each half directly or split again, `depth`
/// times at most: a short burst of q̈ between the samples (hard braking just before a
/// joint reversal, say) shows there, while a jump of q̇ stays whatever the step.
fn integrate_finer(
    rows_at: &dyn Fn(f64) -> Vec<f64>,
    (ta, ra): (f64, &[f64]),
    (tb, rb): (f64, &[f64]),
    cols: (usize, usize, usize),
    depth: usize,
) -> bool {
    if depth == 0 {
        return false;
    }
    let tm = 0.5 * (ta + tb);
    let rm = rows_at(tm);
    let (q, qd, qdd) = cols;
    [((ta, ra), (tm, &rm[..])), ((tm, &rm[..]), (tb, rb))].into_iter().all(|((t0, r0), (t1, r1))| {
        let acc = r0[qdd].abs().max(r1[qdd].abs());
        integrate((r0[q], r0[qd]), (r1[q], r1[qd]), t1 - t0, acc)
            || integrate_finer(rows_at, (t0, r0), (t1, r1), cols, depth - 1)
    })
}

/// Δq = ∫q̇ (trapezoid) and |Δq̇| = |∫q̈| for one joint from (q, q̇) `a` to `b`, `tau`
/// apart, within what `acc` (the largest |q̈| around) allows.
#[inline]
fn integrate(a: (f64, f64), b: (f64, f64), tau: f64, acc: f64) -> bool {
    let speed = a.1.abs().max(b.1.abs());
    let pos_err = (b.0 - a.0 - 0.5 * tau * (a.1 + b.1)).abs();
    let pos_ok = pos_err <= 1e-9 + 1e-3 * tau * speed + tau * tau * acc;
    let vel_ok = (b.1 - a.1).abs() <= 1e-9 + 1e-3 * speed + 4.0 * tau * acc;
    pos_ok && vel_ok
}

#[cfg(test)]
mod consistency {
    use super::*;

    /// A joint braking hard for 0.2 ms at t = 0.5 ms: q̇ falls from 1 to 0.9 rad/s by a
    /// q̈ of −500 rad/s² that no sample 0.8 ms apart sees; or q̇ jumping at that instant.
    fn motion(jump: bool) -> impl Fn(f64) -> Vec<f64> {
        move |t: f64| {
            let (t0, w, dv) = (0.5e-3, 0.2e-3, -0.1);
            if jump {
                let v = if t < t0 { 1.0 } else { 1.0 + dv };
                return vec![t + dv * (t - t0).max(0.0), v, 0.0];
            }
            // q̇ = 1 + dv·ramp over [t0, t0 + w], q̈ = dv / w there.
            let r = ((t - t0) / w).clamp(0.0, 1.0);
            let q = t + dv
                * (if t < t0 {
                    0.0
                } else if t < t0 + w {
                    0.5 * w * r * r
                } else {
                    t - t0 - 0.5 * w
                });
            vec![q, 1.0 + dv * r, if (t0..t0 + w).contains(&t) { dv / w } else { 0.0 }]
        }
    }

    #[test]
    fn a_burst_between_samples_integrates_and_a_jump_does_not() {
        for (jump, ok) in [(false, true), (true, false)] {
            let f = motion(jump);
            let (a, b) = (f(0.0), f(0.8e-3));
            assert!(
                !integrate((a[0], a[1]), (b[0], b[1]), 0.8e-3, 0.0),
                "the samples alone must not tell (jump {jump})"
            );
            let finer = integrate_finer(&f, (0.0, &a), (0.8e-3, &b), (0, 1, 2), FINER_DEPTH);
            assert_eq!(finer, ok, "jump {jump}");
        }
    }
}

#[cfg(test)]
mod outputs {
    use crate::plan::{PlanError, PlanOptions, plan};

    /// The reference plan's own outputs at `n + 1` instants, and the instants.
    fn reference(n: usize) -> (crate::Plan, Vec<f64>, Vec<f64>) {
        let p = plan(&crate::task::reference::paper1989(), &PlanOptions::default()).unwrap();
        let times: Vec<f64> = (0..=n).map(|k| p.duration() * k as f64 / n as f64).collect();
        let values = p.outputs_at(&times);
        (p, times, values)
    }

    fn what(e: PlanError) -> (f64, String) {
        match e {
            PlanError::Audit { t, what, .. } => (t, what),
            e => panic!("not an audit error: {e}"),
        }
    }

    #[test]
    fn a_written_position_off_its_motion_is_named_by_arm_joint_and_time() {
        let (p, times, mut values) = reference(256);
        p.audit_consistency(&times, &values).unwrap();
        let (n, cols) = (p.layout().len(), p.layout().arm(1));
        // Arm 2's third moving joint 1 mrad off at instant 100: both steps at it fail.
        let joint = p.task.arms[1].robot.active_joints()[2];
        values[100 * n + cols.q + 2] += 1e-3;
        let (t, what) = what(p.audit_consistency(&times, &values).unwrap_err());
        assert_eq!(t, times[99], "the first step that does not integrate");
        assert!(what.starts_with(&format!("arm 2 joint {}: q, q̇ and q̈ do not integrate", joint + 1)), "{what}");
    }

    #[test]
    fn a_jump_of_s_is_named_and_a_motion_short_of_the_path_end_refused() {
        let (p, times, mut values) = reference(256);
        let n = p.layout().len();
        // s 1e-3 ahead at instant 40: the motion would skip a thousandth of the path.
        values[40 * n] += 1e-3;
        let (t, msg) = what(p.audit_consistency(&times, &values).unwrap_err());
        assert_eq!(t, times[39]);
        assert!(msg.starts_with("s moves by "), "{msg}");
        assert!(msg.ends_with("the motion skips part of the path"), "{msg}");
        // The plan itself, against a task that runs on past where its motion ends.
        let mut p = p;
        p.audit().unwrap();
        p.task.s_end = 1.001;
        let (t, msg) = what(p.audit().unwrap_err());
        assert_eq!(t, p.duration());
        assert_eq!(msg, "its motion is at s = 1 at its end, not at the path's end s = 1.001");
    }

    #[test]
    fn a_motion_that_does_not_leave_or_reach_rest_is_named_by_arm_joint_and_end() {
        let (mut p, times, values) = reference(64);
        let n = p.layout().len();
        let (first, last) = (&values[..n], &values[64 * n..]);
        p.audit_ends(first, last).unwrap();
        // Arm 1's first joint already moving at t = 0 (a ṡ that jumped from rest).
        let mut moving = first.to_vec();
        moving[p.layout().arm(0).qd()] = 0.5;
        let (t, msg) = what(p.audit_ends(&moving, last).unwrap_err());
        assert_eq!(t, 0.0);
        assert_eq!(
            msg,
            "arm 1 joint 1: moves at 0.5 rad/s at the motion's start, where the task's ṡ = 0 1/s has it at 0 rad/s"
        );
        // The plan against a task that asks for ṡ = 1 at the end: its arms come to rest.
        p.task.sd_end = 1.0;
        let (t, msg) = what(p.audit_ends(first, last).unwrap_err());
        assert_eq!(t, times[64]);
        assert!(msg.contains("rad/s at the motion's end, where the task's ṡ = 1 1/s has it at"), "{msg}");
    }

    #[test]
    fn a_non_finite_output_is_named_by_its_column_wherever_it_is() {
        let (p, times, values) = reference(64);
        let n = p.layout().len();
        for (row, col) in [(0, 0), (17, n - 1), (64, 5), (30, n / 2)] {
            for bad in [f64::NAN, f64::INFINITY] {
                let mut v = values.clone();
                v[row * n + col] = bad;
                let (t, what) = what(p.audit_consistency(&times, &v).unwrap_err());
                assert_eq!(t, times[row]);
                assert_eq!(what, format!("{} is {}", p.layout().columns()[col].name, crate::math::human(bad)));
            }
        }
    }
}
