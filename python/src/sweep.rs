//! Sweeps from Python: `broth sweep` through the library's runner, and
//! what `broth.scan` needs to read a finished folder (`dataset`).

use crate::errors::{broth_error, folder_error, panicked, sweep_error};
use crate::scenario::PyScenario;
use broth::output::{self, OutputError, Table};
use broth::sweep::{
    Shard, SweepOptions, SweepPlan, folder_plan, folder_status, limits, prepare_folder,
    run_prepared_until,
};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

/// How often a waiting sweep looks for Ctrl-C.
const POLL: Duration = Duration::from_millis(50);
/// The most runs an error lists by name.
const SHOWN: usize = 5;

/// `shard` as a `Shard`: `"K/N"` or `(K, N)`; `None` is the whole plan.
fn shard(v: Option<&Bound<'_, PyAny>>) -> PyResult<Shard> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(Shard { k: 0, n: 1 });
    };
    let text = match v.cast::<PyTuple>() {
        Ok(t) => {
            let (k, n): (i64, i64) = t.extract()?;
            format!("{k}/{n}")
        }
        Err(_) => v.extract::<String>().map_err(|_| {
            PyValueError::new_err("shard: write \"K/N\" or (K, N) with 0 <= K < N, e.g. \"0/16\"")
        })?,
    };
    text.parse::<Shard>()
        .map_err(|e| PyValueError::new_err(format!("shard: {e}")))
}

/// Runs `broth sweep` of `scenario` into `out` (see `broth.sweep`) and
/// returns what it did: `{"planned", "total", "ran", "skipped", "damaged",
/// "notes"}`. Ctrl-C stops it once the runs in flight are finished, and
/// raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (scenario, out, jobs = None, shard = None, *, threads_per_run = 1, cycles = false, series = None, force = false))]
#[allow(clippy::too_many_arguments)]
pub fn run_sweep<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    out: PathBuf,
    jobs: Option<i64>,
    shard: Option<&Bound<'py, PyAny>>,
    threads_per_run: i64,
    cycles: bool,
    series: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let base = &scenario.inner;
    let plan = SweepPlan::new(base).map_err(|e| crate::errors::scenario_error(py, &e))?;
    let shard = self::shard(shard)?;
    let count = |n: i64| usize::try_from(n).unwrap_or(0);
    let jobs = limits::check_threads("jobs", jobs.map(count)).map_err(PyValueError::new_err)?;
    let threads_per_run = limits::check_threads("threads_per_run", Some(count(threads_per_run)))
        .map_err(PyValueError::new_err)?;
    let mut optional = BTreeMap::new();
    if cycles {
        optional.insert(Table::Cycles, serde_json::Value::Null);
    }
    if let Some(w) = series {
        let longest = limits::longest_duration(base);
        let w =
            limits::check_series("series", w, base.dt(), longest).map_err(PyValueError::new_err)?;
        optional.insert(Table::Series, serde_json::json!(w));
    }
    let opts = SweepOptions {
        out,
        jobs,
        threads_per_run,
        shard,
        force,
        optional,
    };
    let prepared = py
        .detach(|| prepare_folder(&plan, &opts))
        .map_err(|e| sweep_error(py, &e))?;
    let notes = prepared.notes.clone();
    // The sweep runs on a thread of its own while this one, the GIL
    // released, waits for it and looks for Ctrl-C every POLL.
    let stop = AtomicBool::new(false);
    let mut interrupt = None;
    let (done, finished) = mpsc::channel::<()>();
    // In a mutex so that the waiting closure, which runs without the GIL, may borrow it.
    let finished = Mutex::new(finished);
    let outcome = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let report = run_prepared_until(&plan, &opts, prepared, |_| {}, &stop);
            let _ = done.send(());
            report
        });
        // A worker that panicked drops `done`, which ends the wait too.
        let wait = || match finished.lock() {
            Ok(rx) => rx.recv_timeout(POLL),
            Err(_) => Err(RecvTimeoutError::Disconnected),
        };
        while let Err(RecvTimeoutError::Timeout) = py.detach(wait) {
            if interrupt.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::Relaxed);
                interrupt = Some(e);
            }
        }
        worker.join()
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    let report = match outcome {
        Ok(Ok(report)) => report,
        Ok(Err(e)) => return Err(sweep_error(py, &e)),
        Err(_) => return Err(panicked("a sweep's worker thread")),
    };
    let d = PyDict::new(py);
    d.set_item("planned", plan.len())?;
    d.set_item("total", report.total)?;
    d.set_item("ran", report.ran)?;
    d.set_item("skipped", report.skipped)?;
    d.set_item("damaged", report.damaged)?;
    d.set_item("notes", notes)?;
    Ok(d)
}

/// The polars dtype name of a partition column: the type the `runs` table
/// gives the parameter (lists and tables are their TOML text).
fn dtype_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Integer(_) => "Int64",
        toml::Value::Float(_) => "Float64",
        toml::Value::Boolean(_) => "Boolean",
        _ => "String",
    }
}

/// The error for a result folder whose manifest says something odd.
fn unreadable(py: Python<'_>, dir: &Path, e: &OutputError) -> PyErr {
    folder_error(py, format!("{}: {e}", dir.display()))
}

