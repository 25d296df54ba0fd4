//! Shared math types. Every vector is in the world frame unless its doc says otherwise.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A 3-vector (world frame unless stated).
pub type Vec3 = Vector3<f64>;
/// A 3×3 matrix (rotations, inertias).
pub type Mat3 = Matrix3<f64>;

/// Most joints a chain may have (locked ones included).
pub const MAX_JOINTS: usize = 7;
/// A vector over the joints of one chain; entries past the chain's length are zero.
pub type JVec = SVector<f64, MAX_JOINTS>;
/// World-frame Jacobian of a tool point: rows 0..3 linear, 3..6 angular; one column per chain joint.
pub type Jacobian = SMatrix<f64, 6, MAX_JOINTS>;
/// A task-space vector (linear part first, then angular).
pub type Vec6 = SVector<f64, 6>;
/// A 6×6 matrix.
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Cross-product matrix: `skew(r) * f == r.cross(&f)`.
pub fn skew(r: &Vec3) -> Mat3 {
    Mat3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Whether `r` is a finite proper rotation matrix (RᵀR = I to 1e-9, det R > 0):
/// every rotation a task takes from its user passes this one test.
pub fn is_rotation(r: &Mat3) -> bool {
    r.iter().all(|v| v.is_finite())
        && (r.transpose() * r - Mat3::identity()).abs().max() <= 1e-9
        && r.determinant() > 0.0
}

/// Rotation by `angle` (rad) about the unit vector `u` (Rodrigues): I + sin·K +
/// (1 − cos)·K², K = `skew(u)`. The identity, exactly, at angle 0; about a
/// coordinate axis, that axis's row and column exactly those of the identity.
pub fn axis_rotation(u: &Vec3, angle: f64) -> Mat3 {
    if angle == 0.0 {
        return Mat3::identity();
    }
    let (s, c) = angle.sin_cos();
    let k = skew(u);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// A rotation that takes z onto the unit vector `u` (the identity for u = z, exactly).
pub fn align_z(u: &Vec3) -> Mat3 {
    let z = Vec3::z();
    let c = z.dot(u);
    if c >= 1.0 - 1e-15 && (u - z).norm() == 0.0 {
        return Mat3::identity();
    }
    if c < -1.0 + 1e-12 {
        // z onto −z: half a turn about x.
        return Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    }
    let axis = z.cross(u);
    axis_rotation(&(axis / axis.norm()), c.clamp(-1.0, 1.0).acos())
}

/// Rotation about z by `angle` (rad).
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about x by `angle` (rad).
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `angle` (rad).
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// The root of `f` between (a, fa) and (b, fb) of opposite signs (b < a allowed), to
/// `tol` in s: regula falsi with the Illinois modification (superlinear, and
/// bracketing like bisection, which it falls back to). None if `f` fails or is not
/// finite on the way.
pub fn bracketed_root(
    mut f: impl FnMut(f64) -> Option<f64>,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    tol: f64,
) -> Option<f64> {
    let mut kept = 0i8;
    for _ in 0..100 {
        if (b - a).abs() <= tol {
            break;
        }
        let secant = (a * fb - b * fa) / (fb - fa);
        let m = if (secant - a) * (secant - b) < 0.0 { secant } else { 0.5 * (a + b) };
        let fm = f(m).filter(|v| v.is_finite())?;
        if fm == 0.0 {
            return Some(m);
        }
        if (fm > 0.0) == (fa > 0.0) {
            (a, fa) = (m, fm);
            if kept == 1 {
                fb *= 0.5;
            }
            kept = 1;
        } else {
            (b, fb) = (m, fm);
            if kept == -1 {
                fa *= 0.5;
            }
            kept = -1;
        }
    }
    Some(0.5 * (a + b))
}

/// A number as a person writes it in a message: up to 6 significant digits, no
/// trailing zeros, an exponent outside [1e-3, 1e7) (`1e300`, `9.76e-5`, `0.02`, `NaN`).
pub fn human(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e7).contains(&a) {
        // Six significant digits, then drop the zeros they padded.
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
        return s;
    }
    let s = format!("{x:.5e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
    format!("{m}e{e}")
}

/// A vector as `[a, b, c]` with [`human`] numbers.
pub fn human_vec(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| human(*x)).collect::<Vec<_>>().join(", "))
}

