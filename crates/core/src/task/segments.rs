//! Native path building blocks, so common tasks need no calculus: straight lines,
//! circular arcs and C² cubic splines through waypoints, joined end to end;
//! orientation held, slerped, or splined through key orientations (C² in the
//! rotation vector). Positions are parameterised by arc length (splines by chord
//! length), orientations by the normalised position parameter.

use super::jet::{Jet, JetRot, JetVec};
use super::path::{ObjectPath, PathPoint};
use crate::math::{Mat3, Vec3, rotation_vector};

/// A position curve over s ∈ [0, length()].
#[derive(Clone, Debug)]
pub enum Segment {
    /// A straight line from `a` to `b`.
    Line {
        /// Start.
        a: Vec3,
        /// End.
        b: Vec3,
    },
    /// Rotating `start` (a point) about the axis through `center` by `angle` \[rad].
    Arc {
        /// Centre of the arc.
        center: Vec3,
        /// Its start point.
        start: Vec3,
        /// Rotation axis (unit).
        axis: Vec3,
        /// Angle swept \[rad].
        angle: f64,
    },
    /// A C² cubic spline through waypoints.
    Spline(Spline3),
}

impl Segment {
    /// A line from a to b (distinct).
    pub fn line(a: Vec3, b: Vec3) -> Result<Self, String> {
        if (b - a).norm() == 0.0 {
            return Err("a line needs two distinct points".into());
        }
        Ok(Segment::Line { a, b })
    }

    /// An arc: `start` turned about the axis through `center` by `angle`.
    pub fn arc(center: Vec3, start: Vec3, axis: Vec3, angle: f64) -> Result<Self, String> {
        let r = start - center;
        if axis.norm() == 0.0 || r.norm() == 0.0 || angle == 0.0 || !angle.is_finite() {
            return Err("an arc needs a non-zero axis, a start point off the centre and a finite non-zero angle".into());
        }
        let axis = axis.normalize();
        if r.dot(&axis).abs() > 1e-9 * r.norm() {
            return Err("an arc's start point must lie in the plane through the centre normal to the axis".into());
        }
        Ok(Segment::Arc { center, start, axis, angle })
    }

    /// Arc length \[m].
    pub fn length(&self) -> f64 {
        match self {
            Segment::Line { a, b } => (b - a).norm(),
            Segment::Arc { center, start, angle, .. } => (start - center).norm() * angle.abs(),
            Segment::Spline(sp) => sp.length(),
        }
    }

    /// Position and its first two derivatives in s at s ∈ [0, length()].
    pub fn eval(&self, s: f64) -> (Vec3, Vec3, Vec3) {
        match self {
            Segment::Line { a, b } => {
                let l = (b - a).norm();
                let t = (b - a) / l;
                (a + t * s, t, Vec3::zeros())
            }
            Segment::Arc { center, start, axis, angle } => {
                let r0 = start - center;
                let rad = r0.norm();
                let w = axis * angle.signum() / rad; // angular rate per unit length
                let phi = s / rad * angle.signum();
                let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(*axis), phi);
                let r = rot * r0;
                let d = w.cross(&r);
                (center + r, d, w.cross(&d))
            }
            Segment::Spline(sp) => sp.eval(s),
        }
    }
}

/// Natural cubic spline through values y_k at increasing knots t_k.
#[derive(Clone, Debug)]
pub struct Spline1 {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots (zero at the ends: natural spline).
    m: Vec<f64>,
}

impl Spline1 {
    /// The natural cubic spline through (t_k, y_k).
    pub fn new(t: Vec<f64>, y: Vec<f64>) -> Self {
        let n = t.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // Tridiagonal system for interior second derivatives (Thomas algorithm).
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let cc = h1 / 6.0;
                let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
                let den = b - a * c[i - 1];
                c[i] = cc / den;
                d[i] = (r - a * d[i - 1]) / den;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        Self { t, y, m }
    }

    /// Its inner knots.
    pub fn inner_knots(&self) -> &[f64] {
        &self.t[1..self.t.len().saturating_sub(1).max(1)]
    }

