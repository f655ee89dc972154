//! `broth summarize`: a group-by over a sweep's runs table giving n, mean,
//! sd, 95% confidence interval, min and max of each metric per
//! configuration; and [`group`], the one grouping and ordering of rows that
//! summaries and plots share.
//!
//! polars groups the rows (its eager `group_by`, which the `parquet`
//! feature already brings) and sorts the groups by their keys: numbers
//! numerically, text and booleans in byte order, the first key slowest. The
//! statistics of each group are [`describe`]'s, computed in Rust, so a
//! summary does not depend on polars' summation order and polars' lazy
//! engine stays out of the build.

use super::stats::{Describe, describe};
use crate::output::frame::{frame, numbers};
use polars::prelude::{
    AnyValue, Column, DataFrame, DataType, GroupsIndicator, IdxSize, IntoColumn, NamedFrom,
    SortMultipleOptions,
};
use std::fmt::Write as _;

/// Metrics summarised when none are named: those of these that the runs
/// table has (a warehouse sweep has letters and words, an arena sweep items).
pub const DEFAULT_METRICS: [&str; 9] = [
    "letters_placed",
    "words_completed",
    "items_collected",
    "collisions",
    "conflicts",
    "coordination_overhead",
    "action0_fraction_time",
    "diversity",
    "mean_reward",
];

/// The rows of a table grouped by some of its columns.
#[derive(Debug, Clone)]
pub struct Groups {
    /// One row per group: its values of the `by` columns, sorted (first column slowest).
    pub keys: DataFrame,
    /// The table rows of each group, in `keys` order; each in table order.
    pub rows: Vec<Vec<IdxSize>>,
}

/// Why rows cannot be grouped or summarised.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// A column asked for is not in the table.
    #[error("no column `{name}` in {what}; columns are: {}", columns.join(", "))]
    NoColumn {
        name: String,
        /// The table, as the message names it ("the runs table").
        what: String,
        /// The columns the table has.
        columns: Vec<String>,
    },
    /// A metric column that holds text.
    #[error("metric `{0}` is text, not a number")]
    TextMetric(String),
    /// polars failed to group or sort (the cause in the message, not a `source`).
    #[error("grouping the runs table failed: {0}")]
    Group(polars::error::PolarsError),
    /// polars failed to build the summary's key columns.
    #[error("{0}")]
    Columns(polars::error::PolarsError),
    /// The groups' keys, or the summary, do not form a table.
    #[error("{0}")]
    Frame(crate::output::OutputError),
}

/// Checks that `table` has column `name`, naming the columns it has if not.
pub fn require(table: &DataFrame, name: &str, what: &str) -> Result<(), SummaryError> {
    if table.column(name).is_ok() {
        return Ok(());
    }
    Err(SummaryError::NoColumn {
        name: name.to_string(),
        what: what.to_string(),
        columns: table
            .get_column_names()
            .into_iter()
            .map(|n| n.to_string())
            .collect(),
    })
}

/// Groups the rows of `table` by the `by` columns (all rows form one
/// group when `by` is empty), groups sorted by their keys.
pub fn group(table: &DataFrame, by: &[String]) -> Result<Groups, SummaryError> {
    let polars = SummaryError::Group;
    if by.is_empty() {
        let all = (0..table.height() as IdxSize).collect();
        return Ok(Groups {
            keys: DataFrame::empty_with_height(1),
            rows: vec![all],
        });
    }
    let gb = table.group_by_stable(by).map_err(polars)?;
    let mut rows: Vec<Vec<IdxSize>> = gb
        .get_groups()
        .iter()
        .map(|g| {
            let mut r: Vec<IdxSize> = match g {
                GroupsIndicator::Idx((_, idx)) => idx.to_vec(),
                GroupsIndicator::Slice([first, len]) => (first..first + len).collect(),
            };
            r.sort_unstable();
            r
        })
        .collect();
    let mut keys = gb.keys();
    const ORDER: &str = "\u{1f}group";
    keys.push(Column::new(
        ORDER.into(),
        (0..rows.len() as u64).collect::<Vec<_>>(),
    ));
    let sorted = frame(keys)
        .map_err(SummaryError::Frame)?
        .sort(
            by,
            SortMultipleOptions::default()
                .with_maintain_order(true)
                .with_multithreaded(false),
        )
        .map_err(polars)?;
    let order: Vec<u64> = sorted
        .column(ORDER)
        .and_then(|c| c.u64().map(|c| c.into_no_null_iter().collect()))
        .map_err(polars)?;
    let mut taken: Vec<Option<Vec<IdxSize>>> = rows.drain(..).map(Some).collect();
    let rows = order
        .iter()
        .map(|&g| taken[g as usize].take().expect("each group once"))
        .collect();
    Ok(Groups {
        keys: sorted.drop(ORDER).map_err(polars)?,
        rows,
    })
}

