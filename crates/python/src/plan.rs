//! `cotopp.plan`, `cotopp.plan_many` and `cotopp.Plan`: plans, their samples as
//! numpy arrays (audited as every file cotopp writes is), their constraints.

use crate::task::Task;
use crate::{Error, PlanError};
use cotopp::plan::{LoadSharing, PlanOptions};
use cotopp::topp::Solver;
use cotopp_sweep::Options;
use numpy::prelude::*;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;

/// A time-optimal plan that passed its audit.
#[pyclass(frozen, module = "cotopp")]
pub struct Plan {
    inner: Arc<cotopp::Plan>,
    /// The task and the keyword options it was planned with, to plan it again when
    /// unpickled (planning is deterministic: the same bits).
    task: Py<Task>,
    options: Py<PyDict>,
}

impl Plan {
    fn new(py: Python<'_>, p: cotopp::Plan, task: Py<Task>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let options = match options {
            Some(d) => d.copy()?.unbind(),
            None => PyDict::new(py).unbind(),
        };
        Ok(Plan { inner: Arc::new(p), task, options })
    }
}

/// The planner's options from the keyword arguments `plan`, `plan_many` and `sweep`
/// share (the CLI's flags, same names and defaults): `grid` (1000), `solver`
/// ("phase-plane" or "reachability"), `load_sharing` ("min-norm" or "optimal"),
/// `torque_scale`, `velocity_scale`, `acceleration_scale` (1.0) and `friction` (None:
/// as the task says). Any other name is a TypeError.
pub fn parse_options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options { plan: PlanOptions::default(), friction: None };
    let Some(kw) = kwargs else { return Ok(o) };
    for (k, v) in kw.iter() {
        let name: String = k.extract()?;
        // A value of the wrong type names its option (PyO3's own message does not).
        let bad = |what: &str| PyTypeError::new_err(format!("{name} must be {what}, got {v}"));
        match name.as_str() {
            "grid" => o.plan.grid = v.extract().map_err(|_| bad("an integer ≥ 0"))?,
            "solver" | "load_sharing" => {
                let text: String = v.extract().map_err(|_| bad("a str"))?;
                if name == "solver" {
                    o.plan.algorithm = text.parse::<Solver>().map_err(PyValueError::new_err)?;
                } else {
                    o.plan.load_sharing = text.parse::<LoadSharing>().map_err(PyValueError::new_err)?;
                }
            }
            "torque_scale" => o.plan.torque_scale = v.extract().map_err(|_| bad("a number"))?,
            "velocity_scale" => o.plan.velocity_scale = v.extract().map_err(|_| bad("a number"))?,
            "acceleration_scale" => o.plan.acceleration_scale = v.extract().map_err(|_| bad("a number"))?,
            "friction" => o.friction = v.extract().map_err(|_| bad("True, False or None"))?,
            other => {
                return Err(PyTypeError::new_err(format!(
                    "unknown option '{other}' (the options are grid, solver, load_sharing, torque_scale, velocity_scale, acceleration_scale and friction)"
                )));
            }
        }
    }
    Ok(o)
}

/// The task with friction set as asked (None: as the task says).
fn with_friction(task: &Arc<cotopp::Task>, friction: Option<bool>) -> Arc<cotopp::Task> {
    match friction {
        Some(f) if f != task.friction => {
            let mut t = (**task).clone();
            t.friction = f;
            Arc::new(t)
        }
        _ => task.clone(),
    }
}

/// A planner error's message, naming the keyword argument of an option it refused
/// (as the CLI names the flag).
fn message(e: &cotopp::PlanError) -> String {
    use cotopp::plan::PlanOption;
    let hint = match e {
        cotopp::PlanError::Option(o) => match o.option() {
            PlanOption::Grid => " (grid)",
            PlanOption::TorqueScale => " (torque_scale)",
            PlanOption::VelocityScale => " (velocity_scale)",
            PlanOption::AccelerationScale => " (acceleration_scale)",
            PlanOption::Solver => " (solver=\"reachability\")",
            PlanOption::SampleInterval => " (dt)",
        },
        _ => "",
    };
    format!("{e}{hint}")
}

/// A `UserWarning` (an error where the caller made warnings errors).
fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let message = std::ffi::CString::new(message).unwrap_or_default();
    PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)
}