    /// Value and derivatives at t as a jet of the parameter (dt/ds = `rate`).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        let i = self.t.partition_point(|&v| v <= t).clamp(1, n - 1) - 1;
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = ((self.t[i + 1] - t) / h, (t - self.t[i]) / h);
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let v = a * self.y[i] + b * self.y[i + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d = (self.y[i + 1] - self.y[i]) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let dd = a * m0 + b * m1;
        (v, d, dd)
    }
}

/// A C² spline through 3-D waypoints, parameterised by cumulative chord length.
#[derive(Clone, Debug)]
pub struct Spline3 {
    axes: [Spline1; 3],
    length: f64,
}

impl Spline3 {
    /// The C² spline through `points`, parameterised by chord length.
    pub fn new(points: &[Vec3]) -> Result<Self, String> {
        if points.len() < 2 {
            return Err(format!("a spline needs at least 2 waypoints, got {}", points.len()));
        }
        let mut t = vec![0.0];
        for w in points.windows(2) {
            let d = (w[1] - w[0]).norm();
            if d == 0.0 {
                return Err("spline waypoints must be distinct in sequence".into());
            }
            t.push(t.last().unwrap() + d);
        }
        let axis = |k: usize| Spline1::new(t.clone(), points.iter().map(|p| p[k]).collect());
        Ok(Self { length: *t.last().unwrap(), axes: [axis(0), axis(1), axis(2)] })
    }

    /// Its length (chord-length parameter at the end) \[m].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Its inner knots (chord length at the inner waypoints) \[m].
    pub fn inner_knots(&self) -> &[f64] {
        self.axes[0].inner_knots()
    }

    /// Position, first and second derivative at s.
    pub fn eval(&self, s: f64) -> (Vec3, Vec3, Vec3) {
        let e = [self.axes[0].eval(s), self.axes[1].eval(s), self.axes[2].eval(s)];
        (Vec3::new(e[0].0, e[1].0, e[2].0), Vec3::new(e[0].1, e[1].1, e[2].1), Vec3::new(e[0].2, e[1].2, e[2].2))
    }
}

/// Orientation along a path, as a function of u = s / length ∈ [0, 1].
#[derive(Clone, Debug)]
pub enum Orientation {
    /// A fixed orientation.
    Constant(Mat3),
    /// Constant angular velocity from one orientation to the other (shortest way).
    Slerp(Mat3, Vec3),
    /// R(u) = R_0·exp(v(u)), v a natural cubic spline through log(R_0ᵀR_k) at u_k = k/m.
    Spline(Mat3, [Spline1; 3]),
}

impl Orientation {
    /// From a to b at constant angular velocity.
    pub fn slerp(a: Mat3, b: Mat3) -> Self {
        Orientation::Slerp(a, rotation_vector(&(a.transpose() * b)))
    }

    /// A C² rotation spline through the keys.
    pub fn spline(keys: &[Mat3]) -> Result<Self, String> {
        if keys.len() < 2 {
            return Err(format!("a rotation spline needs at least 2 key orientations, got {}", keys.len()));
        }
        let r0 = keys[0];
        let m = keys.len() - 1;
        let t: Vec<f64> = (0..=m).map(|k| k as f64 / m as f64).collect();
        let mut v: Vec<Vec3> = Vec::new();
        for k in keys {
            let rv = rotation_vector(&(r0.transpose() * k));
            if rv.norm() > std::f64::consts::PI - 1e-6 {
                return Err("key orientations of a rotation spline must stay within 180° of the first".into());
            }
            v.push(rv);
        }
        let axis = |c: usize| Spline1::new(t.clone(), v.iter().map(|p| p[c]).collect());
        Ok(Orientation::Spline(r0, [axis(0), axis(1), axis(2)]))
    }

    /// Orientation at u (u a jet of s).
    pub fn eval(&self, u: Jet) -> JetRot {
        match self {
            Orientation::Constant(r) => JetRot::constant(r),
            Orientation::Slerp(r0, w) => JetRot::constant(r0) * JetRot::exp(&[u * w.x, u * w.y, u * w.z]),
            Orientation::Spline(r0, sp) => {
                let comp = |c: usize| {
                    let (v, d, dd) = sp[c].eval(u.v);
                    Jet { v, d: d * u.d, dd: dd * u.d * u.d + d * u.dd }
                };
                JetRot::constant(r0) * JetRot::exp(&[comp(0), comp(1), comp(2)])
            }
        }
    }
}

