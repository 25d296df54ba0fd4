//! Pictures of a plan, as in the paper's figures 5–7: SVG figures drawn with plotters
//! and an HTML page that animates the arms (`cotopp plan … --plot DIR`).
//!
//! - `mvc.svg`: each arm's maximum velocity curve and their lower envelope (fig. 5);
//! - `phase-plane.svg`: the optimal ṡ(s) under it, the integral curves, the
//!   switching points marked by kind (fig. 6);
//! - `torques.svg`: every joint torque against time with its limits, the saturated
//!   stretches drawn bold (fig. 7);
//! - `joints.svg`: joint positions and velocities against time;
//! - `motion.svg`: top and side views of both arms and the object at several instants;
//! - `index.html`: all of them, and an animation of the motion with a time slider.

mod html;
mod motion;
mod phase;
mod time;

use cotopp::plan::{Plan, PlanSample};
use cotopp::topp::SwitchKind;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot write {path}: {msg}")]
    Io { path: PathBuf, msg: String },
    #[error("cannot draw {figure}: {msg}")]
    Draw { figure: String, msg: String },
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The figure files, in the order the page shows them.
pub const FIGURES: [&str; 5] = ["mvc.svg", "phase-plane.svg", "torques.svg", "joints.svg", "motion.svg"];

/// Writes every figure and `index.html` into `dir` (created if needed); returns the
/// paths. Each file is drawn in memory, then written whole ([`cotopp::output`]).
pub fn write(plan: &Plan, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let io = |path: &Path, msg: String| PlotError::Io { path: path.to_path_buf(), msg };
    if dir.exists() && !dir.is_dir() {
        return Err(io(dir, "it is a file, not a folder for the figures".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e.to_string()))?;
    let times = plan.sample_times(plan.duration() / 600.0).map_err(|e| io(dir, e.to_string()))?;
    let samples: Vec<PlanSample> = times.into_iter().map(|t| plan.sample(t)).collect();
    let mut svgs = Vec::new();
    for name in FIGURES {
        let draw = |root: DrawingArea<SVGBackend, plotters::coord::Shift>| -> DrawResult {
            root.fill(&WHITE)?;
            match name {
                "mvc.svg" => phase::mvc(plan, &root)?,
                "phase-plane.svg" => phase::phase_plane(plan, &root)?,
                "torques.svg" => time::torques(plan, &samples, &root)?,
                "joints.svg" => time::joints(plan, &samples, &root)?,
                _ => motion::views(plan, &samples, &root)?,
            }
            root.present()?;
            Ok(())
        };
        let size = match name {
            "torques.svg" | "joints.svg" => (900, 320 * plan.task.arms.len() as u32),
            "motion.svg" => (1000, 520),
            _ => (820, 480),
        };
        let mut text = String::new();
        draw(SVGBackend::with_string(&mut text, size).into_drawing_area())
            .map_err(|e| PlotError::Draw { figure: name.into(), msg: e.to_string() })?;
        svgs.push((name.to_string(), text));
    }
    let page = html::page(plan, &svgs);
    let mut files = Vec::new();
    for (name, text) in svgs.iter().map(|(n, t)| (n.as_str(), t.as_str())).chain([("index.html", page.as_str())]) {
        let path = dir.join(name);
        cotopp::output::write_bytes(&path, text.as_bytes()).map_err(|e| io(&path, e.source.to_string()))?;
        files.push(path);
    }
    Ok(files)
}

/// One colour per joint (up to seven), the same in every figure.
fn joint_colour(j: usize) -> RGBColor {
    [
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
        RGBColor(127, 127, 127),
    ][j % 7]
}

/// One colour per arm.
fn arm_colour(a: usize) -> RGBColor {
    [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189)][a % 4]
}

/// Switching points are marked by kind; the phase plane draws nothing else as a circle.
fn switch_colour(k: SwitchKind) -> RGBColor {
    match k {
        SwitchKind::Intersection => RGBColor(0, 150, 0),
        SwitchKind::Tangent => RGBColor(200, 0, 200),
        SwitchKind::Singular => RGBColor(230, 120, 0),
        SwitchKind::Discontinuity => RGBColor(0, 160, 200),
        SwitchKind::MvcArc => RGBColor(120, 60, 0),
    }
}
