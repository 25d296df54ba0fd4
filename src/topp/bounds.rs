//! Pointwise facts of the constraint set at one s: the acceleration bounds
//! β(s, x) ≤ s̈ ≤ α(s, x) (paper eqs. 23, 25–26 as corrected: α is the *minimum*
//! of the upper bounds H, β the *maximum* of the lower bounds L) and the maximum
//! velocity curve (the paper's LBC, eq. 24).

use super::constraints::View;

/// (β, α) at x = ṡ²; constraints with a = 0 bound x only and are left to the MVC.
pub fn accel_bounds(v: &View, x: f64) -> (f64, f64) {
    let (lo, hi) = (v.lo, v.hi);
    let y = x.max(0.0).sqrt();
    let mut alpha = f64::INFINITY;
    let mut beta = f64::NEG_INFINITY;
    for j in 0..v.a.len() {
        let a = v.a[j];
        if a == 0.0 {
            continue;
        }
        let rest = v.b[j] * x + v.d[j] * y + v.c[j];
        let (p, q) = ((hi[j] - rest) / a, (lo[j] - rest) / a);
        let (up, low) = if a > 0.0 { (p, q) } else { (q, p) };
        alpha = alpha.min(up);
        beta = beta.max(low);
    }
    (beta, alpha)
}

/// One-sided form A·u + B·x + D·√x + C ≤ 0 of a bound.
#[derive(Clone, Copy)]
struct Side {
    a: f64,
    b: f64,
    d: f64,
    c: f64,
}

/// The maximum velocity curve at one s, as x_max = ṡ²_max: the first x > 0 where
/// some pair of bounds crosses (upper < lower) or a zero-inertia constraint breaks.
/// `Err(j)` when even x = 0 is infeasible, naming the constraint j that fails.
///
/// Each pair condition is written without dividing by a (so zero-inertia points are
/// exact): for sides p (A_p > 0) and q (A_q < 0),
/// `A_p·(B_q x + D_q y + C_q) − A_q·(B_p x + D_p y + C_p) ≤ 0`, a quadratic in y = ṡ.
pub fn max_velocity(v: &View) -> Result<f64, usize> {
    let (lo, hi) = (v.lo, v.hi);
    let k = v.a.len();
    let side = |j: usize, upper: bool| -> Side {
        if upper {
            Side { a: v.a[j], b: v.b[j], d: v.d[j], c: v.c[j] - hi[j] }
        } else {
            Side { a: -v.a[j], b: -v.b[j], d: -v.d[j], c: lo[j] - v.c[j] }
        }
    };
    let mut y_max = f64::INFINITY;
    // `mag` is the size of the terms that make up q0: "feasible at rest" allows
    // for their rounding, nothing more.
    let mut check = |q2: f64, q1: f64, q0: f64, mag: f64, who: usize| -> Result<(), usize> {
        if q0 > 1e-12 * mag {
            return Err(who);
        }
        let r = first_violation(q2, q1, q0);
        if r < y_max {
            y_max = r;
        }
        Ok(())
    };
    for j in 0..k {
        for uj in [true, false] {
            let p = side(j, uj);
            if p.a == 0.0 {
                check(p.b, p.d, p.c, p.c.abs() + lo[j].abs().max(hi[j].abs()), j)?;
                continue;
            }
            if p.a < 0.0 {
                continue;
            }
            for l in 0..k {
                for ul in [true, false] {
                    if l == j {
                        continue; // a bound and its own mirror never cross (lo ≤ hi)
                    }
                    let q = side(l, ul);
                    if q.a >= 0.0 {
                        continue;
                    }
                    let q2 = p.a * q.b - q.a * p.b;
                    let q1 = p.a * q.d - q.a * p.d;
                    let q0 = p.a * q.c - q.a * p.c;
                    check(q2, q1, q0, (p.a * q.c).abs() + (q.a * p.c).abs(), j)?;
                }
            }
        }
    }
    Ok(y_max * y_max)
}

/// Smallest y > 0 with q2·y² + q1·y + q0 > 0, given q0 ≤ 0 (∞ if none).
fn first_violation(q2: f64, q1: f64, q0: f64) -> f64 {
    let q0 = q0.min(0.0);
    if q2 == 0.0 {
        return if q1 > 0.0 { -q0 / q1 } else { f64::INFINITY };
    }
    let disc = q1 * q1 - 4.0 * q2 * q0;
    if q2 > 0.0 {
        // One non-negative root; the stable form avoids cancellation.
        let sq = disc.max(0.0).sqrt();
        if q1 >= 0.0 { if q1 + sq > 0.0 { -2.0 * q0 / (q1 + sq) } else { 0.0 } } else { (-q1 + sq) / (2.0 * q2) }
    } else {
        // Concave: positive somewhere only if both roots are positive.
        if disc <= 0.0 || q1 <= 0.0 {
            return f64::INFINITY;
        }
        let sq = disc.sqrt();
        // Smaller root of the concave parabola.
        let t = -(q1 + sq) / 2.0;
        let r1 = q0 / t;
        let r2 = t / q2;
        r1.min(r2).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_violation_matches_brute_force() {
        let cases = [(1.0, 0.0, -4.0), (0.0, 2.0, -1.0), (-1.0, 5.0, -4.0), (-1.0, -1.0, -1.0), (2.0, -3.0, -1.0), (1.0, 3.0, 0.0)];
        for (q2, q1, q0) in cases {
            let r = first_violation(q2, q1, q0);
            let f = |y: f64| q2 * y * y + q1 * y + q0;
            // Brute force: the first y on a fine grid where f > 0.
            let mut brute = f64::INFINITY;
            let mut y = 0.0;
            while y < 20.0 {
                if f(y) > 1e-9 {
                    brute = y;
                    break;
                }
                y += 1e-4;
            }
            if brute.is_infinite() {
                assert!(r.is_infinite() || r > 20.0, "{q2} {q1} {q0}: {r}");
            } else {
                assert!((r - brute).abs() < 2e-4, "{q2} {q1} {q0}: {r} vs {brute}");
            }
        }
    }

    #[test]
    fn mvc_of_point_mass_with_drag_is_exact() {
        // |u + y| ≤ 1 and |x| ≤ 4 (a zero-inertia bound): x_max = 4.
        let (a, b, c, d) = ([1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]);
        let v = View { a: &a, b: &b, c: &c, d: &d, lo: &[-1.0, -4.0], hi: &[1.0, 4.0] };
        let x = max_velocity(&v).unwrap();
        assert!((x - 4.0).abs() < 1e-12);
        let (beta, alpha) = accel_bounds(&v, 1.0);
        assert_eq!((beta, alpha), (-2.0, 0.0));
    }
}