/// Segments joined end to end with one orientation law: s ∈ [0, total length].
#[derive(Clone, Debug)]
pub struct NativePath {
    segments: Vec<(f64, Segment)>,
    length: f64,
    /// How the orientation follows the path.
    pub orientation: Orientation,
}

impl NativePath {
    /// Joins segments; each must start where the previous ended, with the same
    /// direction (else the object would need infinite acceleration at the joint).
    pub fn compose(parts: Vec<Segment>) -> Result<Self, String> {
        if parts.is_empty() {
            return Err("a path needs at least one segment".into());
        }
        let mut segments = Vec::new();
        let mut offset = 0.0;
        for (k, seg) in parts.into_iter().enumerate() {
            if let Some((o, prev)) = segments.last() {
                let prev: &Segment = prev;
                let (pe, de, _) = prev.eval(offset - o);
                let (ps, ds, _) = seg.eval(0.0);
                if (pe - ps).norm() > 1e-9 {
                    return Err(format!(
                        "segment {} starts at {ps:?}, {:.3e} m from where segment {} ends",
                        k + 1,
                        (pe - ps).norm(),
                        k
                    ));
                }
                if (de.normalize() - ds.normalize()).norm() > 1e-6 {
                    return Err(format!(
                        "segments {} and {} meet at an angle: the path must be tangent-continuous (G1) so that the object's velocity does not jump",
                        k,
                        k + 1
                    ));
                }
            }
            let l = seg.length();
            segments.push((offset, seg));
            offset += l;
        }
        Ok(Self { segments, length: offset, orientation: Orientation::Constant(Mat3::identity()) })
    }

    /// Total length \[m].
    pub fn length(&self) -> f64 {
        self.length
    }
}

impl ObjectPath for NativePath {
    fn domain(&self) -> Option<(f64, f64)> {
        Some((0.0, self.length))
    }

    fn knots(&self) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .segments
            .iter()
            .flat_map(|(o, seg)| match seg {
                Segment::Spline(sp) => sp.inner_knots().iter().map(|t| o + t).collect(),
                _ => Vec::new(),
            })
            .collect();
        if let Orientation::Spline(_, sp) = &self.orientation {
            out.extend(sp[0].inner_knots().iter().map(|u| u * self.length));
        }
        out.retain(|&x| x > 0.0 && x < self.length);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    fn eval(&self, s: f64) -> Result<PathPoint, String> {
        let k = self.segments.partition_point(|(o, _)| *o <= s).saturating_sub(1);
        let (o, seg) = &self.segments[k];
        let (pos, dpos, ddpos) = seg.eval((s - o).clamp(0.0, seg.length()));
        let u = Jet { v: s / self.length, d: 1.0 / self.length, dd: 0.0 };
        let (rot, omega, domega) = self.orientation.eval(u).angular();
        Ok(PathPoint { pos, dpos, ddpos, rot, omega, domega })
    }
}

