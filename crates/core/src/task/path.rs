//! The object's path X_o(s) (paper eq. 1) with exact first and second derivatives.

use crate::math::{Mat3, Vec3, rot_z};
use std::f64::consts::PI;

/// Pose of the object frame at one s, with derivatives in s (world frame).
#[derive(Clone, Copy, Debug)]
pub struct PathPoint {
    /// P_o(s) \[m]…
    pub pos: Vec3,
    /// …dP_o/ds…
    pub dpos: Vec3,
    /// …and d²P_o/ds².
    pub ddpos: Vec3,
    /// Rot(s): object orientation in the world.
    pub rot: Mat3,
    /// ω'(s): angular velocity per unit ṡ, dRot/ds = S(ω')·Rot \[rad].
    pub omega: Vec3,
    /// dω'/ds \[rad].
    pub domega: Vec3,
}

/// A path of the object frame over s ∈ [s_start, s_end]. Fallible: a scripted path
/// can fail at some s, and that must reach the user as an error naming s.
pub trait ObjectPath: Send + Sync {
    /// The path's point and jets at s, or why it fails there.
    fn eval(&self, s: f64) -> Result<PathPoint, String>;

    /// The s interval the path is defined on, if it has one (native paths: [0, length]);
    /// a task's s range must lie inside it. None: any s the function accepts.
    fn domain(&self) -> Option<(f64, f64)> {
        None
    }

    /// A plan begins: a scripted path's budget of operations is full again.
    fn begin_plan(&self) {}

    /// The s (increasing) where the path is C² but its third derivative jumps: the
    /// inner knots of its cubic splines. The torques' coefficients have kinks there
    /// (q″ does), so each becomes a node that interpolation never reaches across.
    fn knots(&self) -> Vec<f64> {
        Vec::new()
    }

    /// The path at many s (once each); on failure, the s that failed and why.
    /// Scripted paths override this to evaluate the grid in a few script runs.
    fn eval_many(&self, s: &[f64]) -> Result<Vec<PathPoint>, (f64, String)> {
        let mut out = Vec::with_capacity(s.len());
        for &v in s {
            out.push(self.eval(v).map_err(|e| (v, e))?);
        }
        Ok(out)
    }
}

/// Paper eq. 28 as docs/reference-task.md reads it:
/// P_o(s) = (0.11 s + 0.22, 0.33 sin(πs/3) + 0.22, 0.22), Rot(s) = Rz(πs/6).
#[derive(Clone, Copy, Debug, Default)]
pub struct PaperPath;

impl PaperPath {
    /// The path at s (never fails).
    pub fn point(&self, s: f64) -> PathPoint {
        let w = PI / 3.0;
        let (sn, cs) = (w * s).sin_cos();
        PathPoint {
            pos: Vec3::new(0.11 * s + 0.22, 0.33 * sn + 0.22, 0.22),
            dpos: Vec3::new(0.11, 0.33 * w * cs, 0.0),
            ddpos: Vec3::new(0.0, -0.33 * w * w * sn, 0.0),
            rot: rot_z(PI * s / 6.0),
            omega: Vec3::new(0.0, 0.0, PI / 6.0),
            domega: Vec3::zeros(),
        }
    }
}

impl ObjectPath for PaperPath {
    fn eval(&self, s: f64) -> Result<PathPoint, String> {
        Ok(self.point(s))
    }
}

/// A path given by a closure (tests, and the scripting layer).
pub struct FnPath<F: Fn(f64) -> PathPoint + Send + Sync>(pub F);

impl<F: Fn(f64) -> PathPoint + Send + Sync> ObjectPath for FnPath<F> {
    fn eval(&self, s: f64) -> Result<PathPoint, String> {
        Ok((self.0)(s))
    }
}

/// A straight line from `a` to `b` over s ∈ [0, 1] with constant orientation.
pub fn line(a: Vec3, b: Vec3, rot: Mat3) -> impl ObjectPath {
    FnPath(move |s| PathPoint {
        pos: a + (b - a) * s,
        dpos: b - a,
        ddpos: Vec3::zeros(),
        rot,
        omega: Vec3::zeros(),
        domega: Vec3::zeros(),
    })
}
