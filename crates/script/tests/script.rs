//! Rhai task scripts: they reproduce the built-in tasks, derivatives are exact,
//! the sandbox holds, and errors say where and what.

use cotopp::plan::{PlanOptions, plan};
use cotopp::task::reference::{paper1989, paper1989_6dof};
use cotopp_script::{ScriptError, load, load_str};
use std::path::Path;

fn script(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts").join(name)
}

#[test]
fn paper_scripts_give_exactly_the_builtin_plans() {
    for (file, builtin) in [
        ("paper1989.rhai", paper1989()),
        ("paper1989-6dof.rhai", paper1989_6dof()),
        ("paper1989-urdf.rhai", paper1989()),
    ] {
        let task = load(&script(file)).unwrap_or_else(|e| panic!("{e}"));
        let opt = PlanOptions { grid: 500, ..Default::default() };
        let (a, b) = (plan(&task, &opt).unwrap(), plan(&builtin, &opt).unwrap());
        assert!(
            (a.duration() - b.duration()).abs() < 1e-12 * b.duration(),
            "{file}: {} vs {}",
            a.duration(),
            b.duration()
        );
        // Interior instants: at t = T the torque steps from the last deceleration to
        // holding, and the two durations may differ in the last bit.
        for k in 0..20 {
            let t = a.duration() * k as f64 / 20.0;
            let (x, y) = (a.sample(t), b.sample(t));
            for (p, q) in x.arms.iter().zip(&y.arms) {
                for (u, v) in p.tau.iter().zip(&q.tau) {
                    assert!((u - v).abs() < 1e-9, "{file} t={t}: {u} vs {v}");
                }
            }
        }
    }
}

const ARM: &str =
    "t.object = sphere(1.0, 0.1); t.add_arm(#{ robot: puma560_3dof(), grasp: point_grasp([0.0, 0.0, 0.0]) });";

#[test]
fn jet_paths_have_exact_derivatives() {
    let src = format!(
        "let t = task(\"jets\"); {ARM}
         t.path = |s| #{{ position: [sin(2.0 * s), exp(s) * s ** 2, sqrt(1 + s) / (2 - s)], rotation: rpy(s, 2 * s, s * s) }};
         t"
    );
    let task = load_str(&src, "jets.rhai", None).unwrap();
    for s in [0.1, 0.45, 0.9] {
        let p = task.path.eval(s).unwrap();
        // Analytic derivatives of the position.
        let e = s.exp();
        let q = (1.0 + s).sqrt();
        let f = |s: f64| (1.0 + s).sqrt() / (2.0 - s);
        let f1 = 0.5 / (q * (2.0 - s)) + q / (2.0 - s).powi(2);
        let h = 1e-4;
        let f2 = (f(s + h) - 2.0 * f(s) + f(s - h)) / (h * h);
        let d = [2.0 * (2.0 * s).cos(), e * (s * s + 2.0 * s), f1];
        let dd = [-4.0 * (2.0 * s).sin(), e * (s * s + 4.0 * s + 2.0), f2];
        for k in 0..3 {
            assert!((p.dpos[k] - d[k]).abs() < 1e-12, "s={s} d{k}");
            assert!(
                (p.ddpos[k] - dd[k]).abs() < if k == 2 { 1e-6 } else { 1e-12 },
                "s={s} dd{k}: {} vs {}",
                p.ddpos[k],
                dd[k]
            );
        }
        // Angular velocity of Rz(s²)·Ry(2s)·Rx(s) against finite differences of the rotation.
        let (a, b) = (task.path.eval(s - h).unwrap(), task.path.eval(s + h).unwrap());
        let w = cotopp::math::rotation_vector(&(b.rot * a.rot.transpose())) / (2.0 * h);
        assert!((w - p.omega).norm() < 1e-7, "s={s}: {w:?} vs {:?}", p.omega);
        assert!(((b.omega - a.omega) / (2.0 * h) - p.domega).norm() < 1e-6);
    }
}

