//! `broth.Scenario`: a validated scenario, loaded and changed only through
//! the library's loader, so that it is refused or accepted exactly as the
//! command line would.

use crate::errors::scenario_error;
use crate::values::{overrides, toml_to_py};
use broth::scenario::{self, Scenario};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;

/// The label that names a scenario in errors when it is loaded again from
/// its own text (to apply `with_values`).
const SELF_LABEL: &str = "<scenario>";

/// A complete, validated scenario: every parameter of a run.
///
/// Make one with `Scenario.default()`, `Scenario.load(path)` or
/// `Scenario.from_toml(text)`, each taking `set=` overrides like the
/// command line's `--set`; bad input raises `broth.ScenarioError`. A
/// scenario does not change: `with_values` returns a new one.
#[pyclass(module = "broth", name = "Scenario", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub inner: Scenario,
}

impl PyScenario {
    /// The scenario with `seed` as its seed (`None`: its own), checked.
    pub fn seeded(&self, py: Python<'_>, seed: Option<i64>) -> PyResult<Scenario> {
        let Some(seed) = seed else {
            return Ok(self.inner.clone());
        };
        if seed < 0 {
            return Err(PyValueError::new_err(format!(
                "seed {seed}: a seed is an integer in 0..={}",
                i64::MAX
            )));
        }
        scenario::with_value(&self.inner, "seed", &toml::Value::Integer(seed))
            .map_err(|e| scenario_error(py, &e))
    }
}

/// The text of a scenario as a scenario file (TOML).
pub fn toml_text(s: &Scenario) -> PyResult<String> {
    toml::to_string(s)
        .map_err(|e| PyValueError::new_err(format!("the scenario has no TOML form: {e}")))
}

#[pymethods]
impl PyScenario {
    /// The built-in default world (`scenarios/default.toml`), with
    /// `set={"KEY": value, ...}` overrides.
    #[staticmethod]
    #[pyo3(signature = (set = None))]
    fn default(py: Python<'_>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let o = overrides(set)?;
        scenario::builtin(&o)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// The scenario file at `path`, with `set={"KEY": value, ...}` overrides
    /// (a dotted key as `--set` takes it; values are Python values written
    /// as TOML, e.g. `{"world.robots": 30, "avoidance.selector": "random"}`).
    #[staticmethod]
    #[pyo3(signature = (path, set = None))]
    fn load(py: Python<'_>, path: PathBuf, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let o = overrides(set)?;
        scenario::load(&path, &o)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// A scenario from TOML text; `file` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, set = None, *, file = "<string>"))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        set: Option<&Bound<'_, PyAny>>,
        file: &str,
    ) -> PyResult<Self> {
        let o = overrides(set)?;
        scenario::load_str(text, file, &o)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// The scenario as a scenario file (TOML): every key, resolved.
    /// `Scenario.from_toml` of it is the same scenario.
    fn to_toml(&self) -> PyResult<String> {
        toml_text(&self.inner)
    }

    /// A copy with `values={"KEY": value, ...}` applied and validated again,
    /// as `set=` would have applied them.
    fn with_values(&self, py: Python<'_>, values: &Bound<'_, PyAny>) -> PyResult<Self> {
        let o = overrides(Some(values))?;
        scenario::load_str(&toml_text(&self.inner)?, SELF_LABEL, &o)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(py, &e))
    }

    /// Every parameter as `{dotted key: value}`, as the `runs` table's
    /// parameter columns hold them (without `seeds` and `[sweep]`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in scenario::flat_params(&self.inner) {
            d.set_item(k, toml_to_py(py, &v)?)?;
        }
        Ok(d)
    }

    /// The value of one dotted key, e.g. `scenario["world.robots"]`.
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let flat = scenario::flat_params(&self.inner);
        match flat.iter().find(|(k, _)| k == key) {
            Some((_, v)) => toml_to_py(py, v),
            None => Err(PyKeyError::new_err(format!(
                "{key}: not a parameter of this scenario (its keys: {})",
                flat.iter()
                    .map(|(k, _)| k.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The run's length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The start of the measured window, s.
    #[getter]
    fn warmup(&self) -> f64 {
        self.inner.warmup()
    }

    /// The seed of a run of this scenario.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// The seeds a sweep crosses with its axes.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        match self.inner.seeds() {
            scenario::Seeds::Count(n) => (0..*n).collect(),
            scenario::Seeds::List(v) => v.clone(),
        }
    }

    /// The number of robots.
    #[getter]
    fn robots(&self) -> u32 {
        self.inner.robots()
    }

    /// `"warehouse"`, or `"foraging"` for the arena (a `[foraging]` table).
    #[getter]
    fn environment(&self) -> &'static str {
        if self.inner.foraging().is_some() {
            "foraging"
        } else {
            "warehouse"
        }
    }

    /// The action set: the avoidance methods, canonically written.
    #[getter]
    fn actions(&self) -> Vec<String> {
        self.inner
            .avoidance()
            .actions
            .iter()
            .map(|m| m.canonical())
            .collect()
    }

    /// The `[sweep]` axes: `{dotted key: [values]}`.
    #[getter]
    fn sweep<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, values) in self.inner.sweep() {
            d.set_item(k, toml_to_py(py, &toml::Value::Array(values.clone()))?)?;
        }
        Ok(d)
    }

    /// The hash that names the configuration (every parameter but the
    /// seeds): the `scenario_hash` column.
    #[getter]
    fn hash(&self) -> String {
        scenario::scenario_hash(&self.inner)
    }

    /// The id of the run of this scenario with its seed: the `run_id` column.
    #[getter]
    fn run_id(&self) -> String {
        scenario::run_id(&self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "<broth.Scenario {:?}: {} robots{}, {} s, seed {}, actions [{}], selector {}>",
            self.inner.name(),
            self.inner.robots(),
            if self.inner.foraging().is_some() {
                " in the foraging arena"
            } else {
                ""
            },
            self.inner.duration(),
            self.inner.seed(),
            self.actions().join(", "),
            self.inner.avoidance().selector
        )
    }

    /// Pickles as its TOML text (so scenarios cross to other processes).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let from_toml = slf.get_type().getattr("from_toml")?;
        let text = toml_text(&slf.get().inner)?;
        Ok((from_toml, PyTuple::new(py, [text])?))
    }
}
