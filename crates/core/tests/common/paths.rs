//! The random-path campaign's paths, shared with the regression tests that replay
//! what it found.

use super::rng::Rng;
use cotopp::math::{Vec3, rot_z};
use cotopp::task::path::PathPoint;
use std::f64::consts::PI;

/// A random vector with components in [lo, hi].
fn vec_in(rng: &mut Rng, lo: [f64; 3], hi: [f64; 3]) -> Vec3 {
    Vec3::new(rng.range(lo[0], hi[0]), rng.range(lo[1], hi[1]), rng.range(lo[2], hi[2]))
}

/// P(s) = P0 + (P1 − P0)s + A sin(πs) + B sin(2πs), Rot(s) = Rz(θ0 + θ1 s): smooth,
/// exact derivatives, end points in the region both arms reach in the reference task.
pub fn random_path(rng: &mut Rng) -> impl Fn(f64) -> PathPoint + Send + Sync + 'static {
    let p0 = vec_in(rng, [0.15, 0.20, 0.10], [0.45, 0.55, 0.40]);
    let p1 = vec_in(rng, [0.15, 0.20, 0.10], [0.45, 0.55, 0.40]);
    let a = vec_in(rng, [-0.08; 3], [0.08; 3]);
    let b = vec_in(rng, [-0.04; 3], [0.04; 3]);
    let (th0, th1) = (rng.range(-0.3, 0.3), rng.range(-0.6, 0.6));
    move |s: f64| {
        let (s1, c1) = (PI * s).sin_cos();
        let (s2, c2) = (2.0 * PI * s).sin_cos();
        PathPoint {
            pos: p0 + (p1 - p0) * s + a * s1 + b * s2,
            dpos: (p1 - p0) + a * (PI * c1) + b * (2.0 * PI * c2),
            ddpos: a * (-PI * PI * s1) + b * (-4.0 * PI * PI * s2),
            rot: rot_z(th0 + th1 * s),
            omega: Vec3::new(0.0, 0.0, th1),
            domega: Vec3::zeros(),
        }
    }
}
