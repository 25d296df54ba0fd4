//! Compiled paths against the interpreter: the same bits wherever both run, and the
//! interpreter wherever the body leaves the subset.

use super::*;
use crate::engine::{Budget, sandboxed};
use std::sync::Mutex;

/// The closure `src` ends with (or the path of the task it builds) over s in [0, 1].
fn path_of(src: &str) -> ScriptPath {
    path_in(src, None)
}

fn path_in(src: &str, dir: Option<&std::path::Path>) -> ScriptPath {
    let budget = Arc::new(Budget::default());
    let sink: crate::engine::PrintSink = Arc::new(|_| {});
    let engine = sandboxed(dir, budget.clone(), sink, Arc::new(Mutex::new(Vec::new())), Default::default());
    let ast = engine.compile(src).unwrap_or_else(|e| panic!("{src}: {e}"));
    let out: Dynamic = engine.eval_ast(&ast).unwrap_or_else(|e| panic!("{src}: {e}"));
    let f = match out.try_cast::<crate::api::TaskBuilder>() {
        Some(t) => match t.path {
            Some(crate::api::PathSpec::Script(f)) => f,
            _ => panic!("the task's path is no script function"),
        },
        None => engine.eval_ast::<FnPtr>(&ast).unwrap(),
    };
    ScriptPath::new(Arc::new(engine), Arc::new(ast), f, budget, (0.0, 1.0))
}

/// s values across and beyond [0, 1], none of them a probe.
fn samples() -> impl Iterator<Item = f64> {
    (0..=40).map(|k| -0.3 + 1.6 * k as f64 / 40.0 + 1e-3)
}

/// Every operation of the subset, on every kind of operand it takes.
const COMPILED: &[&str] = &[
    "|s| [s, 2 * s, s * 2]",
    "|s| [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22]",
    "|s| [s + 1, 1 + s, s - 1]",
    "|s| [1 - s, s / 3, 3 / (s + 2)]",
    "|s| [s ** 2, s ** 2.5, 2 ** s]",
    "|s| [pow(s, 3), pow(s + 1, s), (s + 1) ** (s + 0.5)]",
    "|s| [s + 1.5, 1.5 + s, s - 0.25]",
    "|s| [1.5 - s, s / 0.7, 0.7 / (s + 2.0)]",
    "|s| [-s, +s, -(s * s)]",
    "|s| [atan(s, 2.0), atan(1, s + 2), atan(s, s + 3)]",
    "|s| [atan(2.0, s + 1), atan(s, 4), atan(0.5)]",
    "|s| [sin(s) + cos(s), tan(s), sqrt(s + 1)]",
    "|s| [exp(s), ln(s + 2), asin(s / 3)]",
    "|s| [acos(s / 3), atan(s), sinh(s)]",
    "|s| [cosh(s), tanh(s), abs(s - 0.5)]",
    "|s| [sin(0.3) * s, cos(PI() / 5) + s, sqrt(2.0) * abs(-1.5) + s]",
    "|s| [exp(1.0) * ln(3.0) * s, 2.0 ** 0.5 * s, (1.5 ** 2) * s]",
    "|s| [(2 ** 0.5) * s, (0.5 ** 2) * s, deg(30) * s + deg(12.5)]",
    "|s| [atan(1.0, 2.0) * s, -2.5 * s, (1.0 + 2) * (3 - 0.5) * (4 / 8.0) * s]",
    "|s| #{ position: [s, 0.0, 0.0], rotation: rot_z(s) }",
    "|s| #{ position: [s, 0, 0], rotation: rot_x(2 * s) * rot_y(0.3) }",
    "|s| #{ rotation: rot_y(0.2) * rot_x(s) * rot_z(1), position: [0.1, 0.2, s] }",
    "|s| #{ position: [s, s, s], rotation: rot_x(s) * rot_y(s) }",
    "|s| #{ position: [s, s, s], rotation: rot_x(0.1) * rot_y(2) }",
    "|s| #{ position: [s, s, s], rotation: identity() }",
    "|s| #{ position: [s, s, s], rotation: rpy(s, 0.2, 1) }",
    "|s| #{ position: [s, s, s], rotation: rpy(0.1, -s, s * s) * rpy(0.1, 0.2, 0.3) }",
    "|s| #{ position: [s, s, s], rotation: axis_angle([1, 2, 2], s) }",
    "|s| #{ position: [s, s, s], rotation: axis_angle([0.0, 0.3, 0.4], 0.7) * axis_angle([1, 0, 0], -2 * s) }",
    "|s| { let a = 2.0 * s; let b = a * a; [a, b, a + b] }",
    "|s| { let k = 3; let a = s * k; return [a, k, 1.0]; }",
    "|s| { let a = 1.0; let a = a + s; let r = rot_z(a); #{ position: [a, a, a], rotation: r } }",
    "let k = 0.5; let r0 = rot_x(0.1); |s| #{ position: [k * s, k, 1], rotation: r0 * rot_z(PI() * s / 6.0) }",
    "let k = 2; let arr = [1.0, 2.0, 3.0]; |s| #{ position: [k * s, s, s], rotation: axis_angle(arr, s) }",
    "let t = #{ anything: 1 }; let m = 1.5; |s| [m * s, s, s]",
    "|s| { [s, s, s]; }",
];