/// A summary of a runs table: long form, one row per configuration and metric.
#[derive(Debug, Clone)]
pub struct Summary {
    pub by: Vec<String>,
    pub metrics: Vec<String>,
    /// The `by` columns (numbers as f64, booleans and text as text), then
    /// `metric`, `n`, `mean`, `sd`, `ci95_low`, `ci95_high`, `min`, `max`.
    pub table: DataFrame,
}

/// Groups `runs` by the `by` columns and describes each metric.
pub fn summarize(
    runs: &DataFrame,
    by: &[String],
    metrics: &[String],
) -> Result<Summary, SummaryError> {
    for name in by.iter().chain(metrics) {
        require(runs, name, "the runs table")?;
    }
    let values = metrics
        .iter()
        .map(|m| numbers(runs, m).map_err(|_| SummaryError::TextMetric(m.clone())))
        .collect::<Result<Vec<_>, _>>()?;
    let groups = group(runs, by)?;
    let stats: Vec<Vec<Describe>> = groups
        .rows
        .iter()
        .map(|rows| {
            values
                .iter()
                .map(|v| describe(&rows.iter().map(|&i| v[i as usize]).collect::<Vec<_>>()))
                .collect()
        })
        .collect();
    let n_rows = stats.len() * metrics.len();
    // Each group's keys, repeated once per metric.
    let repeat: Vec<IdxSize> = (0..stats.len() as IdxSize)
        .flat_map(|g| std::iter::repeat_n(g, metrics.len()))
        .collect();
    let mut columns = Vec::new();
    for name in by {
        let key = groups.keys.column(name).map_err(SummaryError::Columns)?;
        let as_type = if key.dtype().is_primitive_numeric() {
            DataType::Float64
        } else {
            DataType::String
        };
        let key = key
            .cast(&as_type)
            .and_then(|k| k.take_slice(&repeat))
            .map_err(SummaryError::Columns)?;
        columns.push(key);
    }
    let all: Vec<(&String, &Describe)> = stats.iter().flat_map(|g| metrics.iter().zip(g)).collect();
    debug_assert_eq!(all.len(), n_rows);
    columns.push(Column::new(
        "metric".into(),
        all.iter().map(|(m, _)| m.as_str()).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "n".into(),
        all.iter().map(|(_, d)| d.n as i64).collect::<Vec<_>>(),
    ));
    for (name, f) in [
        ("mean", (|d: &Describe| d.mean) as fn(&Describe) -> f64),
        ("sd", |d| d.sd),
        ("ci95_low", |d| d.ci_low),
        ("ci95_high", |d| d.ci_high),
        ("min", |d| d.min),
        ("max", |d| d.max),
    ] {
        columns.push(
            polars::prelude::Series::new(
                name.into(),
                all.iter().map(|(_, d)| f(d)).collect::<Vec<_>>(),
            )
            .into_column(),
        );
    }
    Ok(Summary {
        by: by.to_vec(),
        metrics: metrics.to_vec(),
        table: frame(columns).map_err(SummaryError::Frame)?,
    })
}

impl Summary {
    /// Long form: one row per configuration and metric.
    pub fn to_table(&self) -> DataFrame {
        self.table.clone()
    }

    /// Every cell as text, column by column.
    fn cells(&self, csv: bool) -> Vec<Vec<String>> {
        self.table
            .columns()
            .iter()
            .map(|c| (0..c.len()).map(|i| cell(c.get(i).ok(), csv)).collect())
            .collect()
    }

    /// CSV text of `to_table` (floats with 4 decimals, whole numbers without).
    pub fn to_csv(&self) -> String {
        let cols = self.cells(true);
        let mut out = String::new();
        let names: Vec<&str> = self
            .table
            .get_column_names()
            .into_iter()
            .map(|n| n.as_str())
            .collect();
        let _ = writeln!(out, "{}", names.join(","));
        for i in 0..self.table.height() {
            let row: Vec<&str> = cols.iter().map(|c| c[i].as_str()).collect();
            let _ = writeln!(out, "{}", row.join(","));
        }
        out
    }

