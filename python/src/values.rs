//! Values across the boundary: Python values as the TOML of `--set`
//! overrides, and TOML values and table cells as Python objects.

use broth::output::Value;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `set={...}` as the `KEY=VALUE` overrides the command line's `--set`
/// gives the library: each value written as TOML, so a Python `str` is a
/// TOML string, an `int` an integer, a `list` an array and a `dict` an
/// inline table. `None` is no overrides.
pub fn overrides(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set.filter(|s| !s.is_none()) else {
        return Ok(Vec::new());
    };
    if set.is_instance_of::<PyString>() || !set.hasattr("items")? {
        return Err(PyTypeError::new_err(format!(
            "set must be a mapping of dotted keys to values, e.g. {{\"world.robots\": 30}}, not {}",
            type_name(set)
        )));
    }
    let mut out = Vec::new();
    for item in set.call_method0("items")?.try_iter()? {
        let (key, value): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item?.extract()?;
        let Ok(key) = key.extract::<String>() else {
            return Err(PyTypeError::new_err(format!(
                "set: keys are dotted scenario keys (str), e.g. \"world.robots\", not {}",
                type_name(&key)
            )));
        };
        let value = to_toml(&key, &value)?;
        out.push(format!("{key}={value}"));
    }
    Ok(out)
}

/// A Python value as TOML: bool, int, float and str (and objects that
/// convert like them, such as numpy scalars), and lists, tuples and
/// mappings of them. `key` names the value in errors.
pub fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() || (v.hasattr("__index__")? && !v.is_instance_of::<PyFloat>()) {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyValueError::new_err(format!(
                "set[{key:?}]: {v} does not fit a TOML integer (-2**63 .. 2**63-1)"
            ))
        });
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|x| to_toml(key, &x?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    if v.is_instance_of::<PyDict>() || (v.hasattr("items")? && v.hasattr("keys")?) {
        let mut table = toml::Table::new();
        for item in v.call_method0("items")?.try_iter()? {
            let (k, x): (String, Bound<'_, PyAny>) = item?.extract().map_err(|_| {
                PyTypeError::new_err(format!("set[{key:?}]: the keys of a table are str"))
            })?;
            table.insert(k, to_toml(key, &x)?);
        }
        return Ok(toml::Value::Table(table));
    }
    Err(PyTypeError::new_err(format!(
        "set[{key:?}]: a value of type {} has no TOML form; use bool, int, float, str, or a list or dict of them",
        type_name(v)
    )))
}

/// A TOML value as Python: tables become dicts, arrays lists; a date-time
/// (no scenario key takes one) its text.
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A table cell as Python.
pub fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::F64(x) => x.into_pyobject(py)?.into_any(),
        Value::I64(i) => i.into_pyobject(py)?.into_any(),
        Value::U64(u) => u.into_pyobject(py)?.into_any(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Str(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// The name of a value's type, for errors.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}
