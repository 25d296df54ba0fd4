//! Compiles a path closure to native code (`native.rs`) when its body is a pure
//! expression of s: `let`s and one point `#{ position: [x, y, z], rotation: R }` or
//! `[x, y, z]`, built from numbers, s, the closure's captured constants, arithmetic
//! and the script's math and rotation functions. Anything else — branches, loops,
//! assignments, calls of script functions or closures, printing, indexing — is
//! refused (None) and the path stays with the interpreter, which then also reports
//! any error it raises. What compiles is checked against the interpreter's own result
//! before it is used (`ScriptPath::new`).

use super::native::{Code, MAX_ARRAY, Op, Program, Val, arity_ok, fold};
use crate::api::math::{AXIS_ROTATIONS, JET_ARITH, JET_FUNCTIONS, axis_angle, unit_axis};
use rhai::{AST, ASTNode, Expr, FnPtr, Stmt};

/// What a name in the body stands for.
enum Name {
    S,
    /// A value the closure captured, converted when the body reads it.
    Captured(rhai::Dynamic),
    Value(Val),
    Local(usize),
}

struct Compiler<'a> {
    ast: &'a AST,
    /// Innermost last: the body's `let`s after the closure's parameters.
    names: Vec<(String, Name)>,
    lets: Vec<Code>,
    point: Option<([Code; 3], Option<Code>)>,
}

/// The closure `f` of `ast` as a program, if it lies in the subset.
pub(crate) fn compile(ast: &AST, f: &FnPtr) -> Option<Program> {
    let n = f.curry().len() + 1;
    let def = ast.shared_lib().get_script_fn(f.fn_name(), n)?;
    let mut names = Vec::new();
    for (k, p) in def.params.iter().enumerate() {
        // Captured values come first (curried), s last.
        let name = if k + 1 == n { Name::S } else { Name::Captured(f.curry()[k].clone()) };
        names.push((p.to_string(), name));
    }
    let mut c = Compiler { ast, names, lets: Vec::new(), point: None };
    // The body alone: an AST of just this function, walked statement by statement.
    // (`clone_functions_only_filtered` keeps every function in rhai 1.27: retain instead.)
    let mut body = ast.clone_functions_only();
    body.retain_functions(|_, _, name, k| name == f.fn_name() && k == n);
    if body.iter_fn_def().count() != 1 {
        return None;
    }
    let mut ok = true;
    body.walk(&mut |path: &[ASTNode]| {
        if let [ASTNode::Stmt(st)] = path {
            ok = c.stmt(st).is_some();
        }
        ok
    });
    let (position, rotation) = c.point.take().filter(|_| ok)?;
    Some(Program { lets: c.lets, position, rotation })
}