    /// A readable aligned table, a blank line between configurations.
    pub fn to_text(&self) -> String {
        let cols = self.cells(false);
        let header: Vec<String> = self
            .table
            .get_column_names()
            .into_iter()
            .map(|n| n.to_string())
            .collect();
        let body: Vec<Vec<String>> = (0..self.table.height())
            .map(|i| cols.iter().map(|c| c[i].clone()).collect())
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

/// One cell as text: NaN empty in CSV and `-` in the text table, whole
/// floats without decimals, other floats with 4.
fn cell(v: Option<AnyValue<'_>>, csv: bool) -> String {
    match v {
        Some(AnyValue::Float64(x)) if x.is_nan() => {
            if csv {
                String::new()
            } else {
                "-".into()
            }
        }
        Some(AnyValue::Float64(x)) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x}"),
        Some(AnyValue::Float64(x)) => format!("{x:.4}"),
        Some(AnyValue::Int64(x)) => x.to_string(),
        Some(AnyValue::UInt64(x)) => x.to_string(),
        Some(AnyValue::Boolean(x)) => x.to_string(),
        Some(AnyValue::String(s)) => text(s, csv),
        Some(AnyValue::StringOwned(s)) => text(&s, csv),
        Some(other) => other.to_string(),
        None => String::new(),
    }
}

fn text(s: &str, csv: bool) -> String {
    if csv && (s.contains(',') || s.contains('"')) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs() -> DataFrame {
        frame(vec![
            Column::new("sel".into(), ["b", "a", "b", "a", "a"]),
            Column::new("robots".into(), [20i64, 10, 10, 10, 20]),
            Column::new("flag".into(), [true, false, true, false, true]),
            Column::new("m".into(), [1.0, 2.0, 3.0, 4.0, f64::NAN]),
            Column::new("k".into(), [1i64, 2, 3, 4, 5]),
        ])
        .unwrap()
    }

    #[test]
    fn groups_are_sorted_by_their_keys_first_key_slowest() {
        let g = group(&runs(), &["sel".into(), "robots".into()]).unwrap();
        assert_eq!(g.rows, [vec![1, 3], vec![4], vec![2], vec![0]]);
        let sel = crate::output::frame::values(&g.keys, "sel").unwrap();
        let want: Vec<crate::output::Value> = ["a", "a", "b", "b"].map(Into::into).into();
        assert_eq!(sel, want);
        let all = group(&runs(), &[]).unwrap();
        assert_eq!(all.rows, [vec![0, 1, 2, 3, 4]]);
    }

    #[test]
    fn summary_describes_each_metric_per_group() {
        let s = summarize(&runs(), &["sel".into()], &["m".into(), "k".into()]).unwrap();
        let csv = s.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "sel,metric,n,mean,sd,ci95_low,ci95_high,min,max");
        // Group a: m = 2, 4, NaN (skipped); k = 2, 4, 5.
        assert!(lines[1].starts_with("a,m,2,3,1.4142,"), "{}", lines[1]);
        assert!(lines[2].starts_with("a,k,3,3.6667,"), "{}", lines[2]);
        assert!(lines[3].starts_with("b,m,2,2,"), "{}", lines[3]);
        assert_eq!(lines.len(), 5);
        let text = s.to_text();
        assert_eq!(text.lines().filter(|l| l.is_empty()).count(), 1, "{text}");
    }

    #[test]
    fn numeric_keys_become_floats_and_booleans_text() {
        let s = summarize(&runs(), &["robots".into(), "flag".into()], &["k".into()]).unwrap();
        let t = s.to_table();
        assert_eq!(t.column("robots").unwrap().dtype(), &DataType::Float64);
        assert_eq!(t.column("flag").unwrap().dtype(), &DataType::String);
        assert!(s.to_csv().contains("\n10,false,k,2,3,"), "{}", s.to_csv());
    }

    #[test]
    fn unknown_columns_and_text_metrics_are_named() {
        let e = summarize(&runs(), &["nope".into()], &["m".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no column `nope`") && e.contains("sel, robots"),
            "{e}"
        );
        let e = summarize(&runs(), &[], &["sel".into()]).unwrap_err();
        assert_eq!(e.to_string(), "metric `sel` is text, not a number");
    }
}
