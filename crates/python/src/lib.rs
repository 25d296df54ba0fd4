//! `cotopp._native`: the planner for Python. Tasks from scripts (with parameters)
//! or the built-in reference, plans with numpy samples and constraint arrays,
//! many plans in parallel and sweeps; planning releases the GIL. The package
//! `cotopp` (python/cotopp) re-exports it with its type stubs.

// The extension's own allocations (not Python's): counted, so a script's memory
// budget holds in Python as in the CLI and the FMU; mimalloc, as the CLI's, since
// a script path allocates at every operation.
#[global_allocator]
static ALLOC: cotopp_script::alloc::Counting<mimalloc::MiMalloc> = cotopp_script::alloc::Counting(mimalloc::MiMalloc);

mod convert;
mod plan;
mod sweep;
mod task;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(cotopp, Error, PyException, "Any error of cotopp.");
create_exception!(cotopp, ScriptError, Error, "A task script that cannot be loaded (file:line:col: why).");
create_exception!(cotopp, PlanError, Error, "A task that cannot be planned, or a plan that failed its audit.");
create_exception!(cotopp, SweepError, Error, "A sweep that cannot run as given.");

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ScriptError", py.get_type::<ScriptError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    m.add_class::<task::Task>()?;
    m.add_class::<plan::Plan>()?;
    m.add_function(wrap_pyfunction!(task::load, m)?)?;
    m.add_function(wrap_pyfunction!(task::reference, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan_many, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan_again, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_points, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
