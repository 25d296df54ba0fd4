//! A path function as native code: the values and operations of the subset that
//! `compile.rs` accepts, computed by the same functions the script's calls run
//! (`crate::api::math`), so a compiled path gives the script's bits at a fraction of
//! the interpreter's cost (≈ 45 % of a plan's instructions for `scripts/paper1989.rhai`).

use crate::api::math::{AXIS_ROTATIONS, Arith, JET_FUNCTIONS, axis_angle_jets, axis_rotation, rpy, rpy_jets};
use crate::values::Rotation;
use cotopp::math::{Mat3, Vec3};
use cotopp::task::PathPoint;
use cotopp::task::jet::{Jet, JetRot};
use cotopp::task::segments::point_from_jets;
use rhai::Dynamic;

/// A value in a compiled path: a number, an integer, a jet, a rotation constant or
/// of s, or a constant array (an axis, say).
#[derive(Clone, Debug)]
pub(crate) enum Val {
    Num(f64),
    Int(i64),
    Jet(Jet),
    // Boxed: jets are what paths compute most, and a small value moves cheaply.
    Rot(Box<Mat3>),
    JetRot(Box<JetRot>),
    Array(Vec<Val>),
}

impl Val {
    /// The script value this stands for (constants captured by the closure).
    pub(crate) fn from_dynamic(d: &Dynamic) -> Option<Val> {
        let d = d.flatten_clone();
        if let Ok(x) = d.as_float() {
            return Some(Val::Num(x));
        }
        if let Ok(i) = d.as_int() {
            return Some(Val::Int(i));
        }
        if let Some(j) = d.clone().try_cast::<Jet>() {
            return Some(Val::Jet(j));
        }
        if let Some(r) = d.clone().try_cast::<Rotation>() {
            return Some(Val::Rot(Box::new(r.0)));
        }
        if let Some(r) = d.clone().try_cast::<JetRot>() {
            return Some(Val::JetRot(Box::new(r)));
        }
        // Arrays serve as axes here: a long one is no constant of a compiled path.
        let a = d.try_cast::<rhai::Array>().filter(|a| a.len() <= MAX_ARRAY)?;
        a.iter().map(Val::from_dynamic).collect::<Option<Vec<_>>>().map(Val::Array)
    }

    pub(crate) fn to_dynamic(&self) -> Dynamic {
        match self {
            Val::Num(x) => Dynamic::from(*x),
            Val::Int(i) => Dynamic::from(*i),
            Val::Jet(j) => Dynamic::from(*j),
            Val::Rot(m) => Dynamic::from(Rotation(**m)),
            Val::JetRot(r) => Dynamic::from(**r),
            Val::Array(a) => Dynamic::from(a.iter().map(Val::to_dynamic).collect::<rhai::Array>()),
        }
    }

    /// As the script's `as_jet` reads a number or jet.
    fn jet(&self) -> Option<Jet> {
        match self {
            Val::Jet(j) => Some(*j),
            Val::Num(x) => Some(Jet::constant(*x)),
            Val::Int(i) => Some(Jet::constant(*i as f64)),
            _ => None,
        }
    }
}

/// An operation of the subset. Each holds what the script's overloads of one name
/// and arity do; `apply` refuses (None) any combination of values the script has no
/// overload for, which then stays with the interpreter.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Op {
    /// `+ - * / **`, `pow`, `atan(y, x)`; `num_first`: number ⊗ jet exists too.
    Arith {
        op: Arith,
        num_first: bool,
    },
    Neg,
    Plus,
    /// An entry of `JET_FUNCTIONS`.
    Fn1(usize),
    /// An entry of `AXIS_ROTATIONS`.
    AxisRot(usize),
    Rpy,
    /// `axis_angle(axis, angle)` with a constant axis, already normalised.
    AxisAngle(Vec3),
    Deg,
}

/// Rhai's own arithmetic on two floats (an integer operand converts to f64).
fn float_arith(op: Arith, a: f64, b: f64) -> Option<f64> {
    Some(match op {
        Arith::Add => a + b,
        Arith::Sub => a - b,
        Arith::Mul => a * b,
        Arith::Div => a / b,
        Arith::Pow => a.powf(b),
        Arith::Atan2 => a.atan2(b),
    })
}

