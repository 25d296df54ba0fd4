//! The phase plane: maximum velocity curves (fig. 5) and the optimal profile (fig. 6).

use super::{DrawResult, arm_colour, switch_colour};
use cotopp::plan::Plan;
use cotopp::task::RowKind;
use cotopp::topp::{SwitchKind, max_velocity};
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// ṡ_max of the rows in `rows` alone at every node (∞ where they set no bound).
fn mvc_of(plan: &Plan, rows: std::ops::Range<usize>) -> Vec<f64> {
    (0..plan.dynamics.constraints.nodes()).map(|i| mvc_of_node(plan, i, rows.clone())).collect()
}

/// ṡ_max of the rows in `rows` alone at node i.
fn mvc_of_node(plan: &Plan, i: usize, r: std::ops::Range<usize>) -> f64 {
    max_velocity(&plan.dynamics.constraints.node(i).rows(r)).map_or(0.0, |x| x.sqrt())
}

/// ṡ_max of the joint speed limits at every node (their rows bound ṡ² alone, each on
/// its own); None without any.
fn speed_limit_curve(plan: &Plan) -> Option<Vec<f64>> {
    let rows: Vec<usize> =
        plan.labels().iter().enumerate().filter(|(_, l)| l.kind == RowKind::Velocity).map(|(k, _)| k).collect();
    if rows.is_empty() {
        return None;
    }
    let c = &plan.dynamics.constraints;
    let curve =
        (0..c.nodes()).map(|i| rows.iter().map(|&k| mvc_of_node(plan, i, k..k + 1)).fold(f64::INFINITY, f64::min));
    Some(curve.collect())
}

/// Each arm's torque rows (contiguous, arm-major).
fn arm_rows(plan: &Plan, a: usize) -> std::ops::Range<usize> {
    let l = plan.labels();
    let first = l.iter().position(|l| l.arm == a + 1 && l.kind == RowKind::Torque).unwrap_or(0);
    let n = l.iter().filter(|l| l.arm == a + 1 && l.kind == RowKind::Torque).count();
    first..first + n
}

/// The envelope (the LBC) as ṡ at the nodes.
fn envelope(plan: &Plan) -> Vec<(f64, f64)> {
    plan.dynamics.s.iter().zip(&plan.profile.mvc).filter(|(_, x)| x.is_finite()).map(|(s, x)| (*s, x.sqrt())).collect()
}

/// A y range that shows the envelope and the profile well: per-arm curves may run far above.
fn top_of(plan: &Plan) -> f64 {
    let env = envelope(plan).iter().map(|p| p.1).fold(0.0, f64::max);
    let prof = plan.profile.knots.iter().map(|k| k.x.sqrt()).fold(0.0, f64::max);
    let top = if env > 0.0 { env.min(3.0 * prof.max(1e-9)) } else { 2.0 * prof };
    top.max(prof) * 1.1
}

fn clip(pts: impl Iterator<Item = (f64, f64)>, top: f64) -> Vec<(f64, f64)> {
    pts.filter(|p| p.1.is_finite()).map(|(s, v)| (s, v.min(top))).collect()
}

fn legend_line(c: RGBColor, w: u32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(w))
}

pub fn mvc(plan: &Plan, root: &Area) -> DrawResult {
    let s = &plan.dynamics.s;
    let top = top_of(plan);
    let (s0, s1) = (s[0], *s.last().unwrap());
    let mut ch = ChartBuilder::on(root)
        .caption(format!("{}: maximum velocity curves (LBC)", plan.task.name), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(s0..s1, 0.0..top)?;
    ch.configure_mesh().x_desc("path parameter s").y_desc("ṡ_max [1/s]").draw()?;
    for a in 0..plan.task.arms.len() {
        let m = mvc_of(plan, arm_rows(plan, a));
        let col = arm_colour(a);
        ch.draw_series(LineSeries::new(clip(s.iter().copied().zip(m), top), col.stroke_width(2)))?
            .label(format!("arm {} alone", a + 1))
            .legend(legend_line(col, 2));
    }
    if let Some(m) = speed_limit_curve(plan) {
        let grey = RGBColor(110, 110, 110);
        ch.draw_series(LineSeries::new(clip(s.iter().copied().zip(m), top), grey.stroke_width(2)))?
            .label("joint speed limits")
            .legend(legend_line(grey, 2));
    }
    ch.draw_series(LineSeries::new(clip(envelope(plan).into_iter(), top), BLACK.stroke_width(3)))?
        .label("lower envelope (all constraints)")
        .legend(legend_line(BLACK, 3));
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

pub fn phase_plane(plan: &Plan, root: &Area) -> DrawResult {
    let s = &plan.dynamics.s;
    let top = top_of(plan);
    let (s0, s1) = (s[0], *s.last().unwrap());
    let mut ch = ChartBuilder::on(root)
        .caption(format!("{}: optimal ṡ(s), T = {:.6} s", plan.task.name, plan.duration()), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(s0..s1, 0.0..top)?;
    ch.configure_mesh().x_desc("path parameter s").y_desc("ṡ [1/s]").draw()?;
    let red = RGBColor(214, 39, 40);
    ch.draw_series(LineSeries::new(clip(envelope(plan).into_iter(), top), red.stroke_width(2)))?
        .label("maximum velocity curve (LBC)")
        .legend(legend_line(red, 2));
    let faint = RGBColor(31, 119, 180).mix(0.45);
    let mut first = true;
    for c in plan.profile.curves() {
        let series = ch.draw_series(LineSeries::new(
            clip(c.s.iter().zip(&c.x).map(|(s, x)| (*s, x.max(0.0).sqrt())), top),
            faint.stroke_width(1),
        ))?;
        if first {
            series
                .label("acceleration / deceleration curves")
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], faint));
            first = false;
        }
    }
    if !plan.profile.controllable().is_empty() {
        let orange = RGBColor(255, 127, 14);
        let pts = s.iter().zip(plan.profile.controllable()).map(|(s, k)| (*s, k[1].max(0.0).sqrt()));
        ch.draw_series(LineSeries::new(clip(pts, top), orange.stroke_width(1)))?
            .label("controllable-set top (reachability)")
            .legend(legend_line(orange, 1));
    }
    let prof = plan.profile.knots.iter().map(|k| (k.s, k.x.max(0.0).sqrt()));
    ch.draw_series(LineSeries::new(prof, BLACK.stroke_width(3)))?
        .label("time-optimal ṡ(s)")
        .legend(legend_line(BLACK, 3));
    for kind in [
        SwitchKind::Intersection,
        SwitchKind::Tangent,
        SwitchKind::Singular,
        SwitchKind::Discontinuity,
        SwitchKind::MvcArc,
    ] {
        let pts: Vec<(f64, f64)> = plan.switches().iter().filter(|w| w.kind == kind).map(|w| (w.s, w.sd)).collect();
        if pts.is_empty() {
            continue;
        }
        let col = switch_colour(kind);
        // Markers are the figure's only circles (the legend uses squares).
        ch.draw_series(pts.iter().map(|&p| Circle::new(p, 6, col.filled())))?
            .label(format!("switching point: {kind}"))
            .legend(move |(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], col.filled()));
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}