/// Plans one task; a panic is an error, never the interpreter's end.
fn plan_one(task: &cotopp::Task, opt: &PlanOptions) -> Result<cotopp::Plan, String> {
    // Unwind safe: the task is only read, and a failed plan is dropped whole.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| cotopp::plan(task, opt).map_err(|e| message(&e))))
        .unwrap_or_else(|_| Err("internal error while planning (a panic); please report it".into()))
}

/// Plans `task` (the GIL released meanwhile). Options, as the CLI's flags: `grid`
/// (1000 intervals), `solver` ("phase-plane" or "reachability"), `load_sharing`
/// ("min-norm" or "optimal"), `torque_scale`, `velocity_scale`,
/// `acceleration_scale` (1.0) and `friction` (None: as the task says; a `UserWarning`
/// where it is on and no joint of the task has any). Raises `PlanError` where the
/// task cannot be planned or the plan fails its audit.
#[pyfunction]
#[pyo3(signature = (task, **options))]
pub fn plan(py: Python<'_>, task: Py<Task>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Plan> {
    let o = parse_options(options)?;
    let t = with_friction(&task.get().inner, o.friction);
    if let Some(note) = t.friction_note() {
        warn(py, note)?;
    }
    let p = py.detach(|| plan_one(&t, &o.plan)).map_err(PlanError::new_err)?;
    Plan::new(py, p, task, options)
}

/// What an unpickled `Plan` calls: `plan` with the options as a dict.
#[pyfunction]
#[pyo3(name = "_plan_again")]
pub fn plan_again(py: Python<'_>, task: Py<Task>, options: Bound<'_, PyDict>) -> PyResult<Plan> {
    plan(py, task, Some(&options))
}

