//! From the profile ṡ(s) to time: t at every knot, and s(t) that can be sampled
//! exactly at any t (quintic Hermite in t through s, ṡ, s̈ at the knots, so
//! s(t) is C¹ everywhere and C² inside every bang-bang arc).

use super::ToppError;
use super::profile::{Profile, hermite};
use serde::Serialize;

/// s, ṡ, s̈ at one instant.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Sample {
    /// Time \[s].
    pub t: f64,
    /// Path parameter.
    pub s: f64,
    /// ṡ \[1/s].
    pub sd: f64,
    /// s̈ \[1/s²].
    pub sdd: f64,
}

#[derive(Clone, Debug, Serialize)]
struct Segment {
    t0: f64,
    dt: f64,
    /// Polynomial coefficients of s(t0 + τ) in τ.
    c: [f64; 6],
}

/// The time-parameterised path: s(t) on [0, duration].
#[derive(Clone, Debug, Serialize)]
pub struct Trajectory {
    segments: Vec<Segment>,
    /// The travel time T \[s].
    pub duration: f64,
    s_end: f64,
    /// ṡ and s̈ at the end, exactly as the last knot has them (the last quintic
    /// evaluated at its end rounds: ṡ = 7e-18 for a rest end).
    #[serde(skip)]
    end: (f64, f64),
}

/// 8-point Gauss–Legendre nodes and weights on [0, 1].
const GL8: [(f64, f64); 8] = [
    (0.019855071751231856, 0.05061426814518813),
    (0.10166676129318664, 0.11119051722668724),
    (0.2372337950418355, 0.15685332293894363),
    (0.4082826787521751, 0.181_341_891_689_181),
    (0.591_717_321_247_825, 0.181_341_891_689_181),
    (0.7627662049581645, 0.15685332293894363),
    (0.8983332387068134, 0.11119051722668724),
    (0.9801449282487681, 0.05061426814518813),
];

/// ∫ ds/√x over one knot interval with x(s) cubic Hermite, to near machine precision:
/// pieces where x varies little get plain Gauss–Legendre; a piece that ends at rest
/// gets θ = end ∓ w², under which x ∝ w² and the 1/√x singularity cancels exactly;
/// anything between is bisected (x ≈ linear near rest, so this ends in a few levels).
fn interval_time(s0: f64, s1: f64, x0: f64, x1: f64, u0: f64, u1: f64) -> f64 {
    let h = s1 - s0;
    if u0 == u1 && (x1 - x0 - 2.0 * h * u0).abs() <= 1e-12 * (x0 + x1) {
        // Constant s̈ (a reachability stage): x is linear, the time exact.
        return 2.0 * h / (x0.max(0.0).sqrt() + x1.max(0.0).sqrt());
    }
    if x0 == 0.0 || x1 == 0.0 {
        // An end at rest: p is the distance from it, D the slope dx/dp at the other end.
        let (u_rest, x_far, d_far) = if x0 == 0.0 { (u0, x1, 2.0 * u1) } else { (u1, x0, -2.0 * u0) };
        return rest_interval_time(h, 2.0 * u_rest.abs(), x_far, d_far);
    }
    let x_at = |theta: f64| hermite(0.0, 1.0, x0, x1, 2.0 * u0 * h, 2.0 * u1 * h, theta).max(0.0);
    h * piece(&x_at, 0.0, 1.0, x0.max(0.0), x1.max(0.0), 0)
}

/// ∫ ds/√x over [0, h] from rest, with x(p) = p·g(√p) and g quadratic in σ = √p:
/// x ≈ g(0)·p at rest (the bang-bang start), matching x and dx/dp at p = h. Unlike a
/// cubic in p this also carries the p^{3/2} term that viscous friction puts into x.
/// Then dt = 2dσ/√g(σ), smooth for Gauss–Legendre.
fn rest_interval_time(h: f64, g0: f64, x_far: f64, d_far: f64) -> f64 {
    let sig1 = h.sqrt();
    let g1 = x_far / h;
    let dg1 = 2.0 * (d_far - g1) / sig1;
    let q = (dg1 * sig1 - g1 + g0) / h;
    let p = (g1 - g0 - q * h) / sig1;
    GL8.iter()
        .map(|(w, wt)| {
            let sg = sig1 * w;
            let g = (g0 + p * sg + q * sg * sg).max(1e-300);
            wt * sig1 * 2.0 / g.sqrt()
        })
        .sum()
}

