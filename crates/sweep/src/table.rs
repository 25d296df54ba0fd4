//! A sweep's table: one CSV row per point that finished, the swept parameters
//! first, written atomically (a reader never sees half a table; an interrupted
//! sweep's table keeps every row saved before).

use crate::Row;
use cotopp_script::params::Value;
use std::path::Path;

/// The columns after the parameters'.
pub fn columns() -> [&'static str; 6] {
    ["T_s", "error", "saturated", "peak_grasp_force_N", "plan_ms", "note"]
}

/// Writes `rows` to `path` (atomically) with the parameters `names` as its first columns.
pub fn write_table(path: &Path, names: &[String], rows: &[Row]) -> Result<(), cotopp::output::WriteError> {
    cotopp::output::write_atomic(path, |w| write_csv(w, names, rows))
}

/// [`write_table`] into any writer (a terminal, a pipe).
pub fn write_csv(w: &mut dyn std::io::Write, names: &[String], rows: &[Row]) -> std::io::Result<()> {
    {
        let mut w = csv::Writer::from_writer(w);
        let header = names.iter().map(String::as_str).chain(columns());
        w.write_record(header).map_err(std::io::Error::other)?;
        for r in rows {
            let mut rec: Vec<String> = names.iter().map(|n| r.params.get(n).map(cell).unwrap_or_default()).collect();
            match &r.result {
                Ok(s) => rec.extend([
                    format!("{:.12}", s.duration),
                    String::new(),
                    s.saturated.join("; "),
                    format!("{:.6}", s.peak_grasp_force),
                    format!("{:.3}", r.seconds * 1e3),
                    s.note.clone().unwrap_or_default(),
                ]),
                Err(e) => rec.extend([
                    String::new(),
                    e.clone(),
                    String::new(),
                    String::new(),
                    format!("{:.3}", r.seconds * 1e3),
                    String::new(),
                ]),
            }
            w.write_record(&rec).map_err(std::io::Error::other)?;
        }
        w.flush()
    }
}

/// A parameter's value as a cell: numbers in full precision and shortest form (1e-300,
/// not 300 digits), text as given.
fn cell(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("{x:?}"),
        Value::Text(t) => t.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_exact_and_short() {
        for (x, text) in
            [(1.0, "1.0"), (0.95, "0.95"), (1e-300, "1e-300"), (1e308, "1e308"), (0.1 + 0.2, "0.30000000000000004")]
        {
            assert_eq!(cell(&Value::Number(x)), text);
            assert_eq!(text.parse::<f64>().unwrap(), x);
        }
        assert_eq!(cell(&Value::Text("left".into())), "left");
    }
}
