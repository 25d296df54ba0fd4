//! The README's figures for the reference task: the phase plane (MVC, the
//! acceleration/deceleration curves, the optimal ṡ(s) and its switching point — the
//! paper's fig. 6) and both arms' joint torques against time with the limits (fig. 7).
//! `cargo run --release --example figures` writes docs/phase-plane.svg and docs/torques.svg.

use cotopp::plan::{PlanOptions, plan};
use cotopp::task::reference::paper1989;
use plotters::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = plan(&paper1989(), &PlanOptions::default())?;
    std::fs::create_dir_all("docs")?;

    let s = &p.dynamics.s;
    let mvc: Vec<(f64, f64)> = s.iter().zip(&p.profile.mvc).filter(|(_, x)| x.is_finite()).map(|(s, x)| (*s, x.sqrt())).collect();
    let top = mvc.iter().map(|v| v.1).fold(0.0, f64::max).min(40.0);
    let root = SVGBackend::new("docs/phase-plane.svg", (760, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut ch = ChartBuilder::on(&root)
        .caption("Reference task: phase plane", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..1.0, 0.0..top * 1.05)?;
    ch.configure_mesh().x_desc("path parameter s").y_desc("ṡ [1/s]").draw()?;
    ch.draw_series(LineSeries::new(mvc.clone(), RED.stroke_width(2)))?.label("maximum velocity curve (LBC)").legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
    for c in &p.profile.curves {
        let pts: Vec<(f64, f64)> = c.s.iter().zip(&c.x).filter(|(_, x)| x.sqrt() <= top * 1.05).map(|(s, x)| (*s, x.sqrt())).collect();
        ch.draw_series(LineSeries::new(pts, BLUE.mix(0.35).stroke_width(1)))?;
    }
    let prof: Vec<(f64, f64)> = p.profile.knots.iter().map(|k| (k.s, k.x.sqrt())).collect();
    ch.draw_series(LineSeries::new(prof, BLACK.stroke_width(2)))?.label(format!("optimal ṡ(s), T = {:.5} s", p.duration())).legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
    ch.draw_series(p.switches().iter().map(|sw| Circle::new((sw.s, sw.sd), 5, GREEN.filled())))?.label("switching point").legend(|(x, y)| Circle::new((x + 9, y), 4, GREEN.filled()));
    ch.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).position(SeriesLabelPosition::LowerRight).draw()?;
    root.present()?;

    let times = p.sample_times(p.duration() / 600.0);
    let samples: Vec<_> = times.iter().map(|&t| p.sample(t)).collect();
    let root = SVGBackend::new("docs/torques.svg", (760, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 1));
    let colours = [RED, BLUE, GREEN];
    for (a, area) in panels.iter().enumerate() {
        let mut ch = ChartBuilder::on(area)
            .caption(format!("arm {} joint torques (dashed: limits)", a + 1), ("sans-serif", 17))
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..p.duration(), -200.0..200.0)?;
        ch.configure_mesh().x_desc("t [s]").y_desc("τ [N m]").draw()?;
        for j in 0..3 {
            let lim = p.labels()[3 * a + j].limit;
            let col = colours[j];
            ch.draw_series(LineSeries::new(samples.iter().map(|s| (s.t, s.arms[a].tau[j])), col.stroke_width(2)))?
                .label(format!("joint {} (±{lim} N m)", j + 1))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], col));
            for sign in [-1.0, 1.0] {
                ch.draw_series(DashedLineSeries::new([(0.0, sign * lim), (p.duration(), sign * lim)], 6, 4, col.mix(0.6).into()))?;
            }
        }
        ch.configure_series_labels().background_style(WHITE.mix(0.9)).border_style(BLACK).position(SeriesLabelPosition::LowerLeft).draw()?;
    }
    root.present()?;
    println!("wrote docs/phase-plane.svg and docs/torques.svg");
    Ok(())
}