/// ∫ ds/√x over [p_a, p_b], p the distance from the nearest rest point (0 < p_a <
/// p_b), with x(p) = p·g(√p) and g cubic in σ = √p through x and dx/dp at both
/// ends: near rest with viscous friction x carries a p^{3/2} term that a cubic in p
/// lacks, and missing it moves T at first order in h. dt = 2dσ/√g(σ).
fn near_rest_interval_time(pa: f64, pb: f64, xa: f64, xb: f64, dxa: f64, dxb: f64) -> f64 {
    let (sa, sb) = (pa.sqrt(), pb.sqrt());
    let (ga, gb) = (xa / pa, xb / pb);
    let (dga, dgb) = (2.0 * (dxa - ga) / sa, 2.0 * (dxb - gb) / sb);
    let len = sb - sa;
    GL8.iter()
        .map(|(w, wt)| {
            let g = hermite(0.0, 1.0, ga, gb, dga * len, dgb * len, *w).max(1e-300);
            wt * len * 2.0 / g.sqrt()
        })
        .sum()
}

fn piece(x_at: &dyn Fn(f64) -> f64, a: f64, b: f64, xa: f64, xb: f64, depth: u32) -> f64 {
    let (lo, hi) = (xa.min(xb), xa.max(xb));
    let len = b - a;
    if lo >= 0.5 * hi || depth >= 60 {
        return GL8.iter().map(|(w, wt)| wt * len / x_at(a + len * w).max(1e-300).sqrt()).sum();
    }
    if lo <= 1e-13 * hi {
        // Cluster at the end that is at rest.
        let at_a = xa <= xb;
        return GL8
            .iter()
            .map(|(w, wt)| {
                let theta = if at_a { a + len * w * w } else { b - len * w * w };
                wt * 2.0 * len * w / x_at(theta).max(1e-300).sqrt()
            })
            .sum();
    }
    let m = 0.5 * (a + b);
    let xm = x_at(m);
    piece(x_at, a, m, xa, xm, depth + 1) + piece(x_at, m, b, xm, xb, depth + 1)
}

/// Intervals (in their own length) from a rest point within which the timing law
/// models x's √ term ([`near_rest_interval_time`]), with viscous friction.
const NEAR_REST: f64 = 16.0;

/// Which rest point an interval [sa, sb] lies just after or before.
enum Side {
    After(f64),
    Before(f64),
}

/// The rest point (of `rest`, increasing) nearest the interval [sa, sb], if within
/// [`NEAR_REST`] of its length and not one of its ends (an interval from rest has a
/// model of its own, [`rest_interval_time`]).
fn near_rest(rest: &[f64], sa: f64, sb: f64) -> Option<Side> {
    let reach = NEAR_REST * (sb - sa);
    let at = rest.partition_point(|&r| r <= sa);
    let before = at.checked_sub(1).map(|i| rest[i]).filter(|&r| r < sa && sa - r <= reach);
    let after = rest.get(at).copied().filter(|&r| r > sb && r - sb <= reach);
    match (before, after) {
        (Some(r), Some(q)) if q - sb < sa - r => Some(Side::Before(q)),
        (Some(r), _) => Some(Side::After(r)),
        (None, Some(q)) => Some(Side::Before(q)),
        (None, None) => None,
    }
}

/// Coefficients c₀…c₅ of the quintic on [0, h] with value, first and second
/// derivative (y0, d0, dd0) at 0 and (y1, d1, dd1) at h.
pub fn quintic(h: f64, y0: f64, d0: f64, dd0: f64, y1: f64, d1: f64, dd1: f64) -> [f64; 6] {
    let delta = y1 - y0 - d0 * h - 0.5 * dd0 * h * h;
    let dv = d1 - d0 - dd0 * h;
    let da = dd1 - dd0;
    let c3 = (10.0 * delta - 4.0 * dv * h + 0.5 * da * h * h) / h.powi(3);
    let c4 = (-15.0 * delta + 7.0 * dv * h - da * h * h) / h.powi(4);
    let c5 = (6.0 * delta - 3.0 * dv * h + 0.5 * da * h * h) / h.powi(5);
    [y0, d0, 0.5 * dd0, c3, c4, c5]
}

