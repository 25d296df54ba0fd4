//! `cotopp.Task`: a task loaded from a script (with its parameters) or built in.

use crate::ScriptError;
use crate::convert;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// A task to plan: robots, placements, object, grasps, path and limits.
#[pyclass(frozen, module = "cotopp")]
pub struct Task {
    pub inner: Arc<cotopp::Task>,
    /// The parameters the script read (name, default, value).
    params: Vec<cotopp_script::params::Param>,
    /// How it was made, to make it again (pickling: dask sends tasks to workers).
    origin: Origin,
}

enum Origin {
    /// A script and the parameters set.
    Script {
        path: PathBuf,
        given: cotopp_script::params::Params,
    },
    Reference {
        six_joint: bool,
    },
}

#[pymethods]
impl Task {
    /// The task's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// How many arms carry the object.
    #[getter]
    fn arms(&self) -> usize {
        self.inner.arms.len()
    }

    /// Per arm, its moving joints' numbers (1-based, in chain order).
    #[getter]
    fn joints(&self) -> Vec<Vec<usize>> {
        self.inner.arms.iter().map(|a| a.robot.active_joints().iter().map(|j| j + 1).collect()).collect()
    }

    /// The parameters the script read, name → value (what it got: set or default).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in &self.params {
            d.set_item(&p.name, convert::to_py(py, &p.value)?)?;
        }
        Ok(d)
    }

    /// The parameters' defaults, name → default.
    #[getter]
    fn defaults<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in &self.params {
            d.set_item(&p.name, convert::to_py(py, &p.default)?)?;
        }
        Ok(d)
    }

    /// The script the task was loaded from (None: built in).
    #[getter]
    fn script(&self) -> Option<PathBuf> {
        match &self.origin {
            Origin::Script { path, .. } => Some(path.clone()),
            Origin::Reference { .. } => None,
        }
    }

    /// Pickled as how it was made: the script's path and the parameters set (the
    /// unpickling process loads the script again: it must be at that path), or the
    /// built-in task.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let native = py.import("cotopp._native")?;
        match &self.origin {
            Origin::Script { path, given } => {
                let args = (path.clone(), convert::params_to_py(py, given)?).into_pyobject(py)?.into_any();
                Ok((native.getattr("load")?, args))
            }
            Origin::Reference { six_joint } => {
                Ok((native.getattr("reference")?, (*six_joint,).into_pyobject(py)?.into_any()))
            }
        }
    }

    fn __repr__(&self) -> String {
        let joints: Vec<String> = self.joints().iter().map(|j| j.len().to_string()).collect();
        format!("<cotopp.Task '{}': {} arms ({} moving joints)>", self.inner.name, self.arms(), joints.join(" + "))
    }
}

/// Loads a task script (.rhai); `params` sets the values its `param(name, default)`
/// calls read (each must be read; values take the default's type).
#[pyfunction]
#[pyo3(signature = (script, params = None))]
pub fn load(py: Python<'_>, script: PathBuf, params: Option<&Bound<'_, PyDict>>) -> PyResult<Task> {
    let params = convert::params(params)?;
    // The script's print goes to Python's sys.stderr (a notebook shows it), tagged as
    // the CLI's is; also from a plan's threads, which take the GIL for it.
    let print: cotopp_script::engine::PrintSink = Arc::new(|s: &str| {
        Python::attach(|py| {
            let line = format!("[script] {s}\n");
            let _ = py.import("sys").and_then(|sys| sys.getattr("stderr")?.call_method1("write", (line,)));
        })
    });
    let opt = cotopp_script::LoadOptions { params, print };
    let loaded =
        py.detach(|| cotopp_script::load_with(&script, &opt)).map_err(|e| ScriptError::new_err(e.to_string()))?;
    // Absolute: a pickled task is loaded again in another process, maybe another folder.
    let path = std::path::absolute(&script).unwrap_or(script);
    Ok(Task { inner: Arc::new(loaded.task), params: loaded.params, origin: Origin::Script { path, given: opt.params } })
}

/// The built-in reference task (two three-joint PUMA 560 arms, the paper's path and
/// sphere), or its six-joint variant with rigid grasps.
#[pyfunction]
#[pyo3(signature = (six_joint = false))]
pub fn reference(six_joint: bool) -> Task {
    let task = if six_joint { cotopp::task::reference::paper1989_6dof() } else { cotopp::task::reference::paper1989() };
    Task { inner: Arc::new(task), params: Vec::new(), origin: Origin::Reference { six_joint } }
}
