//! Planning the points: each one loads the script with its parameters and plans
//! it, on a pool of threads (each plan unsplit: the pool already fills the cores),
//! in batches so the caller can save what has finished and stop between points.

use cotopp::plan::{PlanOptions, plan};
use cotopp_script::params::Params;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// How every point is planned.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The planner's options.
    pub plan: PlanOptions,
    /// Joint friction on or off, whatever the script says (None: as it says).
    pub friction: Option<bool>,
}

/// What a plan that succeeded reports.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// T \[s].
    pub duration: f64,
    /// The limits that bind somewhere (`arm 1 joint 2`, …), each once, in order of
    /// first saturation.
    pub saturated: Vec<String>,
    /// [`cotopp::plan::Plan::peak_grasp_force`] \[N].
    pub peak_grasp_force: f64,
    /// Why the plan was made otherwise than asked (the stand-in solver; friction asked
    /// of a task without any), if it was.
    pub note: Option<String>,
}

/// One point of a sweep: its parameters and T or the error.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The point's parameter values, as swept.
    pub params: Params,
    /// The plan's summary, or why there is none.
    pub result: Result<Summary, String>,
    /// Loading and planning, wall clock \[s].
    pub seconds: f64,
}

/// Loads `script` with `params` and plans it. Never panics: a panic anywhere in
/// loading or planning is this row's error and the sweep goes on. The row's
/// parameters are the values the script got (`--set mass=1.0` and `mass=1` are the
/// same point), or as given where it did not load.
pub fn plan_point(script: &Path, params: &Params, opt: &Options) -> Row {
    let start = std::time::Instant::now();
    let mut got = params.clone();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| summary(script, params, opt, &mut got)))
        .unwrap_or_else(|p| {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(format!("internal error: {msg}"))
        });
    Row { params: got, result, seconds: start.elapsed().as_secs_f64() }
}

fn summary(script: &Path, params: &Params, opt: &Options, got: &mut Params) -> Result<Summary, String> {
    // A sweep's scripts do not print into the table's terminal point by point.
    let load = cotopp_script::LoadOptions { print: std::sync::Arc::new(|_: &str| {}), params: params.clone() };
    let loaded = cotopp_script::load_with(script, &load).map_err(|e| e.to_string())?;
    for p in &loaded.params {
        if let Some(v) = got.get_mut(&p.name) {
            *v = p.value.clone();
        }
    }
    let mut task = loaded.task;
    if let Some(f) = opt.friction {
        task.friction = f;
    }
    let p = plan(&task, &opt.plan).map_err(|e| e.to_string())?;
    // Friction asked of a task without any is said in the row (as the CLI warns).
    let note = match (task.friction_note(), &p.fallback) {
        (Some(b), Some(f)) => Some(format!("{b}; {f}")),
        (b, f) => b.map(String::from).or_else(|| f.clone()),
    };
    let mut saturated: Vec<String> = Vec::new();
    for s in p.saturations() {
        let name = s.to_string();
        if !saturated.contains(&name) {
            saturated.push(name);
        }
    }
    Ok(Summary { duration: p.duration(), saturated, peak_grasp_force: p.peak_grasp_force(), note })
}

/// Plans every point on `threads` threads (0: the machine's cores), results in the
/// points' order. After each batch, `finished` gets the rows so far (to save them,
/// show progress); once `stop` is set, points not yet started are not planned and
/// the rows returned are those that finished.
pub fn run(
    script: &Path,
    points: &[Params],
    opt: &Options,
    threads: usize,
    stop: &AtomicBool,
    mut finished: impl FnMut(&[Row]),
) -> Result<Vec<Row>, String> {
    use rayon::prelude::*;
    if threads > crate::MAX_THREADS {
        return Err(format!("{threads} threads is more than a sweep may use ({})", crate::MAX_THREADS));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|k| format!("cotopp-sweep-{k}"))
        .build()
        .map_err(|e| format!("cannot start the sweep's threads: {e}"))?;
    // Batches of a few points per thread: progress and saving every ~0.1 s of plans,
    // little idle time at each batch's end.
    let batch = 16 * pool.current_num_threads();
    let mut rows: Vec<Row> = Vec::with_capacity(points.len());
    for chunk in points.chunks(batch) {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let done: Vec<Option<Row>> = pool.install(|| {
            chunk
                .par_iter()
                .map(|p| (!stop.load(Ordering::Relaxed)).then(|| cotopp::par::serial(|| plan_point(script, p, opt))))
                .collect()
        });
        rows.extend(done.into_iter().flatten());
        finished(&rows);
    }
    Ok(rows)
}
