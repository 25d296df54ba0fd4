//! A plan's samples as a file: the CSV every front end writes (the CLI's `--csv`,
//! Python's `Plan.to_csv`), audited before it is written and written whole.

use super::{Plan, PlanError};
use std::io::Write;
use std::path::Path;

/// Instants of a file re-evaluated from first principles before it is written (all
/// of them are checked for consistency): [`Plan::audit_samples`]'s `most`.
pub const AUDITED_ROWS: usize = 2000;

impl Plan {
    /// The instants 0, dt, 2dt, …, T of a file, audited ([`Plan::audit_samples`]):
    /// what a file may promise.
    pub fn audited_times(&self, dt: f64) -> Result<Vec<f64>, PlanError> {
        let times = self.sample_times(dt)?;
        self.audit_samples(&times, AUDITED_ROWS)?;
        Ok(times)
    }

    /// Writes the CSV of the plan at `times` (audited by the caller, e.g. from
    /// [`Plan::audited_times`]): a `time` column, then [`Plan::layout`]'s columns, every
    /// value to 17 significant digits, atomically ([`crate::output::write_atomic`]).
    pub fn write_csv(&self, path: &Path, times: &[f64]) -> Result<(), crate::output::WriteError> {
        crate::output::write_atomic(path, |w| {
            let mut w = std::io::BufWriter::new(w);
            let layout = self.layout();
            // The names are ours (`arm1.q[2]`): nothing in them needs CSV quoting.
            let names: Vec<&str> =
                std::iter::once("time").chain(layout.columns().iter().map(|c| c.name.as_str())).collect();
            writeln!(w, "{}", names.join(","))?;
            let mut row = vec![0.0; 1 + layout.len()];
            for &t in times {
                row[0] = t;
                self.write_outputs(t, &mut row[1..]);
                for (k, v) in row.iter().enumerate() {
                    if k > 0 {
                        w.write_all(b",")?;
                    }
                    write!(w, "{v:.17e}")?;
                }
                w.write_all(b"\n")?;
            }
            w.flush()
        })
    }
}
