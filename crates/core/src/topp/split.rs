//! Rest points inside the path, for the phase plane. A break's bracket whose two
//! nodes are both folds (every coefficient of s̈ zero: the path's velocity vanishes
//! and the object stops there whatever ṡ is; `task::fold`) splits the path. Across
//! it the coefficients may jump — the Coulomb friction of every joint reversing at
//! once where the object goes back the way it came — so neither side's limits hold
//! on the other, and ṡ may jump at the fold (the object is at rest there; only its
//! acceleration P″·ṡ² jumps, as the friction does). The time-optimal profile is the
//! two sides' own rest-to-rest profiles joined: each side is solved alone, its fold
//! end passed at its own MVC (the phase plane's fold ends, [`super::phase_plane`]).
//! Exact with friction or without, it is also what passes a fold where the object
//! turns as well as goes back (as one node along its singular arc, its switching
//! point could be missed).

use super::{Constraints, Knot, Method, Profile, SwitchKind, SwitchPoint, ToppError};

/// The break intervals of `c` whose two nodes are folds.
fn splits(c: &Constraints) -> Vec<usize> {
    c.breaks.iter().copied().filter(|&b| c.is_fold(b) && c.is_fold(b + 1)).collect()
}

/// Solves `c` from x = `x_start` to `x_end` with the phase plane's `solve`, on each
/// side of every split on its own (from and to rest at the splits), and joins the
/// profiles.
pub(crate) fn solve(
    c: &Constraints,
    x_start: f64,
    x_end: f64,
    solve: impl Fn(&Constraints, f64, f64) -> Result<Profile, ToppError>,
) -> Result<Profile, ToppError> {
    let at = splits(c);
    if at.is_empty() {
        return solve(c, x_start, x_end);
    }
    let mut first = 0;
    let mut parts = Vec::with_capacity(at.len() + 1);
    for (p, last) in at.iter().copied().chain([c.nodes() - 1]).enumerate() {
        let x0 = if p == 0 { x_start } else { 0.0 };
        let x1 = if last == c.nodes() - 1 { x_end } else { 0.0 };
        if last < first + 2 {
            return Err(ToppError::BadInput(format!(
                "the path stops at s = {} and needs at least two grid intervals on each side",
                c.s[last.max(first)]
            )));
        }
        parts.push(solve(&c.slice(first, last), x0, x1)?);
        first = last + 1;
    }
    Ok(join(parts))
}

/// The phase-plane profiles of consecutive sides, each ending at the node before the
/// next one's first, as one: across each split (a bracket a millionth of a step wide)
/// s̈ is the mean that joins the two sides' ṡ².
fn join(parts: Vec<Profile>) -> Profile {
    let mut knots: Vec<Knot> = Vec::new();
    let (mut switches, mut mvc, mut curves, mut viscous) = (Vec::new(), Vec::new(), Vec::new(), false);
    for part in parts {
        let mut ks = part.knots.into_iter();
        if let Some(mut r) = ks.next() {
            if let Some(l) = knots.last_mut() {
                l.u_right = 0.5 * (r.x - l.x) / (r.s - l.s);
                r.u_left = l.u_right;
                switches.push(SwitchPoint {
                    s: 0.5 * (l.s + r.s),
                    sd: l.x.min(r.x).sqrt(),
                    kind: SwitchKind::Singular,
                });
            }
            knots.push(r);
        }
        knots.extend(ks);
        switches.extend(part.switches);
        mvc.extend(part.mvc);
        viscous |= matches!(part.method, Method::PhasePlane { viscous: true, .. });
        curves.extend(part.method.into_curves());
    }
    Profile { knots, switches, mvc, method: Method::PhasePlane { curves, viscous } }
}