impl Compiler<'_> {
    fn stmt(&mut self, st: &Stmt) -> Option<()> {
        if self.point.is_some() {
            return None; // statements after the value
        }
        match st {
            Stmt::Noop(_) => {}
            Stmt::Var(x, _, _) => {
                let (ident, e, _) = &**x;
                let name = match self.expr(e)? {
                    Code::Const(v) => Name::Value(v),
                    code => {
                        self.lets.push(code);
                        Name::Local(self.lets.len() - 1)
                    }
                };
                self.names.push((ident.name.to_string(), name));
            }
            Stmt::Expr(e) => self.point = Some(self.point_of(e)?),
            Stmt::Return(Some(e), _, _) => self.point = Some(self.point_of(e)?),
            _ => return None,
        }
        Some(())
    }

    /// The body's value: a point literal.
    fn point_of(&mut self, e: &Expr) -> Option<([Code; 3], Option<Code>)> {
        match e {
            Expr::Array(items, _) => Some((self.position(items)?, None)),
            Expr::Map(x, _) => {
                let (mut pos, mut rot) = (None, None);
                for (k, v) in &x.0 {
                    match k.name.as_str() {
                        "position" if pos.is_none() => match v {
                            Expr::Array(items, _) => pos = Some(self.position(items)?),
                            _ => return None,
                        },
                        "rotation" if rot.is_none() => rot = Some(self.expr(v)?),
                        _ => return None,
                    }
                }
                Some((pos?, rot))
            }
            _ => None,
        }
    }

    fn position(&mut self, items: &[Expr]) -> Option<[Code; 3]> {
        let [x, y, z] = items else { return None };
        Some([self.expr(x)?, self.expr(y)?, self.expr(z)?])
    }

    fn expr(&mut self, e: &Expr) -> Option<Code> {
        Some(match e {
            Expr::FloatConstant(x, _) => Code::Const(Val::Num(**x)),
            Expr::IntegerConstant(i, _) => Code::Const(Val::Int(*i)),
            Expr::DynamicConstant(d, _) => Code::Const(Val::from_dynamic(d)?),
            Expr::Array(items, _) if items.len() <= MAX_ARRAY => {
                let v = items.iter().map(|i| match self.expr(i)? {
                    Code::Const(v) => Some(v),
                    _ => None,
                });
                Code::Const(Val::Array(v.collect::<Option<_>>()?))
            }
            Expr::Variable(x, _, _) => {
                let (_, name, ns, _) = &**x;
                if !ns.is_empty() {
                    return None;
                }
                match &self.names.iter().rev().find(|(n, _)| n == name.as_str())?.1 {
                    Name::S => Code::S,
                    Name::Captured(d) => Code::Const(Val::from_dynamic(d)?),
                    Name::Value(v) => Code::Const(v.clone()),
                    Name::Local(k) => Code::Local(*k),
                }
            }
            Expr::FnCall(call, _) => {
                if !call.namespace.is_empty() || call.capture_parent_scope || !arity_ok(call.args.len()) {
                    return None;
                }
                let (name, n) = (call.name.as_str(), call.args.len());
                // A script function of the same name and arity is what the call runs.
                if self.ast.shared_lib().iter_script_fn_info().any(|(_, _, f, k, _)| f == name && k == n) {
                    return None;
                }
                match (name, n) {
                    ("PI", 0) => return Some(Code::Const(Val::Num(std::f64::consts::PI))),
                    ("identity", 0) => return Some(Code::Const(Val::Rot(Box::new(cotopp::math::Mat3::identity())))),
                    _ => {}
                }
                let mut args: Vec<Code> = call.args.iter().map(|a| self.expr(a)).collect::<Option<_>>()?;
                let op = match (name, n) {
                    ("-", 1) => Op::Neg,
                    ("+", 1) => Op::Plus,
                    ("deg", 1) => Op::Deg,
                    ("rpy", 3) => Op::Rpy,
                    ("axis_angle", 2) => {
                        let Code::Const(axis) = args.remove(0) else { return None };
                        if let Code::Const(angle) = &args[0] {
                            let Val::Array(_) = &axis else { return None };
                            let r = axis_angle(axis.to_dynamic().cast(), angle.to_dynamic()).ok()?;
                            return Some(Code::Const(Val::from_dynamic(&r)?));
                        }
                        let Val::Array(_) = &axis else { return None };
                        Op::AxisAngle(unit_axis(axis.to_dynamic().cast()).ok()?)
                    }
                    (_, 1) if let Some(k) = JET_FUNCTIONS.iter().position(|f| f.0 == name) => Op::Fn1(k),
                    (_, 1) if let Some(k) = AXIS_ROTATIONS.iter().position(|f| f.0 == name) => Op::AxisRot(k),
                    (_, 2) if let Some(&(_, op, num_first)) = JET_ARITH.iter().find(|f| f.0 == name) => {
                        Op::Arith { op, num_first }
                    }
                    _ => return None,
                };
                let consts: Option<Vec<Val>> = args
                    .iter()
                    .map(|a| match a {
                        Code::Const(v) => Some(v.clone()),
                        _ => None,
                    })
                    .collect();
                match consts {
                    Some(v) => Code::Const(fold(op, &v)?),
                    None => Code::Call(op, args),
                }
            }
            _ => return None,
        })
    }
}
