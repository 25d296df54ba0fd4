//! `cotopp sweep` as a user runs it: the table, bad axes, the cap, and Ctrl-C
//! keeping every finished row.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn cotopp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cotopp")).args(args).output().expect("run cotopp")
}

fn reference_script() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/paper1989.rhai").display().to_string()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cotopp-cli-sweep-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_table_goes_to_stdout_or_a_file_with_one_row_per_point() {
    let script = reference_script();
    let out = cotopp(&["sweep", &script, "--set", "mass=1:2:1", "--set", "base_y=1.0", "--grid", "200"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "mass,base_y,T_s,error,saturated,peak_grasp_force_N,plan_ms,note");
    assert_eq!(lines.len(), 3);
    // The row's T is the plan's.
    let plan = cotopp(&["plan", &script, "--set", "mass=2", "--grid", "200"]);
    let t = String::from_utf8(plan.stdout).unwrap();
    let t: f64 = t.lines().find_map(|l| l.strip_prefix("T = ")).unwrap().trim_end_matches(" s").parse().unwrap();
    let row: f64 = lines[2].split(',').nth(2).unwrap().parse().unwrap();
    assert!((row - t).abs() < 1e-9, "{row} vs {t}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 of 2 points planned"));
}

#[test]
fn bad_axes_and_oversized_sweeps_are_refused_before_planning() {
    let script = reference_script();
    for (set, says) in [
        ("mass=1:2:0", "--set mass=1:2:0: the step must be > 0, got 0"),
        ("mass=2:1:1", "--set mass=2:1:1: the range runs backwards"),
        ("mass=0:1000:0.001", "the sweep has 1000001 points, more than 100000 (pass --yes"),
        ("1mass=1", "not a parameter name"),
    ] {
        let out = cotopp(&["sweep", &script, "--set", set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(says), "{set}: {err}");
    }
    let out = cotopp(&["sweep", &script, "--set", "mas=1,2", "--grid", "100"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "a point that fails is a row, not the sweep's end");
    assert_eq!(text.matches("parameter 'mas' set but the script does not read it").count(), 2, "{text}");
    // An unwritable table, or too many threads, fail before any plan.
    let out = cotopp(&["sweep", &script, "--set", "mass=1:3:0.001", "--csv", "/no/such/folder/t.csv"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("cannot write /no/such/folder/t.csv"), "{err}");
    assert!(!err.contains("points planned"), "{err}");
    let out = cotopp(&["sweep", &script, "--set", "mass=1", "--threads", "100000"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("100000 threads is more than a sweep may use (1024)"));
    let out = cotopp(&["sweep", &script, "--set", "mass=1", "--csv", &script]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("the task script"), "never overwrite the script");
}

#[test]
fn ctrl_c_stops_between_points_and_the_table_keeps_every_finished_row() {
    let d = dir("interrupt");
    let table = d.join("table.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_cotopp"))
        .args(["sweep", &reference_script(), "--set", "mass=0.5:50:0.001", "--threads", "1", "--grid", "300"])
        .arg("--csv")
        .arg(&table)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The table is saved every 2 s while the sweep runs (empty at the start).
    let start = Instant::now();
    let rows_saved = || std::fs::read_to_string(&table).map_or(0, |t| t.lines().count().saturating_sub(1));
    while rows_saved() == 0 {
        assert!(start.elapsed() < Duration::from_secs(120), "no table saved while the sweep ran");
        std::thread::sleep(Duration::from_millis(50));
    }
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("interrupted: the table holds the rows that finished"), "{err}");
    let mut rd = csv::Reader::from_path(&table).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert!(rows.len() >= 16 && rows.len() < 49_501, "{} rows: at least the first save's", rows.len());
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 7, "mass, then the six columns");
        let mass: f64 = r[0].parse().unwrap();
        assert!((mass - (0.5 + 0.001 * k as f64)).abs() < 1e-9, "row {k} is point {k}");
        assert!(r[1].parse::<f64>().unwrap() > 0.26, "row {k} finished: {r:?}");
    }
    assert!(err.contains(&format!("{} of 49501 points planned", rows.len())), "{err}");
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 1, "{left:?}");
}
