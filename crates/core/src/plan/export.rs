//! A plan's samples as a file: the CSV every front end writes (the CLI's `--csv`,
//! Python's `Plan.to_csv`), audited before it is written and written whole.

use super::{Plan, PlanError};
use std::io::Write;
use std::path::Path;

/// Instants of a file re-evaluated from first principles before it is written (all
/// of them are checked for consistency): [`Plan::audit_samples`]'s `most`.
pub const AUDITED_ROWS: usize = 2000;

impl Plan {
    /// Every output of [`Plan::layout`] at each of `times`, row-major (`layout().len()`
    /// values an instant).
    pub fn outputs_at(&self, times: &[f64]) -> Vec<f64> {
        let n = self.layout().len();
        let mut out = vec![0.0; times.len() * n];
        for (row, &t) in out.chunks_exact_mut(n.max(1)).zip(times) {
            self.write_outputs(t, row);
        }
        out
    }

    /// The instants 0, dt, 2dt, …, T of a file and the outputs there, audited
    /// ([`Plan::audit_samples`]): what a file may promise.
    pub fn audited_outputs(&self, dt: f64) -> Result<(Vec<f64>, Vec<f64>), PlanError> {
        let times = self.sample_times(dt)?;
        let rows = self.audit_samples(&times, AUDITED_ROWS)?;
        Ok((times, rows))
    }

    /// Writes the CSV of the outputs `rows` (row-major) at `times`, audited by the
    /// caller ([`Plan::audited_outputs`]): a `time` column, then [`Plan::layout`]'s
    /// columns, every value to 17 significant digits, atomically
    /// ([`crate::output::write_atomic`]).
    pub fn write_csv(&self, path: &Path, times: &[f64], rows: &[f64]) -> Result<(), crate::output::WriteError> {
        crate::output::write_atomic(path, |w| {
            let mut w = std::io::BufWriter::new(w);
            let layout = self.layout();
            // The names are ours (`arm1.q[2]`): nothing in them needs CSV quoting.
            let names: Vec<&str> =
                std::iter::once("time").chain(layout.columns().iter().map(|c| c.name.as_str())).collect();
            writeln!(w, "{}", names.join(","))?;
            for (&t, row) in times.iter().zip(rows.chunks_exact(layout.len().max(1))) {
                write!(w, "{t:.17e}")?;
                for v in row {
                    write!(w, ",{v:.17e}")?;
                }
                w.write_all(b"\n")?;
            }
            w.flush()
        })
    }
}
