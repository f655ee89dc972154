//! Builds the `runs`, `robots`, `cycles` and `series` tables of one finished run, as polars data frames.

use crate::metrics::Yield;
use polars::prelude::{Column, DataFrame};

use super::frame::{frame, from_rows};
use crate::env::RunOutput;
use crate::output::{OutputError, Table, Value};
use crate::scenario::{Scenario, flat_params, run_id, scenario_hash};
use crate::sim::Cycle;

/// broth's version, as written into every table and manifest.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The tables of one run.
#[derive(Debug, Clone)]
pub struct RunTables {
    /// One row: every resolved parameter, seed, version, hash, metrics.
    pub runs: DataFrame,
    /// One row per robot.
    pub robots: DataFrame,
    /// One row per closed cycle (when the cycle log was kept).
    pub cycles: Option<DataFrame>,
    /// One row per time bin (when a series was kept).
    pub series: Option<DataFrame>,
}

impl RunTables {
    /// The table `t`, if this run has it.
    pub fn get(&self, t: Table) -> Option<&DataFrame> {
        match t {
            Table::Runs => Some(&self.runs),
            Table::Robots => Some(&self.robots),
            Table::Cycles => self.cycles.as_ref(),
            Table::Series => self.series.as_ref(),
        }
    }

    /// The tables this run has, in [`Table::WRITE_ORDER`] (`runs` last).
    pub fn named(&self) -> Vec<(Table, &DataFrame)> {
        Table::WRITE_ORDER
            .into_iter()
            .filter_map(|t| self.get(t).map(|df| (t, df)))
            .collect()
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
        ("seed".to_string(), Value::U64(s.seed())),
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
    row.extend(sim.metrics().run_metrics(wall_seconds));
    row
}

/// All tables of a finished run.
pub fn run_tables(sim: &impl RunOutput, wall_seconds: f64) -> Result<RunTables, OutputError> {
    let mut row = run_row(sim, wall_seconds);
    row.retain(|(k, _)| !WALL_CLOCK_METRICS.contains(&k.as_str()));
    let runs = from_rows(&[row])?;
    let ids = id_columns(sim.scenario());
    let robot_rows: Vec<Vec<(String, Value)>> = sim
        .metrics()
        .robot_metrics(sim.learners(), sim.groups())
        .into_iter()
        .map(|m| ids.iter().cloned().chain(m).collect())
        .collect();
    let robots = from_rows(&robot_rows)?;
    let cycles = sim
        .cycle_log()
        .map(|log| cycle_table(sim.scenario(), log))
        .transpose()?;
    let series = sim
        .metrics()
        .series_interval
        .is_some()
        .then(|| series_table(sim))
        .transpose()?;
    Ok(RunTables {
        runs,
        robots,
        cycles,
        series,
    })
}

/// A column named `name` of `values`.
fn col<V, T: ?Sized>(name: &str, values: V) -> Column
where
    polars::prelude::Series: polars::prelude::NamedFrom<V, T>,
{
    Column::new(name.into(), values)
}

/// The cycle log as a table.
pub fn cycle_table(s: &Scenario, log: &[Cycle]) -> Result<DataFrame, OutputError> {
    frame(vec![
        col("run_id", vec![run_id(s); log.len()]),
        col("seed", vec![s.seed(); log.len()]),
        col(
            "robot",
            log.iter().map(|c| c.robot.0 as i64).collect::<Vec<_>>(),
        ),
        col("start", log.iter().map(|c| c.start).collect::<Vec<_>>()),
        col(
            "action",
            log.iter().map(|c| c.action as i64).collect::<Vec<_>>(),
        ),
        col("a", log.iter().map(|c| c.a).collect::<Vec<_>>()),
        col("p", log.iter().map(|c| c.p).collect::<Vec<_>>()),
        col("n_a", log.iter().map(|c| c.n_a as i64).collect::<Vec<_>>()),
        col("ei", log.iter().map(|c| c.ei).collect::<Vec<_>>()),
        col("aei", log.iter().map(|c| c.aei).collect::<Vec<_>>()),
        col("reward", log.iter().map(|c| c.reward).collect::<Vec<_>>()),
        col(
            "preempted",
            log.iter().map(|c| c.preempted).collect::<Vec<_>>(),
        ),
    ])
}

/// The time series as a table: one row per bin of the whole run.
pub fn series_table(sim: &impl RunOutput) -> Result<DataFrame, OutputError> {
    let s = sim.scenario();
    let bins = sim.metrics().series_bins();
    let n = bins.len();
    let count = |name: &str, f: fn(&crate::metrics::SeriesBin) -> u64| {
        col(
            name,
            bins.iter().map(|b| f(&b.2) as i64).collect::<Vec<_>>(),
        )
    };
    // The arena counts its deliveries in the bin's letter count.
    let delivered = match sim.metrics().yield_ {
        Yield::Items { .. } => "items_collected",
        Yield::Letters => "letters_placed",
    };
    frame(vec![
        col("run_id", vec![run_id(s); n]),
        col("scenario_hash", vec![scenario_hash(s); n]),
        col("seed", vec![s.seed(); n]),
        col("t_start", bins.iter().map(|b| b.0).collect::<Vec<_>>()),
        col("t_end", bins.iter().map(|b| b.1).collect::<Vec<_>>()),
        count(delivered, |b| b.letters_placed),
        count("words_completed", |b| b.words_completed),
        count("collisions", |b| b.collisions),
        count("conflicts", |b| b.conflicts),
    ])
}