#[test]
fn every_operation_of_the_subset_compiles_and_gives_the_scripts_bits() {
    for src in COMPILED {
        let p = path_of(src);
        assert!(p.is_compiled(), "{src} should compile");
        for s in samples() {
            let (native, script) = (p.compiled.as_ref().unwrap().point(s).unwrap(), p.run(s).unwrap());
            assert!(same_bits(&native, &script), "{src} at s = {s}: {native:?} against {script:?}");
        }
    }
}

#[test]
fn the_shipped_scripts_paths_compile() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/");
    for name in ["paper1989.rhai", "paper1989-6dof.rhai", "paper1989-urdf.rhai", "three-arms.rhai"] {
        let src = std::fs::read_to_string(format!("{dir}{name}")).unwrap();
        assert!(path_in(&src, Some(std::path::Path::new(dir))).is_compiled(), "{name}");
    }
}

/// Bodies outside the subset: each stays with the interpreter.
const INTERPRETED: &[&str] = &[
    "|s| if s < 0.5 { [s, 0.0, 0.0] } else { [0.5, s - 0.5, 0.0] }",
    "|s| [s.value, 0.0, 0.0]",
    "|s| [s.sin(), 0.0, 0.0]",
    "fn sin(x) { x * 2.0 } |s| [sin(s), 0.0, 0.0]",
    "fn helper(x) { x * 2.0 } |s| [helper(s), 0.0, 0.0]",
    "let n = 0; |s| { n += 1; [s, n, 0.0] }",
    "|s| { print(\"x\"); [s, 0.0, 0.0] }",
    "|s| { let v = [s, 1.0, 2.0]; v }",
    "|s| { let a = [s, 1.0, 2.0]; [a[0], a[1], a[2]] }",
    "|s| { let x = s; for i in 0..3 { x = x * s; } [x, 0.0, 0.0] }",
    "|s| { let k = 2; [s * (k * 3), 0.0, 0.0] }",
    "|s| [s % 2.0, 0.0, 0.0]",
    "let g = |x| x * 2.0; |s| [g.call(s), 0.0, 0.0]",
    "|s| #{ position: [s, 0.0, 0.0], rotation: rot_z(s), extra: 1 }",
    "|s| #{ rotation: rot_z(s) }",
    "|s| [s, 0.0]",
    "|s| #{ position: [s, 0.0, 0.0], rotation: 1.0 }",
    "|s| [sin(1), s, s]",
    "|s| [pow(2.0, s), s, s]",
    "let big = []; big.pad(100, 1.0); |s| #{ position: [s, s, s], rotation: axis_angle(big, s) }",
    "|s| { let g = |x| x; [s, s, s] }",
    "fn PI() { 3.0 } |s| [PI() * s, s, s]",
    "|s| [global::X, s, s]",
];

#[test]
fn bodies_outside_the_subset_stay_with_the_interpreter() {
    for src in INTERPRETED {
        let p = path_of(src);
        assert!(!p.is_compiled(), "{src} should not compile");
    }
}

#[test]
fn a_captured_counter_still_counts_each_run() {
    // The interpreter runs the body each time: the counter shows it.
    let p = path_of("let n = 0; |s| { n += 1; [s, n, 0.0] }");
    let ys: Vec<f64> = (0..3).map(|_| p.eval(0.25).unwrap().pos.y).collect();
    assert_eq!(ys[2] - ys[0], 2.0, "{ys:?}");
}

#[test]
fn a_script_function_shadowing_a_builtin_is_what_runs() {
    let p = path_of("fn sin(x) { x * 2.0 } |s| [sin(s), 0.0, 0.0]");
    assert_eq!(p.eval(0.25).unwrap().pos.x, 0.5);
    assert_eq!(p.eval(0.25).unwrap().dpos.x, 2.0);
}

#[test]
fn a_constant_rotation_the_script_refuses_keeps_its_error() {
    let p = path_of("|s| #{ position: [s, 0.0, 0.0], rotation: rot_z(1.0 / 0.0) * rot_z(s) }");
    assert!(!p.is_compiled());
    let e = p.eval(0.5).unwrap_err();
    assert!(e.contains("rot_z: the angle must be a finite number"), "{e}");
}
