//! The `cotopp` binary as a user runs it.

use std::process::Command;

fn cotopp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cotopp")).args(args).output().expect("run cotopp")
}

#[test]
fn plan_prints_t_switches_and_saturations_and_writes_csv_and_json() {
    let dir = std::env::temp_dir().join(format!("cotopp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, json) = (dir.join("plan.csv"), dir.join("plan.json"));
    let out = cotopp(&[
        "plan",
        "--grid",
        "400",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--dt",
        "0.002",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("T = ") && text.contains("switching points:") && text.contains("saturated joints:"),
        "{text}"
    );
    let t_printed: f64 =
        text.lines().find_map(|l| l.strip_prefix("T = ")).unwrap().trim_end_matches(" s").parse().unwrap();

    let mut rd = csv::Reader::from_path(&csv).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let mut expect = vec!["time", "s", "sd", "sdd"].into_iter().map(String::from).collect::<Vec<_>>();
    for arm in 1..=2 {
        for q in ["q", "qd", "qdd", "tau"] {
            for j in 1..=3 {
                expect.push(format!("arm{arm}.{q}[{j}]"));
            }
        }
    }
    expect.extend(["object.x", "object.y", "object.z"].map(String::from));
    for arm in 1..=2 {
        expect.extend((1..=3).map(|c| format!("arm{arm}.f[{c}]")));
    }
    assert_eq!(header, expect);
    let rows: Vec<Vec<f64>> = rd.records().map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect()).collect();
    let last = rows.last().unwrap();
    assert!((last[0] - t_printed).abs() < 1e-8, "last row at t = {} vs T = {t_printed}", last[0]);
    for w in rows.windows(2).take(rows.len() - 2) {
        assert!((w[1][0] - w[0][0] - 0.002).abs() < 1e-12);
    }
    assert!((last[1] - 1.0).abs() < 1e-12 && last[2].abs() < 1e-9, "ends at s = 1 at rest");
    // Object position column matches the paper's path at the row's s.
    for r in rows.iter().step_by(17) {
        let s = r[1];
        assert!((r[28] - (0.11 * s + 0.22)).abs() < 1e-12);
        assert!((r[29] - (0.33 * (std::f64::consts::PI * s / 3.0).sin() + 0.22)).abs() < 1e-12);
    }

    let doc: serde_json::Value = serde_json::from_reader(std::fs::File::open(&json).unwrap()).unwrap();
    assert!((doc["duration"].as_f64().unwrap() - t_printed).abs() < 1e-8);
    assert_eq!(doc["samples"].as_array().unwrap().len(), rows.len());
    assert!(!doc["switches"].as_array().unwrap().is_empty());
    // The JSON names the CSV's columns after `time`, with their units.
    let cols = doc["columns"].as_array().unwrap();
    assert_eq!(cols.len() + 1, header.len());
    assert_eq!(cols[0]["name"], "s");
    assert_eq!(cols[14]["name"], "arm1.tau[3]");
    assert_eq!(cols[14]["unit"], "N.m");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_options_fail_with_a_message() {
    for args in [
        vec!["plan", "--grid", "1"],
        vec!["plan", "--dt", "0"],
        vec!["plan", "--torque-scale", "-1"],
        vec!["plan", "--torque-scale", "0.05"],
    ] {
        let out = cotopp(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("error: ") && !err.contains("panicked"), "{args:?}: {err}");
    }
    // The library says what is wrong; the CLI names its own flag for it.
    for (args, flag) in [
        (vec!["plan", "--torque-scale=-1"], "(--torque-scale)"),
        (vec!["plan", "--grid", "18446744073709551615"], "(--grid)"),
    ] {
        let err = String::from_utf8_lossy(&cotopp(&args).stderr).into_owned();
        assert!(err.trim_end().ends_with(flag), "{args:?}: {err}");
    }
}

fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("cotopp-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fails_with(args: &[&str], needle: &str) {
    let out = cotopp(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
}

#[test]
fn outputs_never_overwrite_an_input_or_each_other_and_failures_keep_old_files() {
    let dir = scratch("files");
    let script = dir.join("t.rhai");
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/paper1989.rhai"), &script).unwrap();
    let (s, f) = (script.to_str().unwrap(), dir.join("f"));
    fails_with(&["plan", s, "--csv", s], "would overwrite the task script");
    fails_with(&["plan", "--csv", f.to_str().unwrap(), "--json", f.to_str().unwrap()], "are the same file");
    fails_with(&["fmu", s, "-o", s], "would overwrite the task script");
    // Nor another script the FMU packages, nor its library.
    let other = dir.join("lib.rhai");
    std::fs::write(&other, "let x = 1;\n").unwrap();
    fails_with(&["fmu", s, "-o", other.to_str().unwrap()], "would overwrite the packaged script");
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "let x = 1;\n");
    let lib = std::path::Path::new(env!("CARGO_BIN_EXE_cotopp")).with_file_name("libcotopp_fmu.so");
    if lib.exists() {
        fails_with(&["fmu", s, "-o", lib.to_str().unwrap()], "would overwrite the FMU library");
    }
    assert!(std::fs::read_to_string(&script).unwrap().contains("paper1989"), "the script was touched");
    // A plan whose samples cannot be written leaves an existing good file as it was.
    let good = dir.join("good.csv");
    std::fs::write(&good, "old").unwrap();
    fails_with(&["plan", "--dt", "1e-12", "--csv", good.to_str().unwrap()], "more than 1000000");
    assert_eq!(std::fs::read_to_string(&good).unwrap(), "old");
    fails_with(&["plan", "--plot", good.to_str().unwrap()], "it is a file, not a folder");
    fails_with(&["plan", "--csv", "/dev/full"], "cannot write /dev/full");
    fails_with(&["plan", "--grid", "18446744073709551615"], "memory budget");
    // No temporaries left behind.
    let names: Vec<_> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn concurrent_plans_into_one_file_leave_one_whole_plan() {
    let dir = scratch("race");
    let csv = dir.join("same.csv");
    let kids: Vec<_> = ["0.5", "0.7", "0.9", "1.1"]
        .iter()
        .map(|k| {
            Command::new(env!("CARGO_BIN_EXE_cotopp"))
                .args(["plan", "--torque-scale", k, "--csv", csv.to_str().unwrap()])
                .stdout(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for k in kids {
        assert!(k.wait_with_output().unwrap().status.success());
    }
    let mut rd = csv::Reader::from_path(&csv).unwrap();
    let rows: Vec<Vec<f64>> = rd.records().map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect()).collect();
    assert!((rows.last().unwrap()[1] - 1.0).abs() < 1e-12, "a whole plan ends at s = 1");
}

#[test]
fn a_script_cannot_exhaust_memory_or_flood_the_output() {
    let dir = scratch("sandbox");
    let mem = dir.join("mem.rhai");
    std::fs::write(&mem, "let m = #{}; let b = []; b.pad(99999, 1.0); for i in 0..9999 { m[\"k\" + i] = b; }\nm\n")
        .unwrap();
    fails_with(&["plan", mem.to_str().unwrap()], "memory budget of 1024 MiB");
    let flood = dir.join("flood.rhai");
    std::fs::write(&flood, "for i in 0..100000000 { print(\"x\" + i); }\n").unwrap();
    let out = cotopp(&["plan", flood.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.len() < 300_000 && err.contains("further output dropped"), "{} bytes", err.len());
}

#[test]
fn fmu_says_whether_its_task_plans_with_the_defaults() {
    // Packaged either way (an instance may set other parameters), but a task that
    // does not plan with its defaults is said to, with why: the FMU of it used to be
    // written with nothing said (the travel time just missing).
    let dir = std::env::temp_dir().join(format!("cotopp-cli-fmu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let arms = "let t = task(\"f\");\nt.object = sphere(1.0, 0.15);\nt.add_arm(#{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });\nt.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });\n";
    let mass = "let m = param(\"mass\", 1.0);\nt.object = sphere(m, 0.15);\n";
    let path = "t.path = |s| [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22];\nt\n";
    for (name, extra, plans) in [("light.rhai", "", true), ("heavy.rhai", "t.object = sphere(500.0, 0.15);\n", false)] {
        let s = script(name, &format!("{arms}{mass}{extra}{path}"));
        let fmu = dir.join(name.replace("rhai", "fmu"));
        let out = cotopp(&["fmu", s.to_str().unwrap(), "-o", fmu.to_str().unwrap()]);
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success() && fmu.exists(), "{name}: {stderr}");
        if plans {
            assert!(stdout.contains("with its default parameters and options: T = "), "{stdout}");
        } else {
            assert!(
                stderr.contains("warning: with its default parameters and options the task does not plan: ")
                    && stderr.contains("even at rest"),
                "{stderr}"
            );
        }
    }
}

#[test]
fn friction_asked_of_a_task_without_any_is_said_to_change_nothing() {
    // The URDF PUMA has no motor friction (URDF has none; a script adds it): --friction
    // planned it without a word, as if friction had been taken into account.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/");
    let none = cotopp(&["plan", &format!("{root}paper1989-urdf.rhai"), "--friction"]);
    let (stdout, stderr) = (String::from_utf8_lossy(&none.stdout), String::from_utf8_lossy(&none.stderr));
    assert!(none.status.success(), "{stderr}");
    assert!(stderr.contains("warning: friction is on, but no joint of this task has any"), "{stderr}");
    assert!(stdout.contains("min-norm load sharing)"), "{stdout}");
    // The PUMA presets have friction: on, said so, and no warning.
    let some = cotopp(&["plan", "--friction"]);
    let (stdout, stderr) = (String::from_utf8_lossy(&some.stdout), String::from_utf8_lossy(&some.stderr));
    assert!(some.status.success() && !stderr.contains("warning"), "{stderr}");
    assert!(stdout.contains("min-norm load sharing, joint friction)"), "{stdout}");
}
