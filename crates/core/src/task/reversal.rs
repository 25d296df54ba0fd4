//! Joint reversals. Where a joint with Coulomb friction changes direction (q'_j(s)
//! changes sign) its friction torque jumps from one sign to the other: c is
//! discontinuous there, and no interpolation across the jump is right on either
//! side. Each reversal is located on the arm's own joint path (q'_j by inverse
//! kinematics between the nodes) and bracketed by two nodes [`BRACKET`] of the grid
//! step apart, like a curvature break of the path: each node carries the friction of
//! its side, the solver's stencils stay on their side, and the profile meets the
//! limits of both sides there. At the reversal itself q̇_j = 0 and static friction
//! takes any value between the two, so nothing else is asked of it.

use super::cooperative::{PathDynamics, Task, arm_target};
use super::path_check::BRACKET;
use crate::math::bracketed_root;
use crate::robot::ik::{self, IkData, IkOptions};

/// The brackets (l, r) of every joint reversal of `d` that is not bracketed yet:
/// the sign of q'_j differs between two nodes that are not a break's bracket. Roots
/// closer than a bracket share one. None located (IK fails between the nodes): none
/// returned for it, and the rows keep their conservative form there
/// ([`super::rows::FrictionRows::coulomb`]).
pub(crate) fn unbracketed(task: &Task, d: &PathDynamics) -> Vec<(f64, f64)> {
    let s = &d.s;
    let n = s.len();
    let mut roots: Vec<(f64, usize)> = Vec::new();
    let mut data = IkData::default();
    for (a, arm) in task.arms.iter().enumerate() {
        let chain = arm.chain();
        let jp = &d.joints[a];
        for j in arm.robot.active_joints() {
            let l = &arm.robot.links[j];
            if l.coulomb(1.0) == 0.0 && l.coulomb(-1.0) == 0.0 {
                continue;
            }
            for i in 0..n - 1 {
                let (v0, v1) = (jp.dq[i][j], jp.dq[i + 1][j]);
                if !(v0 * v1 < 0.0) || d.constraints.is_break(i) {
                    continue;
                }
                // q'_j between the nodes, by IK from node i's Taylor prediction.
                let mut rate = |x: f64| -> Option<f64> {
                    let h = x - s[i];
                    let guess = jp.q[i] + jp.dq[i] * h + jp.ddq[i] * (0.5 * h * h);
                    let tg = arm_target(&arm.grasp, &task.path.eval(x).ok()?);
                    ik::solve_in(&chain, &tg.target, &guess, &IkOptions::default(), &mut data).ok()?;
                    Some(data.solve.solve(&tg.dx)[j])
                };
                let tol = (s[i + 1] - s[i]) * 2f64.powi(-44);
                if let Some(r) = bracketed_root(&mut rate, (s[i], v0), (s[i + 1], v1), tol) {
                    roots.push((r, i));
                }
            }
        }
    }
    roots.sort_by(|p, q| p.0.total_cmp(&q.0));
    let known = d.break_brackets();
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (r, i) in roots {
        let e = BRACKET * (s[i + 1] - s[i]);
        let (l, h) = (r - e, r + e);
        // Not at the ends of the path (there the rest end's one-sided limit rules), nor
        // on a curvature break's bracket (the rows stay conservative there).
        if l <= s[0] || h >= s[n - 1] || known.iter().any(|&(kl, kr)| l < kr + e && h > kl - e) {
            continue;
        }
        match out.last_mut() {
            Some(last) if l <= last.1 + e => last.1 = last.1.max(h),
            _ => out.push((l, h)),
        }
    }
    out
}

/// The grid `s` with each bracket's ends as nodes and no node strictly inside one.
pub(crate) fn with_brackets(s: &[f64], brackets: &[(f64, f64)]) -> Vec<f64> {
    let inside = |x: f64| brackets.iter().any(|&(l, r)| x > l && x < r);
    let mut out: Vec<f64> = s.iter().copied().filter(|&x| !inside(x)).collect();
    out.extend(brackets.iter().flat_map(|&(l, r)| [l, r]));
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brackets_become_nodes_and_empty_their_inside() {
        let s = [0.0, 0.1, 0.2, 0.3];
        let g = with_brackets(&s, &[(0.099, 0.1001), (0.25, 0.2500001)]);
        assert_eq!(g, vec![0.0, 0.099, 0.1001, 0.2, 0.25, 0.2500001, 0.3]);
    }
}