/// What `broth.scan(out, table)` reads: `{"kind": "run" | "sweep",
/// "source": file or glob, "hive_schema": {key: dtype}, "run_ids": the
/// finished runs to keep, or None for every part, "warnings": [...]}`.
///
/// A run folder (`broth run --out`) must match its manifest's digests; a
/// sweep folder must have every planned run finished, unless `partial`
/// (then the missing and damaged runs are left out, with a warning).
/// Parts that belong to no planned run are always left out.
#[pyfunction]
#[pyo3(signature = (out, table, partial = false))]
pub fn dataset<'py>(
    py: Python<'py>,
    out: PathBuf,
    table: &str,
    partial: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let Ok(table) = table.parse::<Table>() else {
        let names: Vec<&str> = Table::ALL.iter().map(|t| t.name()).collect();
        return Err(PyValueError::new_err(format!(
            "table {table:?}: one of {}",
            names.join(", ")
        )));
    };
    if !out.is_dir() {
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: no such folder",
            out.display()
        )));
    }
    py.detach(|| output::settle(&out))
        .map_err(|e| unreadable(py, &out, &e))?;
    let d = PyDict::new(py);
    let mut warnings: Vec<String> = Vec::new();
    if let Ok(m) = output::read_manifest(&out)
        && m.extra.get("kind").and_then(|k| k.as_str()) == Some("run")
    {
        let file = format!("{table}.parquet");
        if !m.files.contains(&file) {
            return Err(folder_error(
                py,
                format!(
                    "{}: this run folder has no {table} table (it holds {}); run it with {} to write one",
                    out.display(),
                    m.files.join(", "),
                    if table == Table::Series {
                        "series=SECONDS"
                    } else {
                        "cycles=True"
                    }
                ),
            ));
        }
        let wrong = py.detach(|| output::digest::check_set(&out, &m));
        if !wrong.is_empty() {
            return Err(folder_error(
                py,
                format!(
                    "{}: damaged: {}; run it again",
                    out.display(),
                    wrong.join("; ")
                ),
            ));
        }
        d.set_item("kind", "run")?;
        d.set_item("source", out.join(file).to_string_lossy())?;
        d.set_item("hive_schema", PyDict::new(py))?;
        d.set_item("run_ids", py.None())?;
        d.set_item("warnings", warnings)?;
        return Ok(d);
    }
    let st = py
        .detach(|| folder_status(&out))
        .map_err(|e| folder_error(py, format!("{}: {e}", out.display())))?;
    let m = output::read_manifest(&out).map_err(|e| unreadable(py, &out, &e))?;
    let (plan, tables) =
        folder_plan(&out, &m).map_err(|e| folder_error(py, format!("{}: {e}", out.display())))?;
    if !tables.contains(&table) {
        return Err(folder_error(
            py,
            format!(
                "{}: this sweep has no {table} dataset (its runs write {}); sweep it again with {} to add it",
                out.display(),
                tables
                    .iter()
                    .map(|t| t.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                if table == Table::Series {
                    "series=SECONDS"
                } else {
                    "cycles=True"
                }
            ),
        ));
    }
    let unfinished = st.missing.len() + st.damaged.len();
    if unfinished > 0 {
        let mut what = Vec::new();
        if !st.missing.is_empty() {
            let named: Vec<String> = st
                .missing
                .iter()
                .take(SHOWN)
                .map(|(_, id, seed)| format!("{id} (seed {seed})"))
                .collect();
            what.push(format!(
                "{} missing: {}{}",
                st.missing.len(),
                named.join(", "),
                if st.missing.len() > SHOWN {
                    ", …"
                } else {
                    ""
                }
            ));
        }
        if !st.damaged.is_empty() {
            let named: Vec<&str> = st
                .damaged
                .iter()
                .take(SHOWN)
                .map(|(_, why)| why.as_str())
                .collect();
            what.push(format!(
                "{} damaged: {}{}",
                st.damaged.len(),
                named.join("; "),
                if st.damaged.len() > SHOWN {
                    "; …"
                } else {
                    ""
                }
            ));
        }
        let text = format!(
            "{}: {} of the {} planned runs are not finished ({})",
            out.display(),
            unfinished,
            st.planned,
            what.join("; ")
        );
        if !partial {
            return Err(folder_error(
                py,
                format!(
                    "{text}; run the same sweep again to finish it, or scan with partial=True to read the {} finished runs",
                    st.finished.len()
                ),
            ));
        }
        if st.finished.is_empty() {
            return Err(folder_error(py, format!("{text}: none to read")));
        }
        warnings.push(format!(
            "{text}: reading the {} finished",
            st.finished.len()
        ));
    }
    let schema = PyDict::new(py);
    if !plan.is_empty() {
        let first = plan.run(0).map_err(|e| broth_error(py, e))?;
        let flat = broth::scenario::flat_params(&first.scenario);
        for key in &plan.keys {
            let dtype = flat
                .iter()
                .find(|(k, _)| k == key)
                .map_or("String", |(_, v)| dtype_name(v));
            schema.set_item(key, dtype)?;
        }
    }
    let run_ids = if st.unknown.is_empty() && unfinished == 0 {
        None
    } else {
        if !st.unknown.is_empty() {
            warnings.push(format!(
                "{}: {} runs part files belong to no planned run and are left out (e.g. {})",
                out.display(),
                st.unknown.len(),
                st.unknown[0].display()
            ));
        }
        // Finished runs' ids are their runs parts' names: part-<run_id>.parquet.
        let ids: Vec<String> = st
            .finished
            .iter()
            .filter_map(|p| {
                p.file_stem()?
                    .to_str()?
                    .strip_prefix("part-")
                    .map(String::from)
            })
            .collect();
        Some(ids)
    };
    let glob = out.join(table.name()).join("**").join("*.parquet");
    d.set_item("kind", "sweep")?;
    d.set_item("source", glob.to_string_lossy())?;
    d.set_item("hive_schema", schema)?;
    d.set_item("run_ids", run_ids)?;
    d.set_item("warnings", warnings)?;
    Ok(d)
}