/// The reference path eased in and out by smootherstep (σ = s³(10 − 15s + 6s²)): P′ and
/// P″ vanish at both ends, and there the orientation's jets, rounding of zero, were
/// once judged against their own size: "the path jumps at s = 0.999992: its
/// orientation changes by 7.21645e-16 rad at once". A smooth path samples.
#[test]
fn a_path_eased_to_rest_at_its_ends_is_no_jump() {
    let src = r#"let t = task("eased"); t.object = sphere(1.0, 0.15);
         t.add_arm(#{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
         t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });
         t.path = |s| { let e = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
             #{ position: [0.11 * e + 0.22, 0.33 * sin(PI() * e / 3.0) + 0.22, 0.22], rotation: rot_z(PI() * e / 6.0) } };
         t"#;
    let task = load_str(src, "eased.rhai", None).unwrap();
    for n in [100, 1000, 4000] {
        task.sample(n, 1.0).unwrap_or_else(|e| panic!("N = {n}: {e}"));
    }
}

#[test]
fn every_example_script_checks_and_plans() {
    let mut n = 0;
    for entry in std::fs::read_dir(script("")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rhai") {
            let task = load(&path).unwrap_or_else(|e| panic!("{e}"));
            let p = plan(&task, &PlanOptions { grid: 400, ..Default::default() })
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(p.duration().is_finite() && p.duration() > 0.0);
            // Torques re-evaluated at 200 instants stay within the limits.
            for k in 0..=200 {
                let smp = p.sample(p.duration() * k as f64 / 200.0);
                let guess: Vec<_> = p.joint_path(smp.s).iter().map(|j| j.0).collect();
                let st = p.task.evaluate(smp.s, smp.sd, smp.sdd, &guess, &[]).unwrap();
                let mut row = 0;
                for (a, arm) in p.task.arms.iter().enumerate() {
                    for j in arm.robot.active_joints() {
                        let lim = p.labels()[row].limit;
                        assert!(
                            st[a].tau[j].abs() <= lim * 1.002,
                            "{}: |τ| = {} > {lim}",
                            path.display(),
                            st[a].tau[j].abs()
                        );
                        row += 1;
                    }
                }
            }
            n += 1;
        }
    }
    assert!(n >= 4, "found only {n} scripts");
}

/// `src` with every arm's `seed: …,` entry taken out (an arm's seed is then its zero
/// pose).
fn without_seeds(src: &str) -> String {
    let mut out = String::new();
    let mut rest = src;
    while let Some(at) = rest.find("seed: ") {
        out.push_str(&rest[..at]);
        // To the entry's comma, outside brackets and parentheses.
        let tail = &rest[at..];
        let mut depth = 0i32;
        let end = tail
            .char_indices()
            .find(|&(_, ch)| {
                depth += match ch {
                    '(' | '[' => 1,
                    ')' | ']' => -1,
                    _ => 0,
                };
                ch == ',' && depth == 0
            })
            .map(|(k, _)| k)
            .expect("a seed without a comma after it");
        rest = tail[end + 1..].trim_start_matches(' ');
    }
    out.push_str(rest);
    out
}

