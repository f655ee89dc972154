//! Builds the `runs`, `robots`, `cycles` and `series` tables of one finished run.

use crate::env::RunOutput;
use crate::metrics::Metric;
use crate::output::{ColumnData, OutputError, Table, Value};
use crate::scenario::{Scenario, flat_params, run_id, scenario_hash};
use crate::sim::Cycle;

/// broth's version, as written into every table and manifest.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The tables of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTables {
    /// One row: every resolved parameter, seed, version, hash, metrics.
    pub runs: Table,
    /// One row per robot.
    pub robots: Table,
    /// One row per closed cycle (when the cycle log was kept).
    pub cycles: Option<Table>,
    /// One row per time bin (when a series was kept).
    pub series: Option<Table>,
}

impl RunTables {
    /// The table called `name` (one of [`crate::output::TABLES`]), if this run has it.
    pub fn get(&self, name: &str) -> Option<&Table> {
        match name {
            "runs" => Some(&self.runs),
            "robots" => Some(&self.robots),
            "cycles" => self.cycles.as_ref(),
            "series" => self.series.as_ref(),
            _ => None,
        }
    }

    /// The tables this run has, with their names, in [`crate::output::TABLES`] order (`runs` last).
    pub fn named(&self) -> Vec<(&'static str, &Table)> {
        crate::output::TABLES
            .iter()
            .filter_map(|&name| self.get(name).map(|t| (name, t)))
            .collect()
    }
}

fn metric(m: Metric) -> Value {
    match m {
        Metric::Int(i) => Value::I64(i),
        Metric::Real(x) => Value::F64(x),
        Metric::Text(t) => Value::Str(t),
    }
}

/// A scenario value as a table value: lists become their TOML text.
fn param(v: &toml::Value) -> Value {
    match v {
        toml::Value::Integer(i) => Value::I64(*i),
        toml::Value::Float(x) => Value::F64(*x),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::String(s) => Value::Str(s.clone()),
        other => Value::Str(other.to_string()),
    }
}

/// The identifying columns every table starts with.
fn id_columns(s: &Scenario) -> Vec<(String, Value)> {
    vec![
        ("run_id".to_string(), Value::Str(run_id(s))),
        ("scenario_hash".to_string(), Value::Str(scenario_hash(s))),
        ("seed".to_string(), Value::U64(s.seed)),
    ]
}

/// Metrics that measure the machine, not the run: in `--json` and the
/// summary, never in the tables, so that tables are bit-identical across runs.
pub const WALL_CLOCK_METRICS: [&str; 2] = ["sim_seconds_per_wall_second", "wall_seconds"];

/// The `runs` row as (column, value) pairs: ids, version, parameters,
/// metrics (with the wall-clock ones).
pub fn run_row(sim: &impl RunOutput, wall_seconds: f64) -> Vec<(String, Value)> {
    let s = sim.scenario();
    let mut row = id_columns(s);
    row.push(("broth_version".to_string(), Value::Str(VERSION.to_string())));
    row.extend(
        flat_params(s)
            .iter()
            .filter(|(k, _)| k != "seed")
            .map(|(k, v)| (k.clone(), param(v))),
    );
    row.extend(
        sim.metrics()
            .run_metrics(wall_seconds)
            .into_iter()
            .map(|(k, m)| (k, metric(m))),
    );
    row
}

/// All tables of a finished run.
pub fn run_tables(sim: &impl RunOutput, wall_seconds: f64) -> Result<RunTables, OutputError> {
    let mut row = run_row(sim, wall_seconds);
    row.retain(|(k, _)| !WALL_CLOCK_METRICS.contains(&k.as_str()));
    let runs = Table::from_rows(&[row])?;
    let ids = id_columns(sim.scenario());
    let robot_rows: Vec<Vec<(String, Value)>> = sim
        .metrics()
        .robot_metrics(sim.learners(), sim.groups())
        .into_iter()
        .map(|m| {
            ids.iter()
                .cloned()
                .chain(m.into_iter().map(|(k, v)| (k, metric(v))))
                .collect()
        })
        .collect();
    let robots = Table::from_rows(&robot_rows)?;
    let cycles = sim.cycle_log().map(|log| cycle_table(sim.scenario(), log));
    let series = sim
        .metrics()
        .series_interval
        .is_some()
        .then(|| series_table(sim));
    Ok(RunTables {
        runs,
        robots,
        cycles,
        series,
    })
}

/// The cycle log as a table.
pub fn cycle_table(s: &Scenario, log: &[Cycle]) -> Table {
    let mut t = Table::new();
    t.push_col("run_id", ColumnData::Str(vec![run_id(s); log.len()]));
    t.push_col("seed", ColumnData::U64(vec![s.seed; log.len()]));
    t.push_col(
        "robot",
        ColumnData::I64(log.iter().map(|c| c.robot.0 as i64).collect()),
    );
    t.push_col(
        "start",
        ColumnData::F64(log.iter().map(|c| c.start).collect()),
    );
    t.push_col(
        "action",
        ColumnData::I64(log.iter().map(|c| c.action as i64).collect()),
    );
    t.push_col("a", ColumnData::F64(log.iter().map(|c| c.a).collect()));
    t.push_col("p", ColumnData::F64(log.iter().map(|c| c.p).collect()));
    t.push_col(
        "n_a",
        ColumnData::I64(log.iter().map(|c| c.n_a as i64).collect()),
    );
    t.push_col("ei", ColumnData::F64(log.iter().map(|c| c.ei).collect()));
    t.push_col("aei", ColumnData::F64(log.iter().map(|c| c.aei).collect()));
    t.push_col(
        "reward",
        ColumnData::F64(log.iter().map(|c| c.reward).collect()),
    );
    t.push_col(
        "preempted",
        ColumnData::Bool(log.iter().map(|c| c.preempted).collect()),
    );
    t
}

/// The time series as a table: one row per bin of the whole run.
pub fn series_table(sim: &impl RunOutput) -> Table {
    let s = sim.scenario();
    let bins = sim.metrics().series_bins();
    let n = bins.len();
    let mut t = Table::new();
    t.push_col("run_id", ColumnData::Str(vec![run_id(s); n]));
    t.push_col("scenario_hash", ColumnData::Str(vec![scenario_hash(s); n]));
    t.push_col("seed", ColumnData::U64(vec![s.seed; n]));
    t.push_col(
        "t_start",
        ColumnData::F64(bins.iter().map(|b| b.0).collect()),
    );
    t.push_col("t_end", ColumnData::F64(bins.iter().map(|b| b.1).collect()));
    let count = |f: fn(&crate::metrics::SeriesBin) -> u64| {
        ColumnData::I64(bins.iter().map(|b| f(&b.2) as i64).collect())
    };
    // The arena counts its deliveries in the bin's letter count.
    let delivered = match sim.metrics().items_collected {
        Some(_) => "items_collected",
        None => "letters_placed",
    };
    t.push_col(delivered, count(|b| b.letters_placed));
    t.push_col("words_completed", count(|b| b.words_completed));
    t.push_col("collisions", count(|b| b.collisions));
    t.push_col("conflicts", count(|b| b.conflicts));
    t
}
