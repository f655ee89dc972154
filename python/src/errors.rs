//! Library errors as the package's exceptions (defined in
//! `broth/_errors.py`): `ScenarioError` with one `Problem` per problem the
//! library found, `SweepError` for a sweep refused or failed, `BrothError`
//! for anything else.

use broth::scenario::{Kind, PARAMS, ScenarioError, ScenarioErrors};
use broth::sweep::SweepError;
use pyo3::call::PyCallArgs;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The exception class `name` of `broth._errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("broth._errors")?.getattr(name)
}

/// Calls an exception class and returns the instance as the error to raise.
fn raise<'py>(py: Python<'py>, name: &str, args: impl PyCallArgs<'py>) -> PyErr {
    match class(py, name).and_then(|c| c.call1(args)) {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// The problem's kind, as `Problem.kind` names it.
fn kind(e: &ScenarioError) -> &'static str {
    match e {
        ScenarioError::Io { .. } => "io",
        ScenarioError::Syntax { .. } => "syntax",
        ScenarioError::UnknownKey { .. } => "unknown_key",
        ScenarioError::WrongType { .. } => "wrong_type",
        ScenarioError::OutOfRange { .. } => "out_of_range",
        ScenarioError::Invalid { .. } => "invalid",
    }
}

/// What is allowed where the problem is, as a list: the keys of the table
/// for an unknown key, the choices of a key with a fixed set of values.
fn allowed(e: &ScenarioError) -> Option<Vec<String>> {
    if let ScenarioError::UnknownKey { allowed, .. } = e {
        return Some(allowed.clone());
    }
    match PARAMS.iter().find(|p| p.key == e.key()).map(|p| &p.kind) {
        Some(Kind::Choice(names)) => Some(names.iter().map(|n| n.to_string()).collect()),
        _ => None,
    }
}

/// `broth.ScenarioError` for the problems of one scenario; its text is the
/// command line's report, one problem per line.
pub fn scenario_error(py: Python<'_>, errors: &ScenarioErrors) -> PyErr {
    let problems = errors
        .errors()
        .iter()
        .map(|e| {
            let (expected, got) = match e {
                ScenarioError::WrongType { expected, got, .. }
                | ScenarioError::OutOfRange { expected, got, .. } => {
                    (Some(expected.clone()), Some(got.clone()))
                }
                _ => (None, None),
            };
            let d = PyDict::new(py);
            d.set_item("kind", kind(e))?;
            d.set_item("file", e.file())?;
            d.set_item("line", e.line())?;
            d.set_item("column", e.column())?;
            d.set_item("key", e.key())?;
            d.set_item("message", e.message())?;
            d.set_item("allowed", allowed(e))?;
            d.set_item("expected", expected)?;
            d.set_item("got", got)?;
            d.set_item("text", e.to_string())?;
            Ok(d)
        })
        .collect::<PyResult<Vec<_>>>();
    match problems {
        Ok(problems) => raise(py, "_scenario_error", (errors.to_string(), problems)),
        Err(e) => e,
    }
}

/// `broth.SweepError` (or `ScenarioError`, for a run of the plan that does
/// not resolve) for a sweep that was refused or failed.
pub fn sweep_error(py: Python<'_>, e: &SweepError) -> PyErr {
    match e {
        SweepError::Scenario(errors) => scenario_error(py, errors),
        _ => raise(py, "SweepError", (e.to_string(), e.is_refused())),
    }
}

/// `broth.SweepError` for a sweep folder that cannot be read as asked.
pub fn folder_error(py: Python<'_>, message: String) -> PyErr {
    raise(py, "SweepError", (message, true))
}

/// `broth.BrothError` for any other failure of the library.
pub fn broth_error(py: Python<'_>, message: impl std::fmt::Display) -> PyErr {
    raise(py, "BrothError", (message.to_string(),))
}

/// The error of a worker thread that panicked.
pub fn panicked(what: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "{what} panicked (a bug in broth; please report it)"
    ))
}
