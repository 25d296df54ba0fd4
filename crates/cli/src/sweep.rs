//! `cotopp sweep`: the points of the `--set` axes planned on every core, with a
//! progress bar on a terminal, the table saved atomically every few seconds and
//! once more at the end, and Ctrl-C stopping between points with every finished
//! row kept.

use cotopp_sweep::{Axis, Options, Row, UNCONFIRMED_POINTS};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often a running sweep's table is saved.
const SAVE_EVERY: Duration = Duration::from_secs(2);

/// Runs the sweep; the summary goes to stdout, the table to `csv` (or stdout if none).
pub fn run(
    script: &Path,
    set: &[String],
    csv: Option<&Path>,
    threads: usize,
    confirmed: bool,
    opt: &Options,
) -> Result<(), Box<dyn std::error::Error>> {
    let axes: Vec<Axis> = set.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let points = cotopp_sweep::points(&axes, if confirmed { usize::MAX } else { UNCONFIRMED_POINTS })?;
    if let Some(out) = csv {
        let source = cotopp::output::identity(script);
        cotopp::output::distinct(&[("--csv", out.to_path_buf())], &[("the task script", source)])?;
    }
    let names: Vec<String> = axes.iter().map(|a| a.name.clone()).collect();
    // An unwritable table fails now, not after the sweep's work.
    if let Some(out) = csv {
        cotopp_sweep::write_table(out, &names, &[])?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A second Ctrl-C while the last rows finish is not needed: one stops between points.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(points.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} plans, {elapsed} (about {eta} to go)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let start = Instant::now();
    let mut saved = Instant::now();
    let mut save_error = None;
    let rows = cotopp_sweep::run(script, &points, opt, threads, &stop, |rows: &[Row]| {
        if let Some(b) = &bar {
            b.set_position(rows.len() as u64);
        }
        if let Some(out) = csv
            && saved.elapsed() > SAVE_EVERY
            && save_error.is_none()
        {
            save_error = cotopp_sweep::write_table(out, &names, rows).err();
            saved = Instant::now();
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    match csv {
        Some(out) => {
            cotopp_sweep::write_table(out, &names, &rows)?;
            eprintln!("wrote {}", out.display());
        }
        None => {
            let mut text = Vec::new();
            cotopp_sweep::write_csv(&mut text, &names, &rows)?;
            use std::io::Write as _;
            // A closed pipe (`cotopp sweep … | head`) is not an error.
            let _ = std::io::stdout().write_all(&text);
        }
    }
    if let Some(e) = save_error {
        eprintln!("note: saving the table while the sweep ran failed once ({e}); the final table is complete");
    }
    let failed = rows.iter().filter(|r| r.result.is_err()).count();
    eprintln!(
        "{} of {} points planned in {:.1} s ({} failed{})",
        rows.len(),
        points.len(),
        start.elapsed().as_secs_f64(),
        failed,
        if stop.load(Ordering::Relaxed) { "; interrupted: the table holds the rows that finished" } else { "" }
    );
    if stop.load(Ordering::Relaxed) {
        return Err("interrupted".into());
    }
    Ok(())
}
