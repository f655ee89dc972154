//! `broth summarize`: a group-by over a sweep's runs dataset giving n, mean,
//! sd, 95% confidence interval, min and max of each metric per
//! configuration. It reads the dataset through `output::dataset` and
//! computes in Rust, which keeps polars' lazy engine (and its HTTP/TLS
//! stack) out of the build.

use super::stats::{Describe, describe};
use crate::output::{ColumnData, Table, Value};
use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Metrics summarised when none are named.
pub const DEFAULT_METRICS: [&str; 8] = [
    "letters_placed",
    "words_completed",
    "collisions",
    "conflicts",
    "coordination_overhead",
    "action0_fraction_time",
    "diversity",
    "mean_reward",
];

/// A grouping key value with a total order (numbers numerically, then text).
#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    Num(f64),
    Text(String),
}

impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key {
    fn cmp(&self, o: &Self) -> Ordering {
        match (self, o) {
            (Key::Num(a), Key::Num(b)) => a.total_cmp(b),
            (Key::Num(_), Key::Text(_)) => Ordering::Less,
            (Key::Text(_), Key::Num(_)) => Ordering::Greater,
            (Key::Text(a), Key::Text(b)) => a.cmp(b),
        }
    }
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Key::Num(x) => write!(f, "{x}"),
            Key::Text(s) => f.write_str(s),
        }
    }
}

fn key_of(v: Value) -> Key {
    match v {
        Value::F64(x) => Key::Num(x),
        Value::I64(i) => Key::Num(i as f64),
        Value::U64(u) => Key::Num(u as f64),
        Value::Bool(b) => Key::Text(b.to_string()),
        Value::Str(s) => Key::Text(s),
    }
}

fn number(c: &ColumnData, i: usize) -> Option<f64> {
    match c {
        ColumnData::F64(v) => Some(v[i]),
        ColumnData::I64(v) => Some(v[i] as f64),
        ColumnData::U64(v) => Some(v[i] as f64),
        ColumnData::Bool(v) => Some(v[i] as u8 as f64),
        ColumnData::Str(_) => None,
    }
}

/// One configuration's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupStats {
    pub keys: Vec<Key>,
    /// One per metric, in `Summary::metrics` order.
    pub stats: Vec<Describe>,
}

/// A summary of a runs table.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub by: Vec<String>,
    pub metrics: Vec<String>,
    pub groups: Vec<GroupStats>,
}

