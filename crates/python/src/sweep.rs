//! `cotopp.sweep` and `cotopp.sweep_points`: the CLI's `cotopp sweep` for Python,
//! and the points a cluster splits into batches (python/cotopp/dask.py).

use crate::{PlanError, SweepError, convert};
use cotopp_script::params::Params;
use cotopp_sweep::Axis;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// The axes of a dict: name → a list of values, or a "FROM:TO:STEP" range.
fn axes(d: &Bound<'_, PyDict>) -> PyResult<Vec<Axis>> {
    let mut out = Vec::new();
    for (k, v) in d.iter() {
        let name: String =
            k.extract().map_err(|_| PyTypeError::new_err(format!("a parameter's name must be a str, got {k}")))?;
        let axis = if v.is_instance_of::<PyString>() {
            let spec: String = v.extract()?;
            format!("{name}={spec}").parse::<Axis>().map_err(|e| SweepError::new_err(e.to_string()))?
        } else {
            let values = v
                .try_iter()
                .map_err(|_| PyTypeError::new_err(format!("axis '{name}' must be a list of values or 'FROM:TO:STEP'")))?
                .map(|x| convert::value(&x?, &name))
                .collect::<PyResult<Vec<_>>>()?;
            if !cotopp_script::params::valid_name(&name) {
                return Err(SweepError::new_err(format!("'{name}' is not a parameter name")));
            }
            Axis { name, values }
        };
        out.push(axis);
    }
    Ok(out)
}

/// Every combination of the axes' values (the last axis fastest), as parameter
/// dicts; more than `cap` points is an error.
#[pyfunction]
#[pyo3(signature = (axes, cap = cotopp_sweep::UNCONFIRMED_POINTS))]
pub fn sweep_points<'py>(py: Python<'py>, axes: &Bound<'py, PyDict>, cap: usize) -> PyResult<Bound<'py, PyList>> {
    let points = cotopp_sweep::points(&self::axes(axes)?, cap).map_err(|e| SweepError::new_err(e.to_string()))?;
    let out = PyList::empty(py);
    for p in &points {
        out.append(convert::params_to_py(py, p)?)?;
    }
    Ok(out)
}

/// Plans `script` at every point: the combinations of `axes` (as `sweep_points`),
/// or the parameter dicts `points` (a batch of a larger sweep). One dict per point,
/// in order: its parameters, then `T` (None if it failed), `error` (None if it
/// planned), `saturated` (limit names), `peak_grasp_force`, `plan_time` (seconds) and
/// `note`. A point that fails is a row, never an exception. `csv`: also write the
/// table as `cotopp sweep --csv` does (atomically).
#[pyfunction]
#[pyo3(signature = (script, axes = None, points = None, threads = None, cap = cotopp_sweep::UNCONFIRMED_POINTS, csv = None, **options))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    script: PathBuf,
    axes: Option<&Bound<'py, PyDict>>,
    points: Option<Vec<Bound<'py, PyDict>>>,
    threads: Option<usize>,
    cap: usize,
    csv: Option<PathBuf>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let opt = crate::plan::parse_options(options)?;
    // The rows' parameters in the axes' order (or the first point's).
    let (names, points): (Vec<String>, Vec<Params>) = match (axes, points) {
        (Some(a), None) => {
            let axes = self::axes(a)?;
            let names = axes.iter().map(|a| a.name.clone()).collect();
            (names, cotopp_sweep::points(&axes, cap).map_err(|e| SweepError::new_err(e.to_string()))?)
        }
        (None, Some(p)) => {
            let names = p.first().map(|d| d.keys().iter().map(|k| k.to_string()).collect()).unwrap_or_default();
            (names, p.iter().map(|d| convert::params(Some(d))).collect::<PyResult<_>>()?)
        }
        (None, None) => (Vec::new(), vec![Params::new()]),
        (Some(_), Some(_)) => return Err(PyTypeError::new_err("give axes or points, not both")),
    };
    let stop = AtomicBool::new(false);
    let rows = py
        .detach(|| cotopp_sweep::run(&script, &points, &opt, threads.unwrap_or(0), &stop, |_| {}))
        .map_err(PlanError::new_err)?;
    if let Some(path) = &csv {
        cotopp_sweep::write_table(path, &names, &rows).map_err(|e| PlanError::new_err(e.to_string()))?;
    }
    let out = PyList::empty(py);
    for r in &rows {
        let d = PyDict::new(py);
        for n in names.iter().chain(r.params.keys().filter(|k| !names.contains(k))) {
            if let Some(v) = r.params.get(n) {
                d.set_item(n, convert::to_py(py, v)?)?;
            }
        }
        match &r.result {
            Ok(s) => {
                d.set_item("T", s.duration)?;
                d.set_item("error", py.None())?;
                d.set_item("saturated", s.saturated.clone())?;
                d.set_item("peak_grasp_force", s.peak_grasp_force)?;
                d.set_item("note", s.note.clone())?;
            }
            Err(e) => {
                d.set_item("T", py.None())?;
                d.set_item("error", e)?;
                d.set_item("saturated", Vec::<String>::new())?;
                d.set_item("peak_grasp_force", py.None())?;
                d.set_item("note", py.None())?;
            }
        }
        d.set_item("plan_time", r.seconds)?;
        out.append(d)?;
    }
    Ok(out)
}
