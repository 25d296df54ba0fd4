//! Second-order jets: a value with its first and second derivative in s. Functions
//! of s built from jets carry exact dP/ds and d²P/ds² (forward-mode differentiation),
//! so script paths need no finite differences.

use crate::math::{Mat3, Vec3};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// f(s), f'(s), f''(s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Jet {
    /// f(s).
    pub v: f64,
    /// f'(s).
    pub d: f64,
    /// f''(s).
    pub dd: f64,
}

impl Jet {
    /// The path parameter itself: s, 1, 0.
    pub fn var(s: f64) -> Self {
        Self { v: s, d: 1.0, dd: 0.0 }
    }

    /// A constant: c, 0, 0.
    pub fn constant(c: f64) -> Self {
        Self { v: c, d: 0.0, dd: 0.0 }
    }

    /// f∘self with f, f', f'' at self.v (chain rule to second order).
    #[inline]
    pub fn chain(self, f: f64, f1: f64, f2: f64) -> Self {
        Self { v: f, d: f1 * self.d, dd: f2 * self.d * self.d + f1 * self.dd }
    }

    /// sin f.
    pub fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }
    /// cos f.
    pub fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }
    /// tan f.
    pub fn tan(self) -> Self {
        let t = self.v.tan();
        let sec2 = 1.0 + t * t;
        self.chain(t, sec2, 2.0 * t * sec2)
    }
    /// √f.
    pub fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, 0.5 / r, -0.25 / (r * self.v))
    }
    /// eᶠ.
    pub fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    /// ln f.
    pub fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v, -1.0 / (self.v * self.v))
    }
    /// self^p. A derivative whose coefficient is zero is exactly zero (s¹ has s'' = 0,
    /// s⁰ is the constant 1, also at s = 0 where 0·0⁻¹ would be NaN), and integer
    /// powers use `powi`, exact for negative bases.
    pub fn powf(self, p: f64) -> Self {
        if p == 0.0 {
            return Self::constant(1.0);
        }
        let int = p.fract() == 0.0 && p.abs() <= i32::MAX as f64;
        let pw = |e: f64| if int { self.v.powi(e as i32) } else { self.v.powf(e) };
        let f2 = if p == 1.0 { 0.0 } else { p * (p - 1.0) * pw(p - 2.0) };
        self.chain(pw(p), p * pw(p - 1.0), f2)
    }
    /// f to the power p (itself a jet).
    pub fn pow(self, p: Jet) -> Self {
        if p.d == 0.0 && p.dd == 0.0 {
            return self.powf(p.v);
        }
        (self.ln() * p).exp()
    }
    /// asin f.
    pub fn asin(self) -> Self {
        let q = 1.0 - self.v * self.v;
        self.chain(self.v.asin(), 1.0 / q.sqrt(), self.v / q.powf(1.5))
    }
    /// acos f.
    pub fn acos(self) -> Self {
        let q = 1.0 - self.v * self.v;
        self.chain(self.v.acos(), -1.0 / q.sqrt(), -self.v / q.powf(1.5))
    }
    /// atan f.
    pub fn atan(self) -> Self {
        let q = 1.0 + self.v * self.v;
        self.chain(self.v.atan(), 1.0 / q, -2.0 * self.v / (q * q))
    }
    /// sinh f.
    pub fn sinh(self) -> Self {
        self.chain(self.v.sinh(), self.v.cosh(), self.v.sinh())
    }
    /// cosh f.
    pub fn cosh(self) -> Self {
        self.chain(self.v.cosh(), self.v.sinh(), self.v.cosh())
    }
    /// tanh f.
    pub fn tanh(self) -> Self {
        let t = self.v.tanh();
        let s2 = 1.0 - t * t;
        self.chain(t, s2, -2.0 * t * s2)
    }
    /// |f| (its derivative's sign at 0 is that of f').
    pub fn abs(self) -> Self {
        if self.v < 0.0 { -self } else { self }
    }
    /// atan2(self, x) with both arguments jets.
    pub fn atan2(self, x: Jet) -> Self {
        let (y, r2) = (self, x.v * x.v + self.v * self.v);
        // d atan2 = (x dy − y dx) / r²; differentiate again by the quotient rule.
        let num = x * Jet { v: y.d, d: y.dd, dd: 0.0 } - y * Jet { v: x.d, d: x.dd, dd: 0.0 };
        let r2j = x * x + y * y;
        let d1 = num.v / r2;
        let dd = (num.d * r2j.v - num.v * r2j.d) / (r2j.v * r2j.v);
        Jet { v: self.v.atan2(x.v), d: d1, dd }
    }
    /// 1/f.
    pub fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet { v: self.v + o.v, d: self.d + o.d, dd: self.dd + o.dd }
    }
}
impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet { v: self.v - o.v, d: self.d - o.d, dd: self.dd - o.dd }
    }
}
impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet { v: self.v * o.v, d: self.d * o.v + self.v * o.d, dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd }
    }
}
impl Div for Jet {
    type Output = Jet;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Jet) -> Jet {
        self * o.recip()
    }
}
impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet { v: -self.v, d: -self.d, dd: -self.dd }
    }
}
impl Add<f64> for Jet {
    type Output = Jet;
    fn add(self, o: f64) -> Jet {
        Jet { v: self.v + o, ..self }
    }
}
impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, o: f64) -> Jet {
        Jet { v: self.v * o, d: self.d * o, dd: self.dd * o }
    }
}