/// Groups `runs` by the `by` columns and describes each metric.
pub fn summarize(runs: &Table, by: &[String], metrics: &[String]) -> Result<Summary, String> {
    let names: Vec<String> = runs.columns.iter().map(|(n, _)| n.clone()).collect();
    let col = |name: &str| -> Result<&ColumnData, String> {
        runs.get(name).ok_or_else(|| {
            format!(
                "no column `{name}` in the runs table; columns are: {}",
                names.join(", ")
            )
        })
    };
    let by_cols = by.iter().map(|k| col(k)).collect::<Result<Vec<_>, _>>()?;
    let metric_cols = metrics
        .iter()
        .map(|k| col(k))
        .collect::<Result<Vec<_>, _>>()?;
    for (m, c) in metrics.iter().zip(&metric_cols) {
        if matches!(c, ColumnData::Str(_)) {
            return Err(format!("metric `{m}` is text, not a number"));
        }
    }
    let mut groups: BTreeMap<Vec<Key>, Vec<usize>> = BTreeMap::new();
    for i in 0..runs.n_rows() {
        let key = by_cols
            .iter()
            .map(|c| key_of(c.value(i).expect("row")))
            .collect();
        groups.entry(key).or_default().push(i);
    }
    let groups = groups
        .into_iter()
        .map(|(keys, rows)| GroupStats {
            keys,
            stats: metric_cols
                .iter()
                .map(|c| {
                    describe(
                        &rows
                            .iter()
                            .filter_map(|&i| number(c, i))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect(),
        })
        .collect();
    Ok(Summary {
        by: by.to_vec(),
        metrics: metrics.to_vec(),
        groups,
    })
}

impl Summary {
    /// Long form: one row per configuration and metric.
    pub fn to_table(&self) -> Table {
        let rows = self.groups.iter().flat_map(|g| {
            self.metrics
                .iter()
                .zip(&g.stats)
                .map(move |(m, d)| (g, m, d))
        });
        let rows: Vec<_> = rows.collect();
        let mut t = Table::new();
        for (k, name) in self.by.iter().enumerate() {
            let all_num = rows
                .iter()
                .all(|(g, _, _)| matches!(g.keys[k], Key::Num(_)));
            if all_num {
                t.push_col(
                    name.clone(),
                    ColumnData::F64(
                        rows.iter()
                            .map(|(g, _, _)| match g.keys[k] {
                                Key::Num(x) => x,
                                _ => f64::NAN,
                            })
                            .collect(),
                    ),
                );
            } else {
                t.push_col(
                    name.clone(),
                    ColumnData::Str(rows.iter().map(|(g, _, _)| g.keys[k].to_string()).collect()),
                );
            }
        }
        t.push_col(
            "metric",
            ColumnData::Str(rows.iter().map(|(_, m, _)| (*m).clone()).collect()),
        );
        t.push_col(
            "n",
            ColumnData::I64(rows.iter().map(|(_, _, d)| d.n as i64).collect()),
        );
        for (name, f) in [
            ("mean", (|d: &Describe| d.mean) as fn(&Describe) -> f64),
            ("sd", |d| d.sd),
            ("ci95_low", |d| d.ci_low),
            ("ci95_high", |d| d.ci_high),
            ("min", |d| d.min),
            ("max", |d| d.max),
        ] {
            t.push_col(
                name,
                ColumnData::F64(rows.iter().map(|(_, _, d)| f(d)).collect()),
            );
        }
        t
    }

    /// CSV text of `to_table` (floats with 6 significant decimals).
    pub fn to_csv(&self) -> String {
        let t = self.to_table();
        let mut out = String::new();
        let names: Vec<&str> = t.columns.iter().map(|(n, _)| n.as_str()).collect();
        let _ = writeln!(out, "{}", names.join(","));
        for i in 0..t.n_rows() {
            let cells: Vec<String> = t.columns.iter().map(|(_, c)| cell(c, i, true)).collect();
            let _ = writeln!(out, "{}", cells.join(","));
        }
        out
    }

    /// A readable aligned table.
    pub fn to_text(&self) -> String {
        let t = self.to_table();
        let header: Vec<String> = t.columns.iter().map(|(n, _)| n.clone()).collect();
        let body: Vec<Vec<String>> = (0..t.n_rows())
            .map(|i| t.columns.iter().map(|(_, c)| cell(c, i, false)).collect())
            .collect();
        let widths: Vec<usize> = (0..header.len())
            .map(|k| {
                body.iter()
                    .map(|r| r[k].len())
                    .chain([header[k].len()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = String::new();
        let line = |cells: &[String], out: &mut String| {
            let parts: Vec<String> = cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            let _ = writeln!(out, "{}", parts.join("  "));
        };
        line(&header, &mut out);
        let mut last_group: Option<String> = None;
        for r in &body {
            let group = r[..self.by.len()].join("\u{1f}");
            if last_group.as_ref().is_some_and(|g| *g != group) {
                out.push('\n');
            }
            last_group = Some(group);
            line(r, &mut out);
        }
        out
    }
}

fn cell(c: &ColumnData, i: usize, csv: bool) -> String {
    match c {
        ColumnData::F64(v) if v[i].is_nan() => {
            if csv {
                String::new()
            } else {
                "-".into()
            }
        }
        ColumnData::F64(v) if v[i].fract() == 0.0 && v[i].abs() < 1e15 => format!("{}", v[i]),
        ColumnData::F64(v) => format!("{:.4}", v[i]),
        ColumnData::I64(v) => v[i].to_string(),
        ColumnData::U64(v) => v[i].to_string(),
        ColumnData::Bool(v) => v[i].to_string(),
        ColumnData::Str(v) if csv && (v[i].contains(',') || v[i].contains('"')) => {
            format!("\"{}\"", v[i].replace('"', "\"\""))
        }
        ColumnData::Str(v) => v[i].clone(),
    }
}
