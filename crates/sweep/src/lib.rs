//! Design sweeps: one task script planned at every combination of values of its
//! parameters (`param(..)` in the script), in parallel, into one table of T or the
//! error, the saturated limits, the peak grasp force and the plan time per point.
//! The CLI's `cotopp sweep` and Python's `cotopp.sweep` are this crate; a cluster
//! runs it in batches ([`run`] over a slice of [`points`]).
//!
//! ```
//! use cotopp_sweep::{Axis, points};
//! let axes: Vec<Axis> = ["mass=1:2:0.5", "side=left,right"].iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
//! assert_eq!(points(&axes, usize::MAX)?.len(), 3 * 2);
//! # Ok::<(), cotopp_sweep::SweepError>(())
//! ```

#![warn(missing_docs)]

mod axis;
mod run;
mod table;

pub use axis::{Axis, points};
pub use run::{Options, Row, Summary, plan_point, run};
pub use table::{columns, write_csv, write_table};

/// A sweep that cannot run as given.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SweepError {
    /// A `--set` that is not `NAME=FROM:TO:STEP`, `NAME=A,B,…` or `NAME=VALUE`.
    #[error("--set {spec}: {msg}")]
    Axis {
        /// What was given.
        spec: String,
        /// What is wrong with it.
        msg: String,
    },
    /// More points than allowed without confirmation.
    #[error("the sweep has {count} points, more than {cap} (pass --yes to run it anyway, or use coarser steps)")]
    TooLarge {
        /// Points the axes make.
        count: u128,
        /// The largest sweep run without confirmation.
        cap: usize,
    },
    /// The same parameter swept twice.
    #[error("parameter '{0}' is swept twice")]
    Repeated(String),
}

/// The most threads a sweep (or `plan_many`) may ask for: far above any machine's
/// cores, far below what would exhaust the host's threads.
pub const MAX_THREADS: usize = 1024;

/// The most points a sweep runs without the caller confirming (about 10 minutes of
/// reference-task plans on two cores).
pub const UNCONFIRMED_POINTS: usize = 100_000;

/// The most points a sweep runs at all (its parameter table alone is then ≈ 1 GB).
pub const MAX_POINTS: usize = 10_000_000;