/// Value, first and second derivative of a quintic's coefficients at τ.
pub fn eval_quintic(c: &[f64; 6], tau: f64) -> (f64, f64, f64) {
    let y = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
    let d = c[1] + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
    let dd = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
    (y, d, dd)
}

/// Rounding of a segment's quintic s̈, relative to its end values, above which the
/// segment is too short for a quintic ([`Trajectory::from_profile`]): about dt < 1 µs.
const SDD_NOISE: f64 = 1e-3;

impl Trajectory {
    /// s(t) along `p`: ṡ² integrated in time between the knots.
    pub fn from_profile(p: &Profile) -> Result<Self, ToppError> {
        let k = &p.knots;
        // A profile is a curve from the path's start to its end: no timing law (T = 0)
        // comes from fewer than two knots.
        if k.len() < 2 {
            return Err(ToppError::BadInput(format!("the profile has {} knots: it does not span the path", k.len())));
        }
        let mut segments = Vec::with_capacity(k.len());
        let mut t = 0.0;
        // Knots at rest, for the intervals next to them (`near_rest`), where x has a
        // √ term: phase-plane curves with viscous friction only (without, x is smooth
        // in s and the cubic models it better; a reachability stage's x is linear).
        let viscous = matches!(p.method, super::profile::Method::PhasePlane { viscous: true, .. });
        let rest: Vec<f64> =
            if viscous { k.iter().filter(|kn| kn.x == 0.0).map(|kn| kn.s).collect() } else { Vec::new() };
        for w in k.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if a.x <= 0.0 && b.x <= 0.0 {
                return Err(ToppError::Stalled { s: a.s });
            }
            let near = if a.x > 0.0 && b.x > 0.0 { near_rest(&rest, a.s, b.s) } else { None };
            let dt = match near {
                Some(Side::After(r)) => {
                    near_rest_interval_time(a.s - r, b.s - r, a.x, b.x, 2.0 * a.u_right, 2.0 * b.u_left)
                }
                Some(Side::Before(r)) => {
                    near_rest_interval_time(r - b.s, r - a.s, b.x, a.x, -2.0 * b.u_left, -2.0 * a.u_right)
                }
                None => interval_time(a.s, b.s, a.x, b.x, a.u_right, b.u_left),
            };
            if !(dt.is_finite() && dt > 0.0) {
                return Err(ToppError::Stalled { s: a.s });
            }
            // Over a segment this short the quintic's upper coefficients are rounding
            // (Δs, good to ε·|s|, over dt³ … dt⁵: s̈ off by about 360·ε·|s|/dt², 0.4 %
            // over the 1.6 ns segments that the check's halvings pile up at one node):
            // s̈ linear in t instead, exact at both ends, s and ṡ off by O(dt³) there.
            let noise = 360.0 * f64::EPSILON * a.s.abs().max(b.s.abs()) / (dt * dt);
            let c = if noise > SDD_NOISE * (1.0 + a.u_right.abs() + b.u_left.abs()) {
                [a.s, a.x.sqrt(), 0.5 * a.u_right, (b.u_left - a.u_right) / (6.0 * dt), 0.0, 0.0]
            } else {
                quintic(dt, a.s, a.x.sqrt(), a.u_right, b.s, b.x.sqrt(), b.u_left)
            };
            if !c.iter().all(|v| v.is_finite()) {
                // Only absurd coefficients get here (ṡ beyond 1e90 and the like).
                return Err(ToppError::BadInput(format!(
                    "the timing law overflows at s = {} (ṡ = {:e}, s̈ = {:e}): the constraint coefficients are out of any physical scale",
                    a.s,
                    a.x.sqrt(),
                    a.u_right
                )));
            }
            segments.push(Segment { t0: t, dt, c });
            t += dt;
        }
        let (s_end, end) = k.last().map_or((0.0, (0.0, 0.0)), |k| (k.s, (k.x.max(0.0).sqrt(), k.u_left)));
        Ok(Self { segments, duration: t, s_end, end })
    }

    /// s, ṡ, s̈ at time t (clamped to [0, duration]: at rest before and after).
    pub fn sample(&self, t: f64) -> Sample {
        if self.segments.is_empty() {
            return Sample { t, s: self.s_end, sd: 0.0, sdd: 0.0 };
        }
        if t >= self.duration {
            let (sd, sdd) = if t > self.duration { (0.0, 0.0) } else { self.end };
            return Sample { t, s: self.s_end, sd, sdd };
        }
        let tc = t.max(0.0);
        let i = self.segments.partition_point(|seg| seg.t0 <= tc).saturating_sub(1);
        let seg = &self.segments[i];
        let mut smp = eval(seg, tc - seg.t0);
        // ṡ ≥ 0: a rest end's quintic may round to −1e-17, which is rest.
        smp.sd = smp.sd.max(0.0);
        smp.t = t;
        if t < 0.0 {
            smp.sd = 0.0;
            smp.sdd = 0.0;
        }
        smp
    }

    /// Number of segments (knot intervals).
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// s, ṡ, s̈ at fraction `f` ∈ [0, 1] of segment `i`'s time.
    pub fn sample_in(&self, i: usize, f: f64) -> Sample {
        let seg = &self.segments[i];
        eval(seg, f * seg.dt)
    }

    /// Knot times (start of every segment, then the duration).
    pub fn knot_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.segments.iter().map(|s| s.t0).collect();
        v.push(self.duration);
        v
    }
}