/// A 3-vector of jets: position along the path and its derivatives.
pub type JetVec = [Jet; 3];

/// Value, first and second derivative of a jet vector.
pub fn split_vec(p: &JetVec) -> (Vec3, Vec3, Vec3) {
    (Vec3::new(p[0].v, p[1].v, p[2].v), Vec3::new(p[0].d, p[1].d, p[2].d), Vec3::new(p[0].dd, p[1].dd, p[2].dd))
}

/// A rotation matrix of jets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetRot(pub [[Jet; 3]; 3]);

impl JetRot {
    /// A constant rotation.
    pub fn constant(m: &Mat3) -> Self {
        let mut r = [[Jet::default(); 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = Jet::constant(m[(i, j)]);
            }
        }
        JetRot(r)
    }

    fn axis(angle: Jet, which: usize) -> Self {
        let (s, c) = (angle.sin(), angle.cos());
        let (o, z) = (Jet::constant(1.0), Jet::constant(0.0));
        JetRot(match which {
            0 => [[o, z, z], [z, c, -s], [z, s, c]],
            1 => [[c, z, s], [z, o, z], [-s, z, c]],
            _ => [[c, -s, z], [s, c, z], [z, z, o]],
        })
    }
    /// Rotation about x by the angle a(s).
    pub fn rot_x(a: Jet) -> Self {
        Self::axis(a, 0)
    }
    /// Rotation about y by a(s).
    pub fn rot_y(a: Jet) -> Self {
        Self::axis(a, 1)
    }
    /// Rotation about z by a(s).
    pub fn rot_z(a: Jet) -> Self {
        Self::axis(a, 2)
    }

    /// exp of the skew matrix of v (Rodrigues), smooth through v = 0.
    pub fn exp(v: &JetVec) -> Self {
        let t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        // sin θ/θ and (1 − cos θ)/θ², by series near 0 where √ is not smooth.
        let (a, b) = if t2.v < 1e-6 {
            let t4 = t2 * t2;
            (
                Jet::constant(1.0) + t2 * (-1.0 / 6.0) + t4 * (1.0 / 120.0),
                Jet::constant(0.5) + t2 * (-1.0 / 24.0) + t4 * (1.0 / 720.0),
            )
        } else {
            let t = t2.sqrt();
            (t.sin() / t, (Jet::constant(1.0) - t.cos()) / t2)
        };
        let k = [[Jet::default(), -v[2], v[1]], [v[2], Jet::default(), -v[0]], [-v[1], v[0], Jet::default()]];
        let mut r = [[Jet::default(); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let mut kk = Jet::default();
                for m in 0..3 {
                    kk = kk + k[i][m] * k[m][j];
                }
                r[i][j] = k[i][j] * a + kk * b + if i == j { 1.0 } else { 0.0 };
            }
        }
        JetRot(r)
    }

    /// R, dR/ds, d²R/ds².
    pub fn split(&self) -> (Mat3, Mat3, Mat3) {
        let m = |f: &dyn Fn(&Jet) -> f64| Mat3::from_fn(|i, j| f(&self.0[i][j]));
        (m(&|e| e.v), m(&|e| e.d), m(&|e| e.dd))
    }