/// Rotation vector (axis × angle, angle in [0, π]) of a rotation matrix.
/// Uses atan2 of the skew part and the trace, so it stays finite when rounding puts
/// the trace just above 3 (where an `acos` form returns NaN), and it is exact near π.
pub fn rotation_vector(r: &Mat3) -> Vec3 {
    let v = 0.5 * Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let sin = v.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    let angle = sin.atan2(cos);
    if angle < 1e-8 {
        return v; // sin θ ≈ θ
    }
    if std::f64::consts::PI - angle > 1e-6 {
        return v * (angle / sin);
    }
    // Near π the skew part vanishes: the axis is the dominant column of R + I.
    let m = r + Mat3::identity();
    let col = (0..3).max_by(|&a, &b| m.column(a).norm().total_cmp(&m.column(b).norm())).unwrap_or(0);
    let mut axis = m.column(col).normalize();
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

/// Whether every entry is finite, without a branch per entry (so it vectorises, as
/// `all(is_finite)` does not): x·0 is ±0 for a finite x and NaN for any other.
pub fn all_finite(a: &[f64]) -> bool {
    let mut lanes = [0.0f64; 8];
    let mut chunks = a.chunks_exact(8);
    for chunk in &mut chunks {
        for (lane, x) in lanes.iter_mut().zip(chunk) {
            *lane += x * 0.0;
        }
    }
    chunks.remainder().iter().all(|x| x.is_finite()) && lanes.iter().all(|&lane| lane == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_finds_any_non_finite_entry_at_any_place() {
        for len in [0, 1, 7, 8, 9, 16, 23] {
            let ok: Vec<f64> = (0..len).map(|k| k as f64 * -1.5e300).collect();
            assert!(all_finite(&ok), "len {len}");
            for k in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut v = ok.clone();
                    v[k] = bad;
                    assert!(!all_finite(&v), "len {len}, {bad} at {k}");
                }
            }
        }
    }

    #[test]
    fn bracketed_root_of_a_cubic_either_way_round() {
        let f = |x: f64| Some((x - 0.3) * (1.0 + x * x));
        for (a, b) in [(0.0, 1.0), (1.0, 0.0)] {
            let r = bracketed_root(f, (a, f(a).unwrap()), (b, f(b).unwrap()), 1e-14).unwrap();
            assert!((r - 0.3).abs() < 1e-13, "{r}");
        }
        assert_eq!(bracketed_root(|_| Some(f64::NAN), (0.0, -1.0), (1.0, 1.0), 1e-14), None);
    }

    #[test]
    fn numbers_read_as_a_person_writes_them() {
        for (x, s) in [
            (1e300, "1e300"),
            (9.759999999999999e-5, "9.76e-5"),
            (0.02, "0.02"),
            (0.1 + 0.2, "0.3"),
            (186.4, "186.4"),
            (-2.5e-12, "-2.5e-12"),
            (12345678.0, "1.23457e7"),
            (f64::NAN, "NaN"),
            (0.0, "0"),
            (1.0, "1"),
            (-160.0224, "-160.022"),
        ] {
            assert_eq!(human(x), s, "{x:e}");
        }
    }

    #[test]
    fn rotation_vector_round_trips_from_zero_to_pi() {
        let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
        for angle in [0.0, 1e-12, 1e-6, 0.3, 2.0, std::f64::consts::PI - 2.6e-6, std::f64::consts::PI - 1e-9] {
            let r = *nalgebra::Rotation3::from_scaled_axis(axis * angle).matrix();
            let v = rotation_vector(&r);
            assert!((v - axis * angle).norm() < 1e-7, "angle {angle}: {v:?}");
        }
        // Trace rounded above 3 must not give NaN.
        let mut r = Mat3::identity();
        r[(0, 0)] += 1e-16;
        r[(1, 1)] += 1e-16;
        assert!(rotation_vector(&r).iter().all(|x| x.is_finite()));
    }
}