/// `op` on `args`, or None where the script has no such overload (or would raise an
/// error: those stay with the interpreter, which reports them).
pub(crate) fn apply(op: Op, args: &[Val]) -> Option<Val> {
    Some(match (op, args) {
        (Op::Arith { op, num_first }, [a, b]) => match (a, b) {
            (Val::Jet(x), Val::Jet(y)) => Val::Jet(op.jets(*x, *y)),
            (Val::Jet(x), Val::Num(y)) => Val::Jet(op.jet_num(*x, *y)),
            (Val::Jet(x), Val::Int(y)) => Val::Jet(op.jet_num(*x, *y as f64)),
            (Val::Num(x), Val::Jet(y)) if num_first => Val::Jet(op.num_jet(*x, *y)),
            (Val::Int(x), Val::Jet(y)) if num_first => Val::Jet(op.num_jet(*x as f64, *y)),
            // Only `pow` lacks number ⊗ jet; `pow` and `atan` of two floats are Rhai's
            // library functions, which the verification against the script checks.
            (Val::Num(x), Val::Num(y)) if num_first => Val::Num(float_arith(op, *x, *y)?),
            (Val::Num(x), Val::Int(y)) if num_first && op != Arith::Atan2 => Val::Num(float_arith(op, *x, *y as f64)?),
            (Val::Int(x), Val::Num(y)) if num_first && op != Arith::Atan2 => Val::Num(float_arith(op, *x as f64, *y)?),
            (Val::Rot(x), Val::Rot(y)) if op == Arith::Mul => Val::Rot(Box::new(**x * **y)),
            (Val::JetRot(x), Val::JetRot(y)) if op == Arith::Mul => Val::JetRot(Box::new(**x * **y)),
            (Val::JetRot(x), Val::Rot(y)) if op == Arith::Mul => Val::JetRot(Box::new(**x * JetRot::constant(y))),
            (Val::Rot(x), Val::JetRot(y)) if op == Arith::Mul => Val::JetRot(Box::new(JetRot::constant(x) * **y)),
            _ => return None,
        },
        (Op::Neg, [Val::Jet(x)]) => Val::Jet(-*x),
        (Op::Neg, [Val::Num(x)]) => Val::Num(-*x),
        (Op::Plus, [Val::Jet(x)]) => Val::Jet(*x),
        (Op::Fn1(k), [Val::Jet(x)]) => Val::Jet(JET_FUNCTIONS[k].1(*x)),
        (Op::Fn1(k), [Val::Num(x)]) => Val::Num(JET_FUNCTIONS[k].2(*x)),
        (Op::AxisRot(k), [Val::Jet(x)]) => Val::JetRot(Box::new(AXIS_ROTATIONS[k].2(*x))),
        (Op::AxisRot(k), [Val::Num(x)]) => {
            Val::Rot(Box::new(axis_rotation(AXIS_ROTATIONS[k].0, AXIS_ROTATIONS[k].1, *x).ok()?.0))
        }
        (Op::AxisRot(k), [Val::Int(x)]) => Val::Rot(Box::new(AXIS_ROTATIONS[k].1(*x as f64))),
        (Op::Rpy, [r, p, y]) if args.iter().any(|v| matches!(v, Val::Jet(_))) => {
            // Of constants alone, `fold` runs the script's own `rpy`, which checks them.
            let (r, p, y) = (r.jet()?, p.jet()?, y.jet()?);
            Val::JetRot(Box::new(rpy_jets(r, p, y)))
        }
        (Op::AxisAngle(ax), [Val::Jet(a)]) => Val::JetRot(Box::new(axis_angle_jets(ax, *a))),
        (Op::Deg, [Val::Num(x)]) => Val::Num(x.to_radians()),
        (Op::Deg, [Val::Int(x)]) => Val::Num((*x as f64).to_radians()),
        _ => return None,
    })
}

/// Folds `op` on constants through the script's own functions where they are more
/// than arithmetic (their checks and errors included): None if the script would
/// refuse them.
pub(crate) fn fold(op: Op, args: &[Val]) -> Option<Val> {
    match (op, args) {
        (Op::Rpy, [r, p, y]) => Val::from_dynamic(&rpy(r.to_dynamic(), p.to_dynamic(), y.to_dynamic()).ok()?),
        _ => apply(op, args),
    }
}

/// A compiled expression of s.
#[derive(Debug)]
pub(crate) enum Code {
    Const(Val),
    /// The path parameter, a jet.
    S,
    /// A `let` of the function's body, by its index.
    Local(usize),
    Call(Op, Vec<Code>),
}

/// A path function compiled: its `let`s in order, then the point it returns.
#[derive(Debug)]
pub(crate) struct Program {
    pub lets: Vec<Code>,
    pub position: [Code; 3],
    pub rotation: Option<Code>,
}

/// The longest constant array a compiled path holds.
pub(crate) const MAX_ARRAY: usize = 16;

/// The most arguments an operation takes (`rpy`).
const MAX_ARGS: usize = 3;

impl Program {
    fn eval(&self, c: &Code, s: Jet, locals: &[Val]) -> Option<Val> {
        match c {
            Code::Const(v) => Some(v.clone()),
            Code::S => Some(Val::Jet(s)),
            Code::Local(k) => locals.get(*k).cloned(),
            Code::Call(op, args) => {
                // On the stack: a path point is dozens of these, none allocates.
                let mut v: [Val; MAX_ARGS] = [Val::Int(0), Val::Int(0), Val::Int(0)];
                for (slot, a) in v.iter_mut().zip(args) {
                    *slot = self.eval(a, s, locals)?;
                }
                apply(*op, v.get(..args.len())?)
            }
        }
    }

    /// The path's point at s, as `ScriptPath` converts the script's result; None if a
    /// value falls outside the subset (compilation probes for this, so it does not).
    pub(crate) fn point(&self, s: f64) -> Option<PathPoint> {
        let s = Jet::var(s);
        let mut locals = Vec::with_capacity(self.lets.len());
        for c in &self.lets {
            let v = self.eval(c, s, &locals)?;
            locals.push(v);
        }
        let mut p = [Jet::default(); 3];
        for (pk, c) in p.iter_mut().zip(&self.position) {
            *pk = self.eval(c, s, &locals)?.jet()?;
        }
        let r = match &self.rotation {
            None => JetRot::constant(&Mat3::identity()),
            Some(c) => match self.eval(c, s, &locals)? {
                Val::JetRot(r) => *r,
                Val::Rot(m) => JetRot::constant(&m),
                _ => return None,
            },
        };
        Some(point_from_jets(&p, &r))
    }
}

/// `args.len()` fits an operation.
pub(crate) fn arity_ok(n: usize) -> bool {
    n <= MAX_ARGS
}
