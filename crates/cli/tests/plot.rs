//! `--plot`: the figures and the page exist, parse as XML, and show the plan's own
//! data: one marker per switching point, one torque curve per joint, an animation
//! whose arms end at the object's grasp points.

use cotopp::plan::{Plan, PlanOptions, plan};
use cotopp::task::reference::paper1989;
use quick_xml::Reader;
use quick_xml::events::Event;
use std::path::{Path, PathBuf};

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cotopp-plot-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Parses `text` as XML; returns every element (start or empty) as (name, attributes).
fn elements(text: &str, what: &Path) -> Vec<(String, Vec<(String, String)>)> {
    let mut r = Reader::from_str(text);
    let mut out = Vec::new();
    loop {
        match r.read_event() {
            Ok(Event::Eof) => break,
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let name = e.name().as_ref().to_string();
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap_or_else(|err| panic!("{}: bad attribute: {err}", what.display()));
                        (a.key.as_ref().to_string(), a.value.to_string())
                    })
                    .collect();
                out.push((name, attrs));
            }
            Ok(_) => {}
            Err(e) => panic!("{} is not well-formed XML at {}: {e}", what.display(), r.buffer_position()),
        }
    }
    assert!(!out.is_empty(), "{}: no elements", what.display());
    out
}

fn attr<'a>(el: &'a (String, Vec<(String, String)>), key: &str) -> Option<&'a str> {
    el.1.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn check(p: &Plan, tag: &str) -> usize {
    let dir = out_dir(tag);
    let files = cotopp_cli::plot::write(p, &dir).unwrap();
    let names: Vec<String> = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["mvc.svg", "phase-plane.svg", "torques.svg", "joints.svg", "motion.svg", "index.html"]);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let els = elements(&text, f);
        let root = if f.extension().unwrap() == "svg" { "svg" } else { "html" };
        assert_eq!(els[0].0, root, "{}", f.display());
    }
    let read = |n: &str| std::fs::read_to_string(dir.join(n)).unwrap();
    // One circle per switching point, and nothing else drawn as a circle.
    let phase = elements(&read("phase-plane.svg"), &dir.join("phase-plane.svg"));
    let circles = phase.iter().filter(|e| e.0 == "circle").count();
    assert_eq!(circles, p.switches().len(), "{tag}: markers vs switching points");
    // One 2-px curve per joint in the torque figure (limits are dashed, saturation
    // 6 px; legend samples are 2-point lines).
    let torques = elements(&read("torques.svg"), &dir.join("torques.svg"));
    let long =
        |e: &(String, Vec<(String, String)>)| attr(e, "points").is_some_and(|p| p.split_whitespace().count() > 2);
    let curves =
        torques.iter().filter(|e| e.0 == "polyline" && attr(e, "stroke-width") == Some("2") && long(e)).count();
    let joints: usize = p.task.arms.iter().map(|a| a.robot.active_joints().len()).sum();
    assert_eq!(curves, joints, "{tag}: torque curves");
    // The page: every figure inline, and animation frames from the plan.
    let html = read("index.html");
    let page = elements(&html, &dir.join("index.html"));
    assert_eq!(page.iter().filter(|e| e.0 == "svg").count(), 5);
    assert!(page.iter().any(|e| e.0 == "input" && attr(e, "type") == Some("range")), "no time slider");
    let json =
        html.split("<script type=\"application/json\" id=\"data\">").nth(1).unwrap().split("</script>").next().unwrap();
    let data: serde_json::Value = serde_json::from_str(json).unwrap();
    let frames = data["frames"].as_array().unwrap();
    assert_eq!(data["duration"].as_f64().unwrap(), p.duration());
    assert_eq!(frames[0]["t"].as_f64().unwrap(), 0.0);
    assert!((frames.last().unwrap()["t"].as_f64().unwrap() - p.duration()).abs() < 1e-15);
    // Each arm's last point (its tool) sits on its grasp point in every frame.
    for f in frames {
        let grasps = f["grasps"].as_array().unwrap();
        for (a, arm) in f["arms"].as_array().unwrap().iter().enumerate() {
            let tool = arm.as_array().unwrap().last().unwrap().as_array().unwrap();
            let g = grasps[a].as_array().unwrap();
            let d: f64 =
                (0..3).map(|i| (tool[i].as_f64().unwrap() - g[i].as_f64().unwrap()).powi(2)).sum::<f64>().sqrt();
            assert!(d < 1e-6, "{tag}: arm {} misses its grasp by {d} m at t = {}", a + 1, f["t"]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    p.switches().len()
}

#[test]
fn figures_and_page_show_the_plan() {
    let reference = plan(&paper1989(), &PlanOptions { grid: 300, ..Default::default() }).unwrap();
    let mut n = check(&reference, "reference");
    // A tight corner dips the MVC: several switching points of two kinds.
    let corner =
        cotopp_script::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/round-the-corner.rhai"))
            .unwrap();
    let corner = plan(&corner, &PlanOptions { grid: 400, ..Default::default() }).unwrap();
    n = n.max(check(&corner, "corner"));
    assert!(n >= 2, "no case with several switching points");
    // Six joints per arm, through the CLI.
    let dir = out_dir("cli");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cotopp"))
        .args(["plan", "--six-joint", "--grid", "200", "--plot"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("index.html").is_file() && dir.join("motion.svg").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_folder_is_a_clear_error() {
    let p = plan(&paper1989(), &PlanOptions { grid: 50, ..Default::default() }).unwrap();
    let file = out_dir("file");
    std::fs::write(&file, "not a folder").unwrap();
    let e = cotopp_cli::plot::write(&p, &file).unwrap_err().to_string();
    assert!(e.contains("cannot write") && e.contains(&file.display().to_string()), "{e}");
    std::fs::remove_file(&file).unwrap();
}