/// Position of a script path from its jets.
pub fn point_from_jets(p: &JetVec, r: &JetRot) -> PathPoint {
    let (pos, dpos, ddpos) = super::jet::split_vec(p);
    let (rot, omega, domega) = r.angular();
    PathPoint { pos, dpos, ddpos, rot, omega, domega }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_paths_knots_are_its_splines_inner_knots() {
        let pts =
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(3.0, 4.0, 0.0), Vec3::new(3.0, 4.0, 12.0), Vec3::new(3.0, 4.0, 13.0)];
        let mut p = NativePath::compose(vec![Segment::Spline(Spline3::new(&pts).unwrap())]).unwrap();
        // Chord lengths 5 and 12 to the inner waypoints, 1 more to the end; a line has none.
        assert_eq!(p.knots(), vec![5.0, 17.0]);
        p.orientation = Orientation::spline(&[Mat3::identity(), Mat3::identity(), Mat3::identity()]).unwrap();
        assert_eq!(p.knots(), vec![5.0, 9.0, 17.0]);
        let line = Segment::line(Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0)).unwrap();
        assert!(NativePath::compose(vec![line]).unwrap().knots().is_empty());
    }

    use super::*;

    fn fd_check(path: &dyn ObjectPath, s: f64) {
        let h = 1e-5;
        let (a, b, c) = (path.eval(s - h).unwrap(), path.eval(s).unwrap(), path.eval(s + h).unwrap());
        assert!(((c.pos - a.pos) / (2.0 * h) - b.dpos).norm() < 1e-7, "dpos at {s}");
        assert!(((c.pos - 2.0 * b.pos + a.pos) / (h * h) - b.ddpos).norm() < 1e-3, "ddpos at {s}");
        let w = rotation_vector(&(c.rot * a.rot.transpose())) / (2.0 * h);
        assert!((w - b.omega).norm() < 1e-7, "omega at {s}: {w:?} vs {:?}", b.omega);
        assert!(((c.omega - a.omega) / (2.0 * h) - b.domega).norm() < 1e-5, "domega at {s}");
    }

    #[test]
    fn line_arc_and_spline_have_exact_derivatives_and_join_smoothly() {
        let l = Segment::line(Vec3::new(0.2, 0.0, 0.3), Vec3::new(0.5, 0.0, 0.3)).unwrap();
        let a =
            Segment::arc(Vec3::new(0.5, 0.1, 0.3), Vec3::new(0.5, 0.0, 0.3), Vec3::z(), std::f64::consts::FRAC_PI_2)
                .unwrap();
        let mut p = NativePath::compose(vec![l, a]).unwrap();
        p.orientation = Orientation::spline(&[
            Mat3::identity(),
            crate::math::rot_z(0.4),
            crate::math::rot_z(0.4) * crate::math::rot_x(0.3),
        ])
        .unwrap();
        assert!((p.length() - (0.3 + 0.1 * std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
        for s in [0.05, 0.2, 0.32, 0.4] {
            fd_check(&p, s);
        }
        // Arc-length parameterisation: unit speed.
        assert!((p.eval(0.35).unwrap().dpos.norm() - 1.0).abs() < 1e-12);
        let mut sp = NativePath::compose(vec![Segment::Spline(
            Spline3::new(&[
                Vec3::zeros(),
                Vec3::new(0.1, 0.2, 0.0),
                Vec3::new(0.3, 0.1, 0.1),
                Vec3::new(0.4, 0.4, 0.2),
            ])
            .unwrap(),
        )])
        .unwrap();
        sp.orientation = Orientation::slerp(Mat3::identity(), crate::math::rot_y(0.8));
        for s in [0.01, 0.2, 0.35, 0.5] {
            fd_check(&sp, s);
        }
        // A kink is refused.
        let bad = NativePath::compose(vec![
            Segment::line(Vec3::zeros(), Vec3::x()).unwrap(),
            Segment::line(Vec3::x(), Vec3::new(1.0, 1.0, 0.0)).unwrap(),
        ]);
        assert!(bad.unwrap_err().contains("tangent-continuous"));
    }

    #[test]
    fn natural_spline_is_c2_and_interpolates() {
        let sp = Spline1::new(vec![0.0, 0.3, 0.7, 1.0], vec![1.0, -0.5, 0.2, 0.9]);
        for (t, y) in [(0.0, 1.0), (0.3, -0.5), (0.7, 0.2), (1.0, 0.9)] {
            assert!((sp.eval(t).0 - y).abs() < 1e-14);
        }
        for knot in [0.3, 0.7] {
            let (l, r) = (sp.eval(knot - 1e-9), sp.eval(knot + 1e-9));
            assert!((l.1 - r.1).abs() < 1e-6 && (l.2 - r.2).abs() < 1e-6, "C² at {knot}");
        }
        assert!(sp.eval(0.0).2.abs() < 1e-14 && sp.eval(1.0).2.abs() < 1e-14);
    }
}
