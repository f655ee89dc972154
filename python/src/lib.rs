//! broth's Python bindings: the extension module `broth._broth`, which the
//! package `broth` (`python/broth/`) wraps.
//!
//! The crate converts between Python and the broth library and releases
//! the GIL while broth simulates; loading and validating scenarios, the
//! runs, the tables, sweeps and pictures are all the library's. Modules:
//! `values` (Python values as TOML overrides, table cells as Python),
//! `cpu` (the binary's CPU check, at import), `errors` (library errors as
//! the package's exceptions), `arrow` (tables handed to polars through the
//! Arrow C stream interface), `scenario` (`Scenario`), `stepping`
//! (advancing a run in slices, with Ctrl-C checked between them), `run`
//! (`run` and the result tables), `simulation` (`Simulation`), `sweep`
//! (`sweep` and what `scan` reads) and `decisions` (`DecisionRun`, a run
//! answered at its decision points, under the PettingZoo environment
//! `broth.env`).

use pyo3::prelude::*;

mod arrow;
mod cpu;
mod decisions;
mod errors;
mod run;
mod scenario;
mod simulation;
mod stepping;
mod sweep;
mod values;

/// The compiled core of the `broth` package; use it through `broth`.
#[pymodule]
fn _broth(m: &Bound<'_, PyModule>) -> PyResult<()> {
    cpu::check()?;
    m.add("__version__", broth::output::VERSION)?;
    m.add(
        "TABLES",
        (broth::output::Table::ALL.iter())
            .map(|t| t.name())
            .collect::<Vec<_>>(),
    )?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<arrow::ArrowTable>()?;
    m.add_class::<decisions::DecisionRun>()?;
    m.add("OBSERVATION_FIELDS", decisions::observation_fields())?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::dataset, m)?)?;
    Ok(())
}