    /// Orientation, ω' and dω'/ds (world frame): S(ω') = R'Rᵀ, S(ω'') = R''Rᵀ + R'R'ᵀ.
    pub fn angular(&self) -> (Mat3, Vec3, Vec3) {
        let (r, d, dd) = self.split();
        let vee = |m: Mat3| {
            Vec3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
        };
        (r, vee(d * r.transpose()), vee(dd * r.transpose() + d * d.transpose()))
    }
}

impl Mul for JetRot {
    type Output = JetRot;
    fn mul(self, o: JetRot) -> JetRot {
        let mut r = [[Jet::default(); 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        JetRot(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of a scalar function for checking jets.
    fn fd(f: &dyn Fn(f64) -> f64, s: f64) -> (f64, f64) {
        let h = 1e-4;
        ((f(s + h) - f(s - h)) / (2.0 * h), (f(s + h) - 2.0 * f(s) + f(s - h)) / (h * h))
    }

    #[test]
    fn jets_match_analytic_derivatives() {
        let s = 0.37;
        let x = Jet::var(s);
        // f = sin(3s)·e^{s²} / (1 + s) + √s·atan(s) − s^2.5: derivatives by hand-checked FD.
        let f = |x: Jet| {
            (x * 3.0).sin() * (x * x).exp() / (x + 1.0) + x.sqrt() * x.atan() - x.powf(2.5)
                + x.tan().cosh()
                + (x * 0.5).asin().atan2(x + 2.0)
        };
        let j = f(x);
        let g = |s: f64| {
            (3.0 * s).sin() * (s * s).exp() / (s + 1.0) + s.sqrt() * s.atan() - s.powf(2.5)
                + s.tan().cosh()
                + (0.5 * s).asin().atan2(s + 2.0)
        };
        let (d1, d2) = fd(&g, s);
        assert!((j.v - g(s)).abs() < 1e-15);
        assert!((j.d - d1).abs() < 1e-7, "{} {d1}", j.d);
        assert!((j.dd - d2).abs() < 1e-5, "{} {d2}", j.dd);
        // Exact analytic case: d²/ds² sin(2s) = −4 sin(2s).
        let y = (x * 2.0).sin();
        assert!((y.d - 2.0 * (2.0 * s).cos()).abs() < 1e-15 && (y.dd + 4.0 * (2.0 * s).sin()).abs() < 1e-15);
    }

    #[test]
    fn integer_and_small_powers_are_exact_at_zero() {
        let s = Jet::var(0.0);
        assert_eq!(s.powf(1.0), s);
        assert_eq!(s.powf(0.0), Jet::constant(1.0));
        assert_eq!(s.powf(2.0), Jet { v: 0.0, d: 0.0, dd: 2.0 });
        assert_eq!(s.pow(Jet::constant(3.0)), Jet { v: 0.0, d: 0.0, dd: 0.0 });
        let m = Jet::var(-2.0).powf(3.0);
        assert_eq!((m.v, m.d, m.dd), (-8.0, 12.0, -12.0));
        // A genuinely infinite slope stays so: √s at 0.
        assert!(!s.powf(0.5).d.is_finite());
    }

    #[test]
    fn rotation_jets_give_the_angular_velocity() {
        // Rz(ks) has ω' = (0, 0, k), ω'' = 0; exp(s·a) has ω' = a (constant axis).
        let s = Jet::var(0.3);
        let (_, w, dw) = JetRot::rot_z(s * 0.5).angular();
        assert!((w - Vec3::new(0.0, 0.0, 0.5)).norm() < 1e-15 && dw.norm() < 1e-15);
        let a = [Jet::constant(0.2), Jet::constant(-0.4), Jet::constant(0.1)];
        let v = [s * a[0].v, s * a[1].v, s * a[2].v];
        let (r, w, dw) = JetRot::exp(&v).angular();
        assert!((w - Vec3::new(0.2, -0.4, 0.1)).norm() < 1e-14 && dw.norm() < 1e-14);
        assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-14);
        // Through zero, where θ = |v| is not smooth, the series keeps it exact.
        let (r0, w0, _) = JetRot::exp(&[s * 0.0, s * 0.0, (s + -0.3) * 2.0]).angular();
        assert!((r0 - Mat3::identity()).norm() < 1e-15 && (w0 - Vec3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
    }
}