#[test]
fn arms_without_seeds_start_within_their_limits() {
    // Every arm of the example scripts without its seed: from the zero pose, Newton's
    // iteration ends outside a joint's limits (PUMA 560 joint 2 at −117.6°) or
    // nowhere (the Pandas); the configuration nearest the zero pose within the limits
    // is the start. For the paper's arms it is the one the paper's seeds give.
    for (file, same) in
        [("paper1989.rhai", true), ("paper1989-6dof.rhai", true), ("three-arms.rhai", false), ("two-pandas.rhai", true)]
    {
        let src = std::fs::read_to_string(script(file)).unwrap();
        let bare = without_seeds(&src);
        assert!(!bare.contains("seed:") && bare.len() < src.len(), "{file}: seeds left");
        let opt = PlanOptions { grid: 400, ..Default::default() };
        let seeded = plan(&load(&script(file)).unwrap(), &opt).unwrap();
        let task = load_str(&bare, file, Some(&script(""))).unwrap_or_else(|e| panic!("{file}: {e}"));
        let p = plan(&task, &opt).unwrap_or_else(|e| panic!("{file} without seeds: {e}"));
        for (a, arm) in p.task.arms.iter().enumerate() {
            let q = p.joint_path(p.task.s_start)[a].0;
            for (k, j) in arm.robot.active_joints().into_iter().enumerate() {
                let l = &arm.robot.links[j];
                assert!(q[j] >= l.q_min && q[j] <= l.q_max, "{file}: arm {} joint {} at {}", a + 1, k + 1, q[j]);
            }
        }
        if same {
            let (x, y) = (p.duration(), seeded.duration());
            assert!((x - y).abs() < 1e-9 * y, "{file}: T = {x} without seeds, {y} with");
        }
    }
    // Pandas holding points, without seeds or postures: every configuration on their
    // redundancy rule about the zero pose leaves a joint's range (a whole turn, which
    // the rule does not allow, was taken to bring one back and failed again).
    let src = std::fs::read_to_string(script("two-pandas.rhai")).unwrap();
    let bare = without_seeds(&src)
        .replace("posture: ready, ", "")
        .replace("rigid_grasp([0.0, -0.15, 0.05], rot_x(PI()))", "point_grasp([0.0, -0.15, 0.0])")
        .replace("rigid_grasp([0.0, 0.15, 0.05], rot_x(PI()))", "point_grasp([0.0, 0.15, 0.0])");
    assert!(!bare.contains("posture:") && !bare.contains("rigid_grasp"), "{bare}");
    let task = load_str(&bare, "points.rhai", Some(&script(""))).unwrap();
    let e = plan(&task, &PlanOptions { grid: 400, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("arm 1 at s = 0.000000") && e.contains("redundancy rule about its posture"), "{e}");
}

fn script_err(src: &str) -> ScriptError {
    match load_str(src, "bad.rhai", None) {
        Ok(t) => panic!("script loaded as task '{}'", t.name),
        Err(e) => e,
    }
}

fn at_line(e: &ScriptError, want: usize, needle: &str) {
    match e {
        ScriptError::At { file, line, msg, .. } => {
            assert_eq!(file, "bad.rhai");
            assert_eq!(*line, want, "{e}");
            assert!(msg.contains(needle), "{e}");
        }
        other => panic!("no position: {other}"),
    }
}

#[test]
fn errors_name_file_line_and_what_is_wrong() {
    at_line(&script_err("let t = task(\"x\");\nlet = 3;"), 2, "");
    at_line(&script_err("let t = task(\"x\");\nt.object = sphere(-1.0, 0.1);"), 2, "mass must be > 0");
    at_line(
        &script_err(
            "let t = task(\"x\");\n\nt.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0], grasp: point_grasp([0.0, 0.0, 0.0]) });",
        ),
        3,
        "base needs 3 numbers",
    );
    at_line(&script_err("let r = preset(\"abb-irb\");"), 1, "unknown robot preset 'abb-irb'");
    at_line(
        &script_err("let r = robot(\"x\", [#{ d: 0.1, a: 0.0, alpha: 0.0, mas: 2.0 }]);"),
        1,
        "unknown link key 'mas'",
    );
    at_line(&script_err("let t = task(\"x\");\nt.path = 3;"), 2, "task.path must be a function");
    at_line(&script_err("let x = undefined_variable + 1;"), 1, "undefined_variable");
    // Semantic errors about the whole task name the file.
    let e = script_err(&format!("let t = task(\"x\"); {ARM} t"));
    assert!(matches!(&e, ScriptError::File { msg, .. } if msg.contains("no path")), "{e}");
    let e = script_err(
        "let t = task(\"x\"); t.object = sphere(1.0, 0.1); t.add_arm(#{ robot: puma560_3dof(), grasp: rigid_grasp([0.0, 0.0, 0.0], identity()) }); t.path = |s| [s, 0.0, 0.0]; t",
    );
    assert!(e.to_string().contains("rigid grasp"), "{e}");
    let e = script_err("42");
    assert!(e.to_string().contains("must end with the task"), "{e}");
}

#[test]
fn a_value_of_the_wrong_kind_is_named_in_the_scripts_words() {
    // Never the Rust type behind it ("got a cotopp::task::jet::Jet"), and "an array",
    // not "a array".
    let path_err = |path: &str| {
        let task = load_str(&format!("let t = task(\"x\"); {ARM} t.path = |s| {path}; t"), "x.rhai", None).unwrap();
        plan(&task, &PlanOptions { grid: 10, ..Default::default() }).err().unwrap().to_string()
    };
    for (e, kind) in [
        (
            path_err(
                "#{ position: [s, 0.2, 0.3], rotation: matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0 + 0.0 * s]]) }",
            ),
            "got a number that depends on s",
        ),
        (path_err("#{ position: [s, 0.2, 0.3], rotation: [1.0, 0.0, 0.0, 0.0] }"), "rotation is an array"),
        (path_err("#{ position: [s, \"a\", 0.3] }"), "component 2 is a string"),
        (
            script_err("let t = task(\"x\");\nt.path = compose([line([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), #{ a: 1 }]);")
                .to_string(),
            "item 2 is a map",
        ),
        (script_err("let t = task(\"x\");\nt.path = puma560();").to_string(), "got a Robot"),
        (script_err("sphere(1.0, 0.1)").to_string(), "not an Object"),
    ] {
        assert!(e.contains(kind) && !e.contains("::"), "{e}\nwants {kind}");
    }
}

#[test]
fn a_path_that_fails_at_some_s_names_it() {
    let task = load_str(&format!("let t = task(\"x\"); {ARM} t.path = |s| if s > 0.5 {{ throw \"too far\" }} else {{ [0.3, 0.2 + 0.1 * s, 0.3] }}; t"), "x.rhai", None).unwrap();
    let e = plan(&task, &PlanOptions { grid: 10, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("s = 0.6") && e.contains("too far"), "{e}");
}

#[test]
fn sandbox_stops_runaway_and_hostile_scripts() {
    for (src, needle) in [
        ("loop { }", "the script ran more than 5 million operations at once (an endless loop?)"),
        ("fn f(x) { f(x + 1) } f(0)", "calls nest deeper than 48 levels (endless recursion?)"),
        ("let a = []; loop { a.push(1) }", "an array grows past the script's limit of 100000 elements"),
        ("let s = \"x\"; loop { s += s }", "a string grows past the script's limit of 100000 characters"),
        ("eval(\"1\")", "eval"),
        ("import \"../../etc/passwd\" as p;", ""),
        ("open_file(\"/etc/passwd\")", "open_file"),
    ] {
        let t0 = std::time::Instant::now();
        let e = script_err(src).to_string();
        assert!(e.contains(needle), "{src}: {e}");
        // Bounded by the limits, not by a timer: this only guards against a hang.
        assert!(t0.elapsed().as_secs() < 30, "{src} ran {:?}", t0.elapsed());
    }
    // A runaway path function stops too, at the first grid point.
    let task =
        load_str(&format!("let t = task(\"x\"); {ARM} t.path = |s| {{ loop {{ }} }}; t"), "x.rhai", None).unwrap();
    let e = plan(&task, &PlanOptions { grid: 10, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("more than 5 million operations") && e.contains("s = 0"), "{e}");
}

#[test]
fn imports_resolve_only_inside_the_scripts_folder() {
    let dir = std::env::temp_dir().join(format!("cotopp-imports-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    std::fs::write(dir.join("lib/consts.rhai"), "export const MASS = 2.5;").unwrap();
    std::fs::write(dir.join("ok.rhai"), format!("import \"lib/consts\" as c; let t = task(\"x\"); {ARM} t.object = sphere(c::MASS, 0.1); t.path = |s| [0.3, 0.2 + 0.1 * s, 0.3]; t")).unwrap();
    let t = load(&dir.join("ok.rhai")).unwrap();
    assert_eq!(t.object.mass, 2.5);
    let outside = std::env::temp_dir().join(format!("cotopp-outside-{}.rhai", std::process::id()));
    std::fs::write(&outside, "export const X = 1;").unwrap();
    let name = outside.file_stem().unwrap().to_str().unwrap();
    std::fs::write(dir.join("escape.rhai"), format!("import \"../{name}\" as o; 1")).unwrap();
    let e = load(&dir.join("escape.rhai")).err().unwrap().to_string();
    assert!(e.contains("outside the task script's folder"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&outside).ok();
}

#[test]
fn grasp_force_limit_is_read_and_checked() {
    let src = |v: &str| {
        format!(
            "let t = task(\"g\");\nt.object = sphere(1.0, 0.15);\nt.add_arm(#{{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]), grasp_force_limit: {v} }});\nt.add_arm(#{{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) }});\nt.path = |s| #{{ position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22] }};\nt\n"
        )
    };
    let t = load_str(&src("120.0"), "g.rhai", None).unwrap();
    assert_eq!((t.arms[0].grasp_force_limit, t.arms[1].grasp_force_limit), (Some(120.0), None));
    let labels = t.labels();
    assert_eq!(labels.len(), 6 + 3);
    assert_eq!(labels[7].to_string(), "arm 1 grasp force along object y");
    for bad in ["-1.0", "\"strong\""] {
        let e = script_err(&src(bad)).to_string();
        assert!(e.contains("bad.rhai:3:") && e.contains("grasp_force_limit must be a positive number"), "{e}");
    }
}

#[test]
fn joint_limits_are_read_per_joint_or_for_all_and_checked() {
    let src = |robot: &str| {
        format!(
            "let t = task(\"l\");\nt.object = sphere(1.0, 0.15);\nt.add_arm(#{{ robot: {robot}, seed: deg([69, -9, -196]), grasp: point_grasp([0.0, 0.0, 0.0]) }});\nt.path = |s| #{{ position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22] }};\nt\n"
        )
    };
    let t = load_str(&src("puma560_3dof().velocity_limit([1, 2, 3, 4, 5, 6]).acceleration_limit(95)"), "l.rhai", None)
        .unwrap();
    let links = &t.arms[0].robot.links;
    assert_eq!(links.iter().map(|l| l.velocity_limit).collect::<Vec<_>>(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert!(links.iter().all(|l| l.acceleration_limit == 95.0 && l.torque_limit.is_finite()));
    // Three moving joints: three torque rows, three speed rows, three acceleration rows.
    let labels: Vec<String> = t.labels().iter().map(|l| l.to_string()).collect();
    assert_eq!(labels[3..6], ["arm 1 joint 1 speed", "arm 1 joint 2 speed", "arm 1 joint 3 speed"]);
    assert_eq!(labels[8], "arm 1 joint 3 acceleration");
    assert_eq!(t.labels()[4].physical_limit(), 2.0);
    let p = plan(&t, &PlanOptions::default()).unwrap();
    assert!(p.saturations().iter().any(|s| s.kind == cotopp::task::RowKind::Velocity), "{:?}", p.saturations());
    // Kinematic only: no torque rows bound anything.
    let t =
        load_str(&src("puma560_3dof().no_torque_limit().velocity_limit(2.0).acceleration_limit(20.0)"), "l.rhai", None)
            .unwrap();
    assert!(t.arms[0].robot.links.iter().all(|l| l.torque_limit == f64::INFINITY));
    let p = plan(&t, &PlanOptions::default()).unwrap();
    assert!(p.saturations().iter().all(|s| s.kind != cotopp::task::RowKind::Torque), "{:?}", p.saturations());
    for (robot, needle) in [
        ("puma560_3dof().velocity_limit(-1.0)", "velocity limit must be > 0"),
        ("puma560_3dof().acceleration_limit([1, 2])", "acceleration_limit needs one number or 6"),
        ("puma560_3dof().velocity_limit(\"fast\")", "velocity_limit"),
        ("robot(\"r\", [#{ d: 0.0, a: 0.3, alpha: 0.0, velocity_limit: 0.0 }])", "velocity limit must be > 0"),
    ] {
        let e = script_err(&src(robot)).to_string();
        assert!(e.contains("bad.rhai:3:") && e.contains(needle), "{robot}: {e}");
    }
}

#[test]
fn urdf_files_are_read_inside_the_scripts_folder_only() {
    let loaded = cotopp_script::load_with(&script("paper1989-urdf.rhai"), &Default::default()).unwrap();
    assert!(loaded.sources.iter().any(|p| p.ends_with("robots/puma560.urdf")), "{:?}", loaded.sources);
    let dir = std::env::temp_dir().join(format!("cotopp-urdf-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("inner")).unwrap();
    std::fs::copy(script("robots/puma560.urdf"), dir.join("arm.urdf")).unwrap();
    let run = |body: &str| {
        let f = dir.join("inner/t.rhai");
        std::fs::write(&f, format!("let r = {body};\nr")).unwrap();
        load(&f).err().map(|e| e.to_string()).unwrap_or_default()
    };
    for (body, needle) in [
        (
            "urdf(\"../arm.urdf\", #{ base: \"base_link\", tip: \"flange\" })",
            "'../arm.urdf' is outside the task script's folder",
        ),
        ("urdf(\"none.urdf\", #{ base: \"base_link\", tip: \"flange\" })", "cannot read 'none.urdf'"),
        ("urdf(\"x.urdf\", #{ base: \"base_link\" })", "urdf needs 'tip'"),
        ("urdf(\"x.urdf\", #{ base: 1, tip: \"flange\" })", "'base' must be a link name"),
        ("urdf(\"x.urdf\", #{ base: \"a\", tip: \"b\", grip: 1 })", "grip"),
    ] {
        let e = run(body);
        assert!(e.contains("t.rhai:1:") && e.contains(needle), "{body}: {e}");
    }
    // Inside the folder: read, and its errors name the file and the link.
    std::fs::copy(dir.join("arm.urdf"), dir.join("inner/arm.urdf")).unwrap();
    let e = run("urdf(\"arm.urdf\", #{ base: \"base_link\", tip: \"hand\" })");
    assert!(e.contains("arm.urdf: there is no link 'hand'"), "{e}");
    // A script without a folder reads no files.
    let e = load_str("urdf(\"arm.urdf\", #{ base: \"base_link\", tip: \"flange\" })", "s.rhai", None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("this script has no folder to read files from"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// An error inside a function the script defines is reported where it happens, not
/// where the function is called; Rhai's own wording comes without its "(line …)"
/// suffix and a registered function's message without "Runtime error:".
#[test]
fn errors_inside_script_functions_name_their_own_line() {
    match script_err("fn f(x) {\n    undefined_fn(x)\n}\nf(1)\n") {
        ScriptError::At { line, col, msg, .. } => {
            assert_eq!((line, col), (2, 5), "{msg}");
            assert_eq!(msg, "Function not found: undefined_fn (i64)");
        }
        other => panic!("{other:?}"),
    }
    match script_err("fn make() { sphere(-1.0, 0.15) }\nlet o = make();\n") {
        ScriptError::At { line, msg, .. } => {
            assert_eq!(line, 1, "{msg}");
            assert_eq!(msg, "mass must be > 0, got -1");
        }
        other => panic!("{other:?}"),
    }
}

/// Two UR5e arms (rigid grasps, acceleration limits) through three waypoints, each
/// leg eased to rest by smoothstep and written with `if`, the legs meeting at a
/// corner: the plan equals the two legs planned alone as straight lines, to 1e-7.
/// (The IK start after the corner's bracket came from a parabola through q″ on both
/// sides of it, radians off: "arm 2 at s = 0.541000: no inverse-kinematics solution".)
#[test]
fn two_ur5e_through_waypoints_stopping_at_each_plan_as_the_legs_alone() {
    let shipped = std::fs::read_to_string(script("two-ur5e.rhai")).unwrap();
    let line = "t.path = line([0.45, 0.45, 0.30], [0.60, 0.45, 0.50]);";
    assert!(shipped.contains(line));
    let with = |path: &str| load_str(&shipped.replace(line, path), "waypoints.rhai", None).unwrap();
    let legs = with(
        "let a = [0.45, 0.45, 0.30]; let m = [0.55, 0.45, 0.38]; let b = [0.60, 0.40, 0.50];
         t.path = |s| { let p = [0.0, 0.0, 0.0];
             if s < 0.4 { let u = s / 0.4; let w = u * u * (3.0 - 2.0 * u);
                 p = [a[0] + (m[0] - a[0]) * w, a[1] + (m[1] - a[1]) * w, a[2] + (m[2] - a[2]) * w]; }
             else { let u = (s - 0.4) / 0.6; let w = u * u * (3.0 - 2.0 * u);
                 p = [m[0] + (b[0] - m[0]) * w, m[1] + (b[1] - m[1]) * w, m[2] + (b[2] - m[2]) * w]; }
             #{ position: p, rotation: identity() } };",
    );
    let first = with("t.path = line([0.45, 0.45, 0.30], [0.55, 0.45, 0.38]);");
    let second = with("t.path = line([0.55, 0.45, 0.38], [0.60, 0.40, 0.50]);");
    let t = |task: &cotopp::task::Task| {
        let p = plan(task, &PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert!(p.fallback.is_none(), "{:?}", p.fallback);
        p.duration()
    };
    let (whole, alone) = (t(&legs), t(&first) + t(&second));
    assert!(((whole - alone) / alone).abs() < 1e-7, "{whole} vs the legs' {alone}");
}

#[test]
fn limits_that_stop_within_less_than_s_resolves_plan_by_the_phase_plane() {
    // Two UR5e with torque and acceleration limits 1e12 to 1e30 times their own: the
    // speed limits bind everywhere, and from 1e18 on the ramps to and from rest are
    // shorter than one ulp of s. The end's ramp left the plan ending at speed (its
    // audit failed, the stand-in planned it 0.08 % slower).
    let task = load(&script("two-ur5e.rhai")).unwrap();
    let duration = |k: f64| {
        let opt = PlanOptions { torque_scale: k, acceleration_scale: k, ..Default::default() };
        let p = plan(&task, &opt).unwrap();
        assert!(p.fallback.is_none(), "scale {k}: {:?}", p.fallback);
        p.duration()
    };
    let speed_bound = duration(1e12);
    for k in [1e18, 1e30] {
        assert!((duration(k) - speed_bound).abs() < 1e-12 * speed_bound, "scale {k}");
    }
}

#[test]
fn a_lift_straight_up_and_down_at_its_speed_limits_plans_by_the_phase_plane() {
    // Two UR5e lift a box straight up and back down (a fold at s = 0.5) with 10⁴ times
    // their torque and acceleration limits: the speed limits bind beside the fold, where
    // their MVC rises as 1/(s − 0.5)². The check's break moved one interval outward per
    // round and its eight rounds ran out: the stand-in, 0.38 % slower.
    let shipped = std::fs::read_to_string(script("two-ur5e.rhai")).unwrap();
    let src = shipped.replace(
        "t.path = line([0.45, 0.45, 0.30], [0.60, 0.45, 0.50]);",
        "t.path = |s| [0.5, 0.45, 0.30 + 0.4 * s * (1.0 - s)];",
    );
    assert_ne!(src, shipped);
    let task = load_str(&src, "fold.rhai", None).unwrap();
    let duration = |grid: usize| {
        let opt = PlanOptions { grid, torque_scale: 1e4, acceleration_scale: 1e4, ..Default::default() };
        let p = plan(&task, &opt).unwrap();
        assert!(p.fallback.is_none(), "N = {grid}: {:?}", p.fallback);
        p.duration()
    };
    let (coarse, fine) = (duration(1000), duration(4000));
    assert!((coarse - fine).abs() < 1e-7 * fine, "{coarse} vs {fine}");
}
