//! Quantities against time: joint torques with their limits (fig. 7), positions, velocities.

use super::{DrawResult, joint_colour};
use cotopp::plan::{Plan, PlanSample};
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Relative closeness to the limit drawn as "saturated" (bold).
const SATURATED: f64 = 1e-3;

pub fn torques(plan: &Plan, samples: &[PlanSample], root: &Area) -> DrawResult {
    let panels = root.split_evenly((plan.task.arms.len(), 1));
    let t_end = plan.duration();
    let mut row = 0;
    for (a, area) in panels.iter().enumerate() {
        let n = samples[0].arms[a].tau.len();
        let limits: Vec<f64> = (0..n).map(|j| plan.labels()[row + j].limit).collect();
        let joints: Vec<usize> = (0..n).map(|j| plan.labels()[row + j].joint).collect();
        row += n;
        // Infinite limits (a kinematic-only joint) are not drawn; the torques always are.
        let peak = samples.iter().flat_map(|s| s.arms[a].tau.iter()).fold(0.0, |m: f64, v| m.max(v.abs()));
        let y = limits.iter().filter(|v| v.is_finite()).fold(peak, |m: f64, v| m.max(*v)).max(1e-9) * 1.1;
        let mut ch = ChartBuilder::on(area)
            .caption(format!("arm {}: joint torques (dashed: ± limits, bold: at the limit)", a + 1), ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_end, -y..y)?;
        ch.configure_mesh().x_desc("t [s]").y_desc("τ [N m]").draw()?;
        for j in 0..n {
            let col = joint_colour(j);
            let lim = limits[j];
            ch.draw_series(LineSeries::new(samples.iter().map(|s| (s.t, s.arms[a].tau[j])), col.stroke_width(2)))?
                .label(format!("joint {} (±{lim} N m)", joints[j]))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
            if lim.is_finite() {
                dashed_limits(&mut ch, lim, t_end, col)?;
            }
            // Saturated stretches: runs of samples within SATURATED of the limit.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for s in samples {
                let tau = s.arms[a].tau[j];
                if tau.abs() >= lim * (1.0 - SATURATED) {
                    runs.last_mut().unwrap().push((s.t, tau));
                } else if !runs.last().unwrap().is_empty() {
                    runs.push(Vec::new());
                }
            }
            for run in runs.into_iter().filter(|r| r.len() > 1) {
                ch.draw_series(LineSeries::new(run, col.mix(0.5).stroke_width(6)))?;
            }
        }
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()?;
    }
    Ok(())
}

pub fn joints(plan: &Plan, samples: &[PlanSample], root: &Area) -> DrawResult {
    let na = plan.task.arms.len();
    let panels = root.split_evenly((na, 2));
    let t_end = plan.duration();
    for a in 0..na {
        let names: Vec<usize> = plan
            .labels()
            .iter()
            .filter(|l| l.arm == a + 1 && l.kind == cotopp::task::RowKind::Torque)
            .map(|l| l.joint)
            .collect();
        for (col_idx, (what, unit)) in [("positions", "q [rad]"), ("velocities", "q̇ [rad/s]")].iter().enumerate() {
            let value = |s: &PlanSample, j: usize| if col_idx == 0 { s.arms[a].q[j] } else { s.arms[a].qd[j] };
            let n = names.len();
            // The speed limits, dashed, in the velocity panel.
            let speed: Vec<f64> = names
                .iter()
                .map(|&joint| match col_idx {
                    0 => f64::INFINITY,
                    _ => plan.task.arms[a].robot.links[joint - 1].velocity_limit,
                })
                .collect();
            let (lo, hi) = samples
                .iter()
                .flat_map(|s| (0..n).map(move |j| value(s, j)))
                .chain(speed.iter().filter(|v| v.is_finite()).flat_map(|&v| [-v, v]))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            let pad = 0.08 * (hi - lo).max(1e-3);
            let mut ch = ChartBuilder::on(&panels[2 * a + col_idx])
                .caption(format!("arm {}: joint {what}", a + 1), ("sans-serif", 17))
                .margin(10)
                .x_label_area_size(34)
                .y_label_area_size(56)
                .build_cartesian_2d(0.0..t_end, lo - pad..hi + pad)?;
            ch.configure_mesh().x_desc("t [s]").y_desc(*unit).draw()?;
            for (j, joint) in names.iter().enumerate() {
                let col = joint_colour(j);
                ch.draw_series(LineSeries::new(samples.iter().map(|s| (s.t, value(s, j))), col.stroke_width(2)))?
                    .label(format!("joint {joint}"))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], col.stroke_width(2)));
                if speed[j].is_finite() {
                    dashed_limits(&mut ch, speed[j], t_end, col)?;
                }
            }
            ch.configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
    }
    Ok(())
}

/// ± `lim` as dashed lines across the chart, in the joint's colour.
fn dashed_limits<DB: DrawingBackend>(
    ch: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    lim: f64,
    t_end: f64,
    col: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for sign in [-1.0, 1.0] {
        ch.draw_series(DashedLineSeries::new([(0.0, sign * lim), (t_end, sign * lim)], 6, 4, col.mix(0.7).into()))?;
    }
    Ok(())
}
