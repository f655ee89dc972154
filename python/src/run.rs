//! `broth.run`: one run to its end, and its tables as a `broth.RunResult`
//! of polars DataFrames (the tables `broth run --out` writes).

use crate::arrow::to_polars;
use crate::errors::broth_error;
use crate::scenario::PyScenario;
use crate::stepping::{Goal, advance};
use broth::env::Environment;
use broth::output::{RunTables, run_tables};
use broth::scenario::Scenario;
use broth::sweep::limits;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// The options of a run that are not scenario keys.
pub struct RunOptions {
    /// Keep the cycle log (the `cycles` table).
    pub cycles: bool,
    /// The `series` table's bin width, s.
    pub series: Option<f64>,
    /// Threads of the step; `None`: all cores.
    pub threads: Option<i64>,
}

/// A run of `scenario` with `seed` (`None`: the scenario's), built and
/// set up as `broth run` sets it up.
pub fn start(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: Option<i64>,
    o: &RunOptions,
) -> PyResult<(Scenario, Environment)> {
    let s = scenario.seeded(py, seed)?;
    let series = o
        .series
        .map(|w| limits::check_series("series", w, s.dt(), s.duration()))
        .transpose()
        .map_err(PyValueError::new_err)?;
    let asked = o.threads.map(|n| usize::try_from(n).unwrap_or(0));
    let threads = limits::check_threads("threads", asked).map_err(PyValueError::new_err)?;
    let mut env = Environment::unattended(&s).map_err(|e| broth_error(py, e))?;
    env.set_threads(threads).map_err(|e| broth_error(py, e))?;
    env.keep_cycles(o.cycles);
    if let Some(w) = series {
        env.keep_series(w);
    }
    Ok((s, env))
}

/// The run's tables as a `broth.RunResult`; `wall_seconds` is the wall
/// time the run took (it is not in any table).
pub fn result<'py>(
    py: Python<'py>,
    env: &Environment,
    wall_seconds: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let tables = py
        .detach(|| run_tables(env, wall_seconds))
        .map_err(|e| broth_error(py, e))?;
    let RunTables {
        runs,
        robots,
        cycles,
        series,
    } = tables;
    let kw = PyDict::new(py);
    kw.set_item("runs", to_polars(py, runs)?)?;
    kw.set_item("robots", to_polars(py, robots)?)?;
    kw.set_item("cycles", cycles.map(|t| to_polars(py, t)).transpose()?)?;
    kw.set_item("series", series.map(|t| to_polars(py, t)).transpose()?)?;
    kw.set_item("wall_seconds", wall_seconds)?;
    py.import("broth._result")?
        .getattr("RunResult")?
        .call((), Some(&kw))
}

/// Runs `scenario` to its end and returns its tables.
///
/// seed: the run's seed (default: the scenario's `seed`). cycles: also
/// the `cycles` table. series: also the `series` table, in bins of this
/// many seconds. threads: threads of each step (`None`: all cores); the
/// results are the same for any number. The GIL is released while it
/// simulates; Ctrl-C raises `KeyboardInterrupt` within a fraction of a
/// second.
#[pyfunction]
#[pyo3(
    signature = (scenario, seed = None, cycles = false, series = None, threads = Some(1)),
    text_signature = "(scenario, seed=None, cycles=False, series=None, threads=1)"
)]
pub fn run<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    seed: Option<i64>,
    cycles: bool,
    series: Option<f64>,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyAny>> {
    let o = RunOptions {
        cycles,
        series,
        threads,
    };
    let (_, mut env) = start(py, &scenario, seed, &o)?;
    let clock = Instant::now();
    advance(py, &mut env, Goal::Time(f64::INFINITY))?;
    let wall = clock.elapsed().as_secs_f64();
    result(py, &env, wall)
}
