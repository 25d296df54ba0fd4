//! The motion itself: stick figures of the arms (forward kinematics of the planned
//! joint path) and the object, seen from above and from the side, at several instants.

use super::{DrawResult, arm_colour};
use cotopp::math::Vec3;
use cotopp::plan::{Plan, PlanSample};
use cotopp::robot::kinematics::forward;
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Instants drawn in the views.
const INSTANTS: usize = 6;

/// The world points of one instant: each arm's frame origins from the base to the
/// tool, and the object's centre and grasp points.
pub struct Pose {
    pub t: f64,
    pub arms: Vec<Vec<Vec3>>,
    pub object: Vec3,
    pub grasps: Vec<Vec3>,
}

pub fn pose(plan: &Plan, t: f64) -> Pose {
    let smp = plan.sample(t);
    let paths = plan.joint_path(smp.s);
    let arms = plan
        .task
        .arms
        .iter()
        .zip(&paths)
        .map(|(arm, (q, _, _))| {
            let fr = forward(&arm.robot, q);
            // The base, every joint on its axis, the flange and the tool point.
            let mut pts = vec![fr.org[0]];
            pts.extend_from_slice(&fr.pivot[..fr.n]);
            pts.extend([fr.flange_pos, fr.tool_pos]);
            pts
        })
        .collect();
    let (object, grasps) = match plan.task.path.eval(smp.s) {
        Ok(p) => (p.pos, plan.task.arms.iter().map(|a| p.pos + p.rot * a.grasp.position()).collect()),
        Err(_) => (Vec3::new(smp.object[0], smp.object[1], smp.object[2]), Vec::new()),
    };
    Pose { t, arms, object, grasps }
}

/// Square bounds around every point (both coordinates of a view get the same span).
fn bounds(points: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let span = (x1 - x0).max(y1 - y0).max(0.1) * 1.1;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - 0.5 * span, cx + 0.5 * span), (cy - 0.5 * span, cy + 0.5 * span))
}

pub fn views(plan: &Plan, samples: &[PlanSample], root: &Area) -> DrawResult {
    let poses: Vec<Pose> =
        (0..INSTANTS).map(|k| pose(plan, plan.duration() * k as f64 / (INSTANTS - 1) as f64)).collect();
    let panels = root.split_evenly((1, 2));
    // Top view (x, y) and side view (y, z): the arms stand side by side along y.
    // (title, horizontal axis, vertical axis, projection)
    type View = (&'static str, &'static str, &'static str, fn(&Vec3) -> (f64, f64));
    let views: [View; 2] =
        [("top view", "x [m]", "y [m]", |p| (p.x, p.y)), ("side view (from +x)", "y [m]", "z [m]", |p| (p.y, p.z))];
    for (area, (title, xd, yd, proj)) in panels.iter().zip(views) {
        let mut all: Vec<(f64, f64)> = poses
            .iter()
            .flat_map(|p| p.arms.iter().flatten().chain(p.grasps.iter()).map(proj).collect::<Vec<_>>())
            .collect();
        all.push((0.0, 0.0));
        let ((x0, x1), (y0, y1)) = bounds(&all);
        let mut ch = ChartBuilder::on(area)
            .caption(format!("{title}, {INSTANTS} instants over T = {:.4} s", plan.duration()), ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        ch.configure_mesh().x_desc(xd).y_desc(yd).draw()?;
        // The object's path, from the plan's samples.
        ch.draw_series(LineSeries::new(
            samples.iter().map(|s| proj(&Vec3::new(s.object[0], s.object[1], s.object[2]))),
            BLACK.mix(0.4).stroke_width(1),
        ))?
        .label("object path")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.4)));
        for (k, p) in poses.iter().enumerate() {
            let fade = 0.25 + 0.75 * k as f64 / (INSTANTS - 1) as f64;
            for (a, pts) in p.arms.iter().enumerate() {
                let col = arm_colour(a);
                let s = ch.draw_series(LineSeries::new(pts.iter().map(proj), col.mix(fade).stroke_width(3)))?;
                if k == INSTANTS - 1 {
                    s.label(format!("arm {} (faint: earlier)", a + 1))
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(3)));
                }
            }
            // The object: a bar between its grasp points.
            ch.draw_series(LineSeries::new(p.grasps.iter().map(proj), BLACK.mix(fade).stroke_width(5)))?;
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}
