//! Sweeps of the reference task's script: every point is the plan of its
//! parameters, failures are rows, a stop keeps the rows that finished, and the
//! table holds them all.

use cotopp_script::params::{Params, Value};
use cotopp_sweep::{Axis, Options, Row, points, run, write_table};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

fn reference_script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/paper1989.rhai")
}

fn options() -> Options {
    Options { plan: cotopp::PlanOptions { grid: 200, ..Default::default() }, friction: None }
}

fn axes(specs: &[&str]) -> Vec<Axis> {
    specs.iter().map(|s| s.parse().unwrap()).collect()
}

#[test]
fn every_row_is_the_plan_of_its_point_in_order() {
    let pts = points(&axes(&["mass=0.5:2:0.5", "base_y=0.95,1.1"]), 100).unwrap();
    let stop = AtomicBool::new(false);
    let rows = run(&reference_script(), &pts, &options(), 2, &stop, |_| {}).unwrap();
    assert_eq!(rows.len(), 8);
    for (row, p) in rows.iter().zip(&pts) {
        // The values the script got: numbers, also where the axis listed text.
        for (k, v) in p {
            assert_eq!(row.params[k], v.coerce(&Value::Number(0.0)).unwrap(), "{k}");
        }
        // Loaded and planned here, one by one, without the sweep.
        let load = cotopp_script::LoadOptions { params: p.clone(), ..Default::default() };
        let task = cotopp_script::load_with(&reference_script(), &load).unwrap().task;
        match (cotopp::plan(&task, &options().plan), &row.result) {
            (Ok(plan), Ok(s)) => {
                assert_eq!(s.duration, plan.duration());
                assert_eq!(s.peak_grasp_force, plan.peak_grasp_force());
                let names: Vec<String> = plan.saturations().iter().map(|x| x.to_string()).collect();
                assert!(s.saturated.iter().all(|n| names.contains(n)) && !s.saturated.is_empty());
            }
            (Err(e), Err(msg)) => assert_eq!(&e.to_string(), msg),
            (a, b) => panic!("{p:?}: alone {:?}, in the sweep {b:?}", a.map(|p| p.duration())),
        }
    }
    // Arm 2's base 1.1 m away: out of reach, a row that says so.
    assert!(rows[1].result.as_ref().unwrap_err().contains("no inverse-kinematics solution"));
    // A heavier object is slower (same placement).
    let t: Vec<f64> = rows.iter().step_by(2).map(|r| r.result.as_ref().unwrap().duration).collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]), "{t:?}");
}

#[test]
fn a_stop_keeps_the_rows_that_finished_and_plans_no_more() {
    let pts = points(&axes(&["mass=0.5:10:0.05"]), 1000).unwrap();
    assert_eq!(pts.len(), 191);
    let stop = AtomicBool::new(false);
    let mut batches = 0;
    let rows = run(&reference_script(), &pts, &options(), 1, &stop, |done: &[Row]| {
        batches += 1;
        assert!(done.iter().all(|r| r.result.is_ok()));
        stop.store(true, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(batches, 1);
    assert_eq!(rows.len(), 16, "one batch of 16 points a thread");
    assert_eq!(rows.last().unwrap().params, pts[15]);
    stop.store(true, Ordering::Relaxed);
    assert!(run(&reference_script(), &pts, &options(), 1, &stop, |_| {}).unwrap().is_empty());
}

#[test]
fn the_table_has_every_row_and_no_temporary_is_left() {
    let dir = std::env::temp_dir().join(format!("cotopp-sweep-table-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pts = points(&axes(&["mass=1,2", "base_y=1.0,1.1"]), 100).unwrap();
    let rows = run(&reference_script(), &pts, &options(), 0, &AtomicBool::new(false), |_| {}).unwrap();
    let path = dir.join("table.csv");
    write_table(&path, &["mass".into(), "base_y".into()], &rows).unwrap();
    let mut rd = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, ["mass", "base_y", "T_s", "error", "saturated", "peak_grasp_force_N", "plan_ms", "note"]);
    let recs: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(recs.len(), 4);
    for (rec, row) in recs.iter().zip(&rows) {
        let p: &Params = &row.params;
        assert_eq!(rec[0].parse::<f64>().ok(), p["mass"].coerce(&Value::Number(0.0)).ok().and_then(|v| v.as_f64()));
        match &row.result {
            Ok(s) => {
                assert!((rec[2].parse::<f64>().unwrap() - s.duration).abs() < 1e-12);
                assert_eq!(&rec[4], s.saturated.join("; "));
                assert!(rec[3].is_empty());
            }
            Err(e) => assert!(rec[2].is_empty() && &rec[3] == e),
        }
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, [std::ffi::OsString::from("table.csv")]);
}

#[test]
fn friction_asked_of_a_script_without_any_is_said_in_its_rows() {
    // The URDF PUMA has no motor friction: with friction forced on, each row says it
    // changed nothing (it said nothing); the reference script's presets have some.
    let scripts = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let dir = std::env::temp_dir().join(format!("cotopp-sweep-friction-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::copy(scripts.join("robots/puma560.urdf"), dir.join("robots/puma560.urdf")).unwrap();
    let text = std::fs::read_to_string(scripts.join("paper1989-urdf.rhai")).unwrap();
    let bare = dir.join("bare.rhai");
    std::fs::write(&bare, text.replace("sphere(1.0, 0.15)", "sphere(param(\"mass\", 1.0), 0.15)")).unwrap();
    let on = Options { friction: Some(true), ..options() };
    let pts = points(&axes(&["mass=1,1.5"]), 100).unwrap();
    let stop = AtomicBool::new(false);
    for row in run(&bare, &pts, &on, 1, &stop, |_| {}).unwrap() {
        let note = row.result.unwrap().note.unwrap_or_default();
        assert!(note.contains("no joint of this task has any"), "{note:?}");
    }
    for row in run(&reference_script(), &pts, &on, 1, &stop, |_| {}).unwrap() {
        assert_eq!(row.result.unwrap().note, None);
    }
    std::fs::remove_dir_all(&dir).ok();
}