/// Plans every task in parallel on `threads` threads (None: every core), each with
/// the same options as `plan`. A task that fails raises its error (naming its
/// place in the list), or with `return_exceptions=True` stands in the list as its
/// `PlanError`.
#[pyfunction]
#[pyo3(signature = (tasks, threads = None, return_exceptions = false, **options))]
pub fn plan_many<'py>(
    py: Python<'py>,
    tasks: Vec<Py<Task>>,
    threads: Option<usize>,
    return_exceptions: bool,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let Options { plan: opt, friction } = parse_options(options)?;
    let inner: Vec<Arc<cotopp::Task>> = tasks.iter().map(|t| with_friction(&t.get().inner, friction)).collect();
    let bare: Vec<String> =
        inner.iter().enumerate().filter(|(_, t)| t.friction_note().is_some()).map(|(k, _)| k.to_string()).collect();
    if !bare.is_empty() {
        warn(py, &format!("tasks {}: {}", bare.join(", "), cotopp::task::FRICTION_WITHOUT_ANY))?;
    }
    if threads.is_some_and(|n| n > cotopp_sweep::MAX_THREADS) {
        return Err(PyValueError::new_err(format!(
            "threads = {} is more than plan_many may use ({})",
            threads.unwrap_or(0),
            cotopp_sweep::MAX_THREADS
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::new_err(format!("cannot start plan_many's threads: {e}")))?;
    let results: Vec<Result<cotopp::Plan, String>> = py.detach(|| {
        use rayon::prelude::*;
        pool.install(|| inner.par_iter().map(|t| cotopp::par::serial(|| plan_one(t, &opt))).collect())
    });
    let out = PyList::empty(py);
    for (k, (r, t)) in results.into_iter().zip(tasks).enumerate() {
        match r {
            Ok(p) => out.append(Plan::new(py, p, t, options)?)?,
            Err(e) if return_exceptions => out.append(PlanError::new_err(e).into_value(py))?,
            Err(e) => return Err(PlanError::new_err(format!("task {k} ('{}'): {e}", t.get().inner.name))),
        }
    }
    Ok(out)
}

/// 2-D float array of `rows` × `cols` from row-major values.
fn matrix<'py>(py: Python<'py>, v: Vec<f64>, rows: usize, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

impl Plan {
    /// The instants to sample, `times` (any 1-D array-like, ascending, finite) or
    /// 0, dt, …, T, and every output at them (row-major, `layout().len()` an instant),
    /// audited as a file is; the work done without the GIL.
    fn audited_rows(&self, py: Python<'_>, times: Option<Bound<'_, PyAny>>, dt: f64) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let p = &self.inner;
        let err = |e: cotopp::PlanError| PlanError::new_err(message(&e));
        let Some(t) = times else {
            return py.detach(|| p.audited_outputs(dt)).map_err(err);
        };
        // Any array-like of numbers (a list, a float32 or strided array).
        let t = py.import("numpy")?.call_method1("ascontiguousarray", (t, "float64"))?;
        let t: PyReadonlyArray1<'_, f64> =
            t.extract().map_err(|_| PyValueError::new_err("times must be one-dimensional"))?;
        let t = t.as_slice()?.to_vec();
        if t.len() > cotopp::plan::MAX_SAMPLES {
            return Err(PyValueError::new_err(format!(
                "{} times is more than a plan is sampled at at once ({})",
                t.len(),
                cotopp::plan::MAX_SAMPLES
            )));
        }
        for (k, w) in t.iter().enumerate() {
            if !w.is_finite() {
                return Err(PyValueError::new_err(format!("times[{k}] = {w} is not finite")));
            }
            if k > 0 && t[k - 1] > *w {
                return Err(PyValueError::new_err(format!(
                    "times must be ascending: times[{}] = {} > times[{k}] = {w}",
                    k - 1,
                    t[k - 1]
                )));
            }
        }
        let rows = py.detach(|| p.audit_samples(&t, cotopp::plan::AUDITED_ROWS)).map_err(err)?;
        Ok((t, rows))
    }
}

#[pymethods]
impl Plan {
    /// T, the motion's duration, in seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &str {
        &self.inner.task.name
    }

    /// Grid intervals of the plan (refined where the solver needed it).
    #[getter]
    fn grid(&self) -> usize {
        self.inner.dynamics.s.len() - 1
    }

    /// Why the plan was made otherwise than asked (the reachability solver stood
    /// in), or None.
    #[getter]
    fn note(&self) -> Option<String> {
        self.inner.fallback.clone()
    }

    /// The switching points: dicts of s, sd (ṡ) and kind.
    #[getter]
    fn switching_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for sw in self.inner.switches() {
            let d = PyDict::new(py);
            d.set_item("s", sw.s)?;
            d.set_item("sd", sw.sd)?;
            d.set_item("kind", sw.kind.to_string())?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Where limits bind: dicts of limit (its name, as the CLI prints it), arm,
    /// joint, kind, s_from and s_to.
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for sat in self.inner.saturations() {
            let d = PyDict::new(py);
            d.set_item("limit", sat.to_string())?;
            d.set_item("arm", sat.arm)?;
            d.set_item("joint", sat.joint)?;
            d.set_item("kind", sat.kind.to_string())?;
            d.set_item("s_from", sat.s_from)?;
            d.set_item("s_to", sat.s_to)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The largest force any arm applies to the object, in newtons, at the profile's knots.
    #[getter]
    fn peak_grasp_force(&self) -> f64 {
        self.inner.peak_grasp_force()
    }

    /// Where planning spent its time, in seconds: coefficients, solve and total.
    #[getter]
    fn timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.inner.timing;
        let d = PyDict::new(py);
        d.set_item("coefficients", t.coefficients)?;
        d.set_item("solve", t.solve)?;
        d.set_item("total", t.total)?;
        Ok(d)
    }

    /// The outputs' (name, unit) after time, in the CSV's and `outputs`' order.
    #[getter]
    fn columns(&self) -> Vec<(String, String)> {
        self.inner.layout().columns().iter().map(|c| (c.name.clone(), c.unit.to_string())).collect()
    }

    /// Instants 0, dt, 2dt, … and T (what `sample` and `to_csv` take by default).
    #[pyo3(signature = (dt = 0.001))]
    fn sample_times<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = self.inner.sample_times(dt).map_err(|e| PlanError::new_err(message(&e)))?;
        Ok(PyArray1::from_vec(py, t))
    }

    /// The plan at `times` (1-D ascending, clamped to [0, T]; default 0, dt, …, T),
    /// audited: a dict of numpy arrays `t`, `s`, `sd`, `sdd` (n,), `object` (n, 3)
    /// and `arms`, a list of dicts per arm: `q`, `qd`, `qdd`, `tau` (n, joints) and
    /// `force` (n, 3), the force it applies to the object.
    #[pyo3(signature = (times = None, dt = 0.001))]
    fn sample<'py>(&self, py: Python<'py>, times: Option<Bound<'py, PyAny>>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        let (times, out) = self.audited_rows(py, times, dt)?;
        let n = self.inner.layout().len();
        let rows = times.len();
        let col = |c: usize, w: usize| -> Vec<f64> {
            out.chunks_exact(n.max(1)).flat_map(|r| r[c..c + w].iter().copied()).collect()
        };
        let layout = self.inner.layout();
        let d = PyDict::new(py);
        d.set_item("s", PyArray1::from_vec(py, col(0, 1)))?;
        d.set_item("sd", PyArray1::from_vec(py, col(1, 1)))?;
        d.set_item("sdd", PyArray1::from_vec(py, col(2, 1)))?;
        d.set_item("t", PyArray1::from_vec(py, times))?;
        d.set_item("object", matrix(py, col(layout.object(), 3), rows, 3)?)?;
        let arms = PyList::empty(py);
        for a in 0..self.inner.task.arms.len() {
            let c = layout.arm(a);
            let j = c.joints;
            let arm = PyDict::new(py);
            arm.set_item("q", matrix(py, col(c.q, j), rows, j)?)?;
            arm.set_item("qd", matrix(py, col(c.qd(), j), rows, j)?)?;
            arm.set_item("qdd", matrix(py, col(c.qdd(), j), rows, j)?)?;
            arm.set_item("tau", matrix(py, col(c.tau(), j), rows, j)?)?;
            arm.set_item("force", matrix(py, col(layout.force(a), 3), rows, 3)?)?;
            arms.append(arm)?;
        }
        d.set_item("arms", arms)?;
        Ok(d)
    }

    /// Every output at `times` (default 0, dt, …, T), audited, as one (n, 1 + outputs)
    /// array whose first column is the time: the CSV's rows, `columns` naming the rest.
    #[pyo3(signature = (times = None, dt = 0.001))]
    fn outputs<'py>(&self, py: Python<'py>, times: Option<Bound<'py, PyAny>>, dt: f64) -> PyResult<Bound<'py, PyAny>> {
        let (times, out) = self.audited_rows(py, times, dt)?;
        let n = self.inner.layout().len();
        let mut table = Vec::with_capacity(times.len() * (n + 1));
        for (row, &t) in out.chunks_exact(n.max(1)).zip(&times) {
            table.push(t);
            table.extend_from_slice(row);
        }
        matrix(py, table, times.len(), n + 1)
    }

    /// Writes the plan at 0, dt, …, T as the CLI's `--csv` does (audited, atomically).
    #[pyo3(signature = (path, dt = 0.001))]
    fn to_csv(&self, py: Python<'_>, path: PathBuf, dt: f64) -> PyResult<()> {
        let p = &self.inner;
        py.detach(|| -> Result<(), String> {
            let (times, rows) = p.audited_outputs(dt).map_err(|e| message(&e))?;
            p.write_csv(&path, &times, &rows).map_err(|e| e.to_string())
        })
        .map_err(PlanError::new_err)
    }

    /// The solver's constraints on the plan's grid, as toppra takes them: `s` (N+1,),
    /// `a`, `b`, `c`, `d`, `lo`, `hi` (N+1, K) with lo ≤ a·s̈ + b·ṡ² + c + d·ṡ (+ e·λ) ≤ hi,
    /// `e` (N+1, K, m) for m free internal forces λ (m = 0: none), and `labels`, a
    /// list of K dicts (arm, joint, kind, limit) naming each row.
    fn constraints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner.dynamics.constraints;
        let nodes = c.s.len();
        let d = PyDict::new(py);
        d.set_item("s", PyArray1::from_vec(py, c.s.clone()))?;
        for (name, v) in [("a", &c.a), ("b", &c.b), ("c", &c.c), ("d", &c.d), ("lo", &c.lo), ("hi", &c.hi)] {
            d.set_item(name, matrix(py, v.clone(), nodes, c.k)?)?;
        }
        d.set_item("e", PyArray1::from_vec(py, c.e.clone()).reshape([nodes, c.k, c.m])?)?;
        let labels = PyList::empty(py);
        for l in self.inner.labels() {
            let ld = PyDict::new(py);
            ld.set_item("arm", l.arm)?;
            ld.set_item("joint", l.joint)?;
            ld.set_item("kind", l.kind.to_string())?;
            ld.set_item("limit", l.physical_limit())?;
            labels.append(ld)?;
        }
        d.set_item("labels", labels)?;
        Ok(d)
    }

    /// Pickled as the task and options it was planned with: unpickling plans again
    /// (deterministic, so the same plan; a script task needs its script at that path).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let again = py.import("cotopp._native")?.getattr("_plan_again")?;
        let args = (self.task.clone_ref(py), self.options.clone_ref(py)).into_pyobject(py)?.into_any();
        Ok((again, args))
    }

    fn __repr__(&self) -> String {
        format!("<cotopp.Plan '{}': T = {:.9} s on {} intervals>", self.inner.task.name, self.duration(), self.grid())
    }
}
