//! Audits a finished plan from first principles: every joint torque re-evaluated by
//! `Task::evaluate` (IK, Jacobians, one Newton–Euler pass, the object's wrench split
//! by W⁺ plus the plan's internal forces), and the grasp wrenches the plan reports
//! checked against Newton–Euler for the object itself.

use cotopp::plan::Plan;
use cotopp::task::RowKind;

#[derive(Debug, Default)]
pub struct Audit {
    /// Worst re-evaluated |τ|/τmax.
    pub worst: f64,
    /// Where: (t, s).
    pub worst_at: (f64, f64),
    /// Fraction of instants with some joint within 1e-3 of its limit.
    pub bang: f64,
    /// Worst gap between the plan's own torque and the re-evaluation, per limit.
    pub gap: f64,
    /// Worst residual of Σ grasp wrenches vs the object's m(p̈ − g), Dω̇ + ω×Dω [N, N m].
    pub newton: f64,
    /// Worst grasp-force component (object frame) per its limit (0 without limits).
    pub grasp: f64,
    /// Worst re-evaluated joint |q̇|/v or |q̈|/a over the links' own limits (0 without).
    pub rates: f64,
    /// Worst object |ṗ|/v, |ω|/w or |p̈|/a over the task's limits (0 without).
    pub object: f64,
}

/// Samples `m + 1` equally spaced instants of `p`.
pub fn audit(p: &Plan, m: usize) -> Audit {
    let task = &p.task;
    let mut out = Audit::default();
    let mut saturated = 0;
    for i in 0..=m {
        let t = p.duration() * i as f64 / m as f64;
        let smp = p.sample(t);
        let guess: Vec<_> = p.joint_path(smp.s).iter().map(|j| j.0).collect();
        let lambda = p.internal_forces(smp.s, smp.sd, smp.sdd);
        let states = task.evaluate(smp.s, smp.sd, smp.sdd, &guess, &lambda).unwrap();
        let mut any = false;
        let mut row = 0;
        for (a, arm) in task.arms.iter().enumerate() {
            for (jj, j) in arm.robot.active_joints().into_iter().enumerate() {
                let lim = p.labels()[row].limit;
                // At rest (ṡ = 0, or q̇_j = 0 at a fold) friction is static, anywhere
                // between the Coulomb values: the re-evaluated torque without Coulomb
                // friction plus that set, and the one nearest the written is what the
                // written must match and keep within the limit.
                let l = &arm.robot.links[j];
                let at_rest = task.friction && (smp.sd == 0.0 || smp.arms[a].qd[jj] == 0.0);
                let (neg, pos) = if at_rest { (l.coulomb(-1.0), l.coulomb(1.0)) } else { (0.0, 0.0) };
                let rigid = states[a].tau[j] - if at_rest { l.coulomb(states[a].qd[j]) } else { 0.0 };
                let tau = smp.arms[a].tau[jj].clamp(rigid + neg.min(pos), rigid + neg.max(pos));
                if tau.abs() / lim > out.worst {
                    out.worst = tau.abs() / lim;
                    out.worst_at = (t, smp.s);
                }
                any |= tau.abs() >= lim * (1.0 - 1e-3);
                out.gap = out.gap.max((smp.arms[a].tau[jj] - tau).abs() / lim);
                row += 1;
            }
        }
        for (arm, st) in task.arms.iter().zip(&states) {
            for j in arm.robot.active_joints() {
                let l = &arm.robot.links[j];
                out.rates =
                    out.rates.max(st.qd[j].abs() / l.velocity_limit).max(st.qdd[j].abs() / l.acceleration_limit);
            }
        }
        saturated += usize::from(any);
        // Newton–Euler for the object, from the path alone.
        let pp = task.path.eval(smp.s).unwrap();
        let acc = pp.dpos * smp.sdd + pp.ddpos * smp.sd * smp.sd;
        let w = pp.omega * smp.sd;
        let wd = pp.omega * smp.sdd + pp.domega * smp.sd * smp.sd;
        let d_w = pp.rot * task.object.inertia * pp.rot.transpose();
        let need_f = (acc - task.gravity) * task.object.mass;
        let need_n = d_w * wd + w.cross(&(d_w * w));
        let (mut f, mut n) = (cotopp::math::Vec3::zeros(), cotopp::math::Vec3::zeros());
        for (a, arm) in task.arms.iter().enumerate() {
            let wr = &smp.arms[a].wrench;
            let fa = cotopp::math::Vec3::new(wr[0], wr[1], wr[2]);
            let r = pp.rot * arm.grasp.position();
            f += fa;
            n += r.cross(&fa) + cotopp::math::Vec3::new(wr[3], wr[4], wr[5]);
        }
        out.newton = out.newton.max((f - need_f).norm()).max((n - need_n).norm());
        let ol = &task.object_limits;
        for (v, lim) in
            [(pp.dpos.norm() * smp.sd, ol.speed), (w.norm(), ol.angular_speed), (acc.norm(), ol.acceleration)]
        {
            if let Some(lim) = lim {
                out.object = out.object.max(v / lim);
            }
        }
        for l in p.labels().iter().filter(|l| l.kind == RowKind::GraspForce) {
            let wr = &smp.arms[l.arm - 1].wrench;
            let local = pp.rot.transpose() * cotopp::math::Vec3::new(wr[0], wr[1], wr[2]);
            out.grasp = out.grasp.max(local[l.joint - 1].abs() / l.limit);
        }
    }
    out.bang = saturated as f64 / (m + 1) as f64;
    out
}
