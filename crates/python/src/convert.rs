//! Python values ↔ script parameter values.

use cotopp_script::params::{Params, Value};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

/// A Python value as a parameter value: float, int, bool or str.
pub fn value(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Value> {
    // bool before int: Python's bool is an int.
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(Value::Integer)
            .map_err(|_| PyValueError::new_err(format!("parameter '{name}': {v} does not fit a 64-bit integer")));
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? && !v.is_instance_of::<PyString>() {
        let x: f64 = v.extract()?;
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!("parameter '{name}' must be finite, got {x}")));
        }
        return Ok(Value::Number(x));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::Text(v.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "parameter '{name}' must be a float, int, bool or str, got {}",
        v.get_type().name()?
    )))
}

/// A dict of parameters.
pub fn params(d: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    let mut out = Params::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let name: String =
                k.extract().map_err(|_| PyTypeError::new_err(format!("a parameter's name must be a str, got {k}")))?;
            if !cotopp_script::params::valid_name(&name) {
                return Err(PyValueError::new_err(format!(
                    "'{name}' is not a parameter name (a letter or _, then letters, digits or _; at most 64)"
                )));
            }
            let val = value(&v, &name)?;
            out.insert(name, val);
        }
    }
    Ok(out)
}

/// A parameter value as a Python object.
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Number(x) => x.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Text(t) => PyString::new(py, t).into_any(),
    })
}

/// Parameters as a dict.
pub fn params_to_py<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in p {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}
