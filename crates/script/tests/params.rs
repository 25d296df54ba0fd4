//! Script parameters: `param(name, default)` gets the value set or the default, in
//! the default's type; what is set must be read; mistakes name the line.

use cotopp_script::params::{Params, Value};
use cotopp_script::{LoadOptions, load_with};
use std::path::{Path, PathBuf};

/// A task script in a folder of its own, built around `head` (which reads the params).
fn script(dir: &str, head: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cotopp-params-{}-{dir}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("task.rhai");
    std::fs::write(
        &path,
        format!(
            r#"{head}
let t = task("p");
t.object = sphere(mass, 0.15);
t.add_arm(#{{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, 0.0, 0.0]) }});
t.path = |s| #{{ position: [0.3, 0.3, 0.22 + lift * s] }};
t
"#
        ),
    )
    .unwrap();
    path
}

fn with(set: &[(&str, Value)]) -> LoadOptions {
    let params: Params = set.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    LoadOptions { params, ..Default::default() }
}

fn err(path: &Path, set: &[(&str, Value)]) -> String {
    match load_with(path, &with(set)) {
        Ok(_) => panic!("{} loaded with {set:?}", path.display()),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = r#"let mass = param("mass", 1.0);
let lift = param("lift", 0.05);
let n = param("n", 2);"#;

#[test]
fn values_set_reach_the_task_in_the_defaults_type() {
    let path = script("values", HEAD);
    let plain = load_with(&path, &Default::default()).unwrap();
    assert_eq!(plain.task.object.mass, 1.0);
    let names: Vec<&str> = plain.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["mass", "lift", "n"], "in the order the script reads them");
    assert!(plain.params.iter().all(|p| p.value == p.default));
    // A number from an integer, from text (a command line); an integer from an integral number.
    let set = with(&[("mass", Value::Integer(3)), ("lift", Value::Text("0.1".into())), ("n", Value::Number(4.0))]);
    let l = load_with(&path, &set).unwrap();
    assert_eq!(l.task.object.mass, 3.0);
    assert_eq!(l.params[2].value, Value::Integer(4));
    let top = l.task.path.eval(1.0).unwrap().pos;
    assert!((top[2] - 0.32).abs() < 1e-15, "the path reads lift = 0.1: {top}");
    // The plan sees the heavier object: slower.
    let opt = cotopp::PlanOptions { grid: 200, ..Default::default() };
    let light = cotopp::plan(&plain.task, &opt).unwrap().duration();
    let heavy =
        cotopp::plan(&load_with(&path, &with(&[("mass", Value::Number(3.0))])).unwrap().task, &opt).unwrap().duration();
    assert!(heavy > light, "{heavy} vs {light}");
}

#[test]
fn mistakes_are_named_with_their_place() {
    let path = script("mistakes", HEAD);
    let file = path.display().to_string();
    let e = err(&path, &[("mas", Value::Number(2.0))]);
    assert_eq!(
        e,
        format!("{file}: parameter 'mas' set but the script does not read it with param(..) (it reads: mass, lift, n)")
    );
    let e = err(&path, &[("mass", Value::Text("heavy".into()))]);
    assert_eq!(e, format!("{file}:1:12: parameter 'mass' must be a number like its default 1.0, got 'heavy'"));
    let e = err(&path, &[("n", Value::Number(2.5))]);
    assert!(e.starts_with(&format!("{file}:3:9: parameter 'n' must be an integer")), "{e}");
    let e = err(&path, &[("mass", Value::Number(f64::INFINITY))]);
    assert!(e.contains("parameter 'mass' must be a finite number"), "{e}");

    let twice = script("twice", &format!("{HEAD}\nlet m2 = param(\"mass\", 2.0);"));
    let e = err(&twice, &[]);
    assert!(e.contains(":4:") && e.contains("param 'mass' is read with two defaults, 1.0 and 2.0"), "{e}");
    let bad = script("badname", &format!("{HEAD}\nlet x = param(\"a-b\", 1.0);"));
    assert!(err(&bad, &[]).contains("'a-b' is not a parameter name"));
    let bad = script("baddefault", &format!("{HEAD}\nlet x = param(\"x\", [1.0]);"));
    assert!(err(&bad, &[]).contains("param 'x': the default must be a finite number, an integer, true/false or text"));
}

#[test]
fn a_parameter_read_again_gets_the_same_value_and_imports_read_them_too() {
    let path = script("import", &format!("{HEAD}\nimport \"geometry\" as g;\nlet again = param(\"mass\", 1.0);"));
    std::fs::write(path.with_file_name("geometry.rhai"), "export const width = param(\"width\", 0.3);\n").unwrap();
    let l = load_with(&path, &with(&[("mass", Value::Number(2.0)), ("width", Value::Number(0.4))])).unwrap();
    let width = l.params.iter().find(|p| p.name == "width").unwrap();
    assert_eq!(width.value, Value::Number(0.4));
    assert_eq!(l.params.iter().filter(|p| p.name == "mass").count(), 1);
}