fn eval(seg: &Segment, tau: f64) -> Sample {
    let (s, sd, sdd) = eval_quintic(&seg.c, tau);
    Sample { t: seg.t0 + tau, s, sd, sdd }
}

/// Quintic Hermite through value, slope and curvature at both ends of [0, h]:
/// value, first and second derivative at τ; at τ = h the end conditions themselves
/// (the polynomial there is off by rounding: a joint at rest at the end of a path
/// eased to a stop, q′ = 0, was written moving at 1e-19 rad/s, and its friction
/// taken for kinetic).
#[inline]
#[allow(clippy::too_many_arguments, reason = "the six end conditions of a quintic, named as in its formula")]
pub fn hermite5(h: f64, y0: f64, d0: f64, dd0: f64, y1: f64, d1: f64, dd1: f64, tau: f64) -> (f64, f64, f64) {
    if tau == h {
        return (y1, d1, dd1);
    }
    eval_quintic(&quintic(h, y0, d0, dd0, y1, d1, dd1), tau)
}

/// The sign (±1) the slope of [`hermite5`]'s quintic keeps on the whole of [0, h], or
/// 0 where it may change or come near zero (then evaluate it). The slope is a quartic
/// whose Bernstein coefficients are the differences of the quintic's control points,
/// and it is a weighted mean of them: where they all share a sign, clear of their
/// rounding, so does the slope everywhere, and so does its value as evaluated.
#[inline]
#[allow(clippy::too_many_arguments, reason = "the six end conditions of a quintic, named as in its formula")]
pub fn hermite5_slope_sign(h: f64, y0: f64, d0: f64, dd0: f64, y1: f64, d1: f64, dd1: f64) -> i8 {
    let (t0, t1) = (h * d0 / 5.0, h * d1 / 5.0);
    let (c0, c1) = (h * h * dd0 / 20.0, h * h * dd1 / 20.0);
    // Control points y0, y0 + t0, y0 + 2t0 + c0, y1 − 2t1 + c1, y1 − t1, y1: their
    // differences, the slope's Bernstein coefficients (times h/5).
    let diffs = [t0, t0 + c0, (y1 - y0) - 2.0 * (t0 + t1) + (c1 - c0), t1 - c1, t1];
    let scale = y0.abs() + y1.abs() + diffs.iter().map(|v| v.abs()).sum::<f64>();
    let clear = 1e-9 * scale;
    if diffs.iter().all(|&v| v > clear) {
        1
    } else if diffs.iter().all(|&v| v < -clear) {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topp::profile::{Knot, Method, Profile};

    #[test]
    fn a_profile_of_fewer_than_two_knots_is_refused() {
        let knot = Knot { s: 0.0, x: 0.0, u_left: 0.0, u_right: 0.0 };
        for knots in [vec![], vec![knot]] {
            let p = Profile {
                knots,
                switches: vec![],
                mvc: vec![],
                method: Method::Reachability { controllable: vec![], internal: vec![] },
            };
            assert!(matches!(Trajectory::from_profile(&p), Err(ToppError::BadInput(_))));
        }
    }

    #[test]
    fn a_slope_sign_is_given_only_where_the_slope_keeps_it() {
        // Random end conditions, some with reversals inside: where a sign is given,
        // the slope evaluated densely has it everywhere; and monotone quintics (ends
        // with the same slope sign and small curvature) mostly get one.
        let mut rnd = crate::testing::uniform(0x6a09e667f3bcc908u64);
        let (mut given, mut monotone) = (0, 0);
        for case in 0..4000 {
            let h = 10f64.powf(-3.0 * rnd().abs());
            let (y0, d0, d1) = (rnd(), rnd(), if case % 2 == 0 { rnd() } else { 0.0 });
            let d1 = if case % 2 == 0 { d1 } else { d0 * (0.5 + rnd().abs()) };
            let (dd0, dd1) = (rnd() * 4.0, rnd() * 4.0);
            let y1 = y0 + h * 0.5 * (d0 + d1) + h * h * (dd0 - dd1) / 12.0;
            let sign = hermite5_slope_sign(h, y0, d0, dd0, y1, d1, dd1);
            if sign != 0 {
                given += 1;
                for t in 0..=200 {
                    let slope = hermite5(h, y0, d0, dd0, y1, d1, dd1, h * t as f64 / 200.0).1;
                    assert!(slope * f64::from(sign) > 0.0, "case {case}: slope {slope} at {t}/200, sign {sign}");
                }
            }
            if case % 2 == 1 && d0.abs() > 0.1 && h < 0.01 {
                monotone += 1;
                assert!(sign != 0, "case {case}: a monotone quintic (h = {h}) got no sign");
            }
        }
        assert!(given > 1000 && monotone > 300, "{given} given, {monotone} monotone");
    }

    /// Knots where s̈ is smooth (s̈ = 3.26 + 2·s): between two knots 10⁻⁹ apart in s
    /// (1.6 ns) the quintic's s̈ was rounding, 0.2–0.4 % off; it must stay between
    /// the ends' values, as on a segment of ordinary length.
    #[test]
    fn a_segment_of_nanoseconds_keeps_its_acceleration_between_its_ends() {
        for gap in [1e-9, 1e-7, 1e-4] {
            let (s0, x0) = (0.053352287595, 0.351967803);
            let u = |s: f64| 3.26 + 2.0 * s;
            let knot = |s: f64| {
                let x = x0 + 2.0 * (3.26 * (s - s0) + (s * s - s0 * s0));
                Knot { s, x, u_left: u(s), u_right: u(s) }
            };
            let knots = vec![knot(s0 - 1e-3), knot(s0), knot(s0 + gap), knot(s0 + 1e-3)];
            let p = Profile {
                knots,
                switches: vec![],
                mvc: vec![],
                method: Method::PhasePlane { curves: vec![], viscous: false },
            };
            let tr = Trajectory::from_profile(&p).unwrap();
            let (lo, hi) = (u(s0), u(s0 + gap));
            for f in [0.25, 0.5, 0.75] {
                let smp = tr.sample_in(1, f);
                let slack = 1e-9 * hi;
                assert!(
                    smp.sdd >= lo - slack && smp.sdd <= hi + slack,
                    "gap {gap}, f {f}: s̈ = {} outside [{lo}, {hi}]",
                    smp.sdd
                );
                assert!(smp.s >= s0 && smp.s <= s0 + gap, "gap {gap}: s = {}", smp.s);
            }
        }
    }
}
