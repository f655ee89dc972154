//! Plots of a sweep (`broth plot`): a metric against a parameter or another
//! metric, one series per value of a third column, drawn with plotters to
//! SVG or PNG.
//!
//! The sweep folder is a hive-partitioned dataset: the runs part of every
//! finished run of the manifest's plan is read (every `*.parquet` file under
//! `DIR/runs/` when there is no manifest), a column missing from a file
//! taken from the `key=value` folders on its path. A folder holding a single
//! `runs.parquet` (from `broth run --out`) is read too.
//!
//! Which columns are parameters is known, not guessed: the manifest's plan
//! (swept keys and fixed settings) or run scenario names them, and without
//! a manifest the partition keys of the dataset's paths do. Two kinds of
//! chart, chosen from the x column:
//! * x is a **parameter** (or any text column): per series and x value the
//!   mean of y and its 95% confidence interval (Student t, mean ± t·s/√n),
//!   drawn as a line through the means with error bars — the paper's
//!   Figure 6 view. Text values are placed in sorted order on the x axis.
//! * x is a **metric** (or `--points` is given): each run is a point, with a
//!   least-squares trend line per series — the Figure 7 view.
//!
//! Series and x values are grouped and ordered by
//! [`crate::sweep::summary::group`], the path `broth summarize` uses.

use super::error::{RenderError, Result};
use super::font::register_font;
use super::style::series_color;
use crate::output::dataset::{part_files, partition_of, read_dataset};
use crate::output::frame::numbers;
use crate::output::{DataFrame, Value, read_parquet};
use crate::output::{FolderKind, Table};
use crate::sweep::stats::describe;
use crate::sweep::summary::{group, require};
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::{DataType, IdxCa, IdxSize, NamedFrom};
use std::collections::BTreeSet;
use std::path::Path;

/// Picture size of a plot, px.
pub const SIZE: (u32, u32) = (960, 640);

fn fmt_num(x: f64) -> String {
    if x.is_finite() && x == x.round() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A value as a label: numbers (and booleans, as 0 or 1) formatted, text as it is.
fn label(v: &Value) -> String {
    match v {
        Value::Str(s) => s.clone(),
        other => other.as_f64().map(fmt_num).unwrap_or_default(),
    }
}

/// What to plot.
#[derive(Debug, Clone)]
pub struct PlotSpec {
    pub x: String,
    pub y: String,
    pub by: Option<String>,
    pub title: Option<String>,
    /// Draw every run as a point with a trend line, even when x is a parameter.
    pub points: bool,
}

/// The runs of a sweep or run folder, ready to plot.
#[derive(Debug, Clone)]
pub struct SweepRuns {
    /// One row per run: the columns asked for.
    pub table: DataFrame,
    /// The columns of the folder that are parameters of its runs.
    pub parameters: BTreeSet<String>,
    /// What the reader noticed and left out (unfinished runs, stray parts).
    pub note: Option<String>,
}

/// The runs of a sweep folder (`DIR/runs/…`, partition columns from the
/// paths) or of a single run folder (`DIR/runs.parquet`), as one table, and
/// the names of the parameter columns.
fn read_runs(dir: &Path) -> Result<(DataFrame, BTreeSet<String>, Option<String>)> {
    let at = |e: crate::output::OutputError| RenderError::Runs {
        dir: dir.to_path_buf(),
        message: e.to_string(),
    };
    let manifest = crate::output::read_manifest(dir).ok();
    let kind = manifest.as_ref().and_then(crate::output::Manifest::kind);
    if let (Some(m), Some(FolderKind::Sweep)) = (&manifest, kind) {
        // A sweep folder: only its plan's runs whose parts read back whole.
        let (plan, _) = crate::sweep::folder_plan(dir, m)?;
        let id = plan.identity();
        let mut parameters: BTreeSet<String> = id.keys.into_iter().collect();
        parameters.extend(id.fixed.into_keys());
        parameters.insert("seed".into());
        let st = crate::sweep::folder_status(dir)?;
        let note = (st.finished.len() < st.planned || !st.unknown.is_empty()).then(|| {
            format!(
                "{}: {} of {} planned runs finished ({} missing, {} damaged, {} stray parts left out); plotting the finished ones (`broth status` lists the rest)",
                dir.display(),
                st.finished.len(),
                st.planned,
                st.missing.len(),
                st.damaged.len(),
                st.unknown.len()
            )
        });
        if !st.finished.is_empty() {
            let runs =
                crate::output::dataset::read_parts(dir, Table::Runs, st.finished).map_err(at)?;
            return Ok((runs, parameters, note));
        }
    }
    let files = part_files(dir, Table::Runs).map_err(at)?;
    let mut parameters: BTreeSet<String> = files
        .iter()
        .flat_map(|f| partition_of(dir, Table::Runs, f))
        .map(|(k, _)| k)
        .collect();
    let runs = read_dataset(dir, Table::Runs).map_err(at)?;
    if runs.height() > 0 {
        return Ok((runs, parameters, None));
    }
    let single = dir.join(Table::Runs.file_name());
    if single.is_file() {
        if let (Some(m), Some(FolderKind::Run)) = (&manifest, kind) {
            let label = crate::output::manifest_path(dir).display().to_string();
            let s = crate::scenario::load_str(&m.scenario_toml, &label, &[])
                .map_err(|e| RenderError::Plot(format!("its scenario does not load: {e}")))?;
            parameters.extend(crate::scenario::flat_params(&s).into_iter().map(|(k, _)| k));
        }
        let runs = read_parquet(&single).map_err(|e| RenderError::Runs {
            dir: single.clone(),
            message: e.to_string(),
        })?;
        return Ok((runs, parameters, None));
    }
    Err(RenderError::Runs {
        dir: dir.to_path_buf(),
        message: format!(
            "no runs found: expected *.parquet files under {} (a sweep folder) or a runs.parquet",
            dir.join(Table::Runs.name()).display()
        ),
    })
}

/// Reads `columns` of every run of a sweep folder: one row per run.
pub fn read_sweep(dir: &Path, columns: &[&str]) -> Result<SweepRuns> {
    let (table, parameters, note) = read_runs(dir)?;
    let at = |message: String| RenderError::Runs {
        dir: dir.to_path_buf(),
        message,
    };
    for &c in columns {
        require(&table, c, "its runs").map_err(|e| at(e.to_string()))?;
    }
    // Each column once, even when --x, --y or --by name the same one.
    let mut unique: Vec<&str> = Vec::new();
    for &c in columns {
        if !unique.contains(&c) {
            unique.push(c);
        }
    }
    let table = table.select(unique).map_err(|e| at(e.to_string()))?;
    Ok(SweepRuns {
        table,
        parameters,
        note,
    })
}

/// Mean and half-width of the 95% confidence interval (NaN with one value).
pub fn mean_ci(ys: &[f64]) -> (f64, f64) {
    let d = describe(ys);
    (d.mean, d.ci_high - d.mean)
}

/// One series of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    /// Mean mode: (x, mean, CI half-width, n); scatter mode: (x, y, NaN, 1).
    pub points: Vec<(f64, f64, f64, usize)>,
    /// Scatter mode: the trend line (slope, intercept).
    pub trend: Option<(f64, f64)>,
}

/// A plot ready to draw.
#[derive(Debug, Clone)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Labels of categorical x positions 0, 1, … (empty for numeric x).
    pub x_categories: Vec<String>,
    pub series: Vec<Series>,
    pub scatter: bool,
    pub runs: usize,
}

/// The rows `rows` of `table`.
fn take(table: &DataFrame, rows: &[IdxSize]) -> Result<DataFrame> {
    table
        .take(&IdxCa::new("rows".into(), rows))
        .map_err(|e| RenderError::Plot(e.to_string()))
}

/// Builds the plot of `spec` from a sweep's runs (columns x, y[, by]): the
/// columns checked and the chart's kind chosen, x placed, the runs split
/// into series, and each series reduced to points (with a trend line) or to
/// means with their intervals.
pub fn build(runs: &SweepRuns, spec: &PlotSpec) -> Result<Plot> {
    let t = &runs.table;
    let n_runs = t.height();
    let (categorical, scatter) = chart_kind(runs, spec)?;
    let (cats, xs) = x_positions(t, &spec.x, categorical)?;
    // A text y has no numbers: every run is left out.
    let ys: Vec<f64> = numbers(t, &spec.y).unwrap_or_else(|_| vec![f64::NAN; n_runs]);
    let mut series = Vec::new();
    let mut used = 0;
    for (label, rows) in members(t, spec.by.as_deref())? {
        let mine: Vec<IdxSize> = rows
            .into_iter()
            .filter(|&i| xs[i as usize].is_finite() && ys[i as usize].is_finite())
            .collect();
        used += mine.len();
        series.push(if scatter {
            points_series(label, &mine, &xs, &ys)
        } else {
            means_series(label, t, &spec.x, &mine, &xs, &ys)?
        });
    }
    if used == 0 {
        return Err(RenderError::Plot(format!(
            "no run has a numeric `{}` together with `{}`: nothing to plot",
            spec.y, spec.x
        )));
    }
    Ok(Plot {
        title: title(spec, scatter, n_runs),
        x_label: spec.x.clone(),
        y_label: spec.y.clone(),
        x_categories: cats,
        series,
        scatter,
        runs: n_runs,
    })
}

/// Checks that the columns exist and chooses the chart: (x is text, each
/// run a point). A parameter on x gives means; a metric, or `--points`,
/// gives points; text cannot be drawn as points.
fn chart_kind(runs: &SweepRuns, spec: &PlotSpec) -> Result<(bool, bool)> {
    let t = &runs.table;
    for c in [Some(&spec.x), Some(&spec.y), spec.by.as_ref()]
        .into_iter()
        .flatten()
    {
        require(t, c, "the runs table")?;
    }
    let polars = |e: polars::error::PolarsError| RenderError::Plot(e.to_string());
    let categorical = t.column(&spec.x).map_err(polars)?.dtype() == &DataType::String;
    let is_param = categorical || runs.parameters.contains(&spec.x);
    let scatter = spec.points || !is_param;
    if categorical && scatter {
        return Err(RenderError::Plot(format!(
            "--x {}: a text column cannot be drawn as points; drop --points",
            spec.x
        )));
    }
    Ok((categorical, scatter))
}

/// Where each run sits on the x axis: its number, or for a text column the
/// position of its value among the sorted categories (also returned).
fn x_positions(t: &DataFrame, x: &str, categorical: bool) -> Result<(Vec<String>, Vec<f64>)> {
    let polars = |e: crate::output::OutputError| RenderError::Plot(e.to_string());
    if !categorical {
        return Ok((Vec::new(), numbers(t, x).map_err(polars)?));
    }
    let g = group(t, &[x.to_string()])?;
    let cats: Vec<String> = crate::output::frame::values(&g.keys, x)
        .map_err(polars)?
        .iter()
        .map(label)
        .collect();
    let xs = crate::output::frame::values(t, x)
        .map_err(polars)?
        .iter()
        .map(|v| cats.iter().position(|c| *c == label(v)).unwrap_or(0) as f64)
        .collect();
    Ok((cats, xs))
}

/// The series: per value of `by` (in sorted order) its label and rows, or
/// every run in one series.
fn members(t: &DataFrame, by: Option<&str>) -> Result<Vec<(String, Vec<IdxSize>)>> {
    let Some(b) = by else {
        return Ok(vec![(
            "all runs".to_string(),
            (0..t.height() as IdxSize).collect(),
        )]);
    };
    let g = group(t, &[b.to_string()])?;
    let keys =
        crate::output::frame::values(&g.keys, b).map_err(|e| RenderError::Plot(e.to_string()))?;
    Ok(keys
        .iter()
        .map(|k| format!("{b} = {}", label(k)))
        .zip(g.rows)
        .collect())
}

/// Each run of `rows` a point, with the least-squares line through them.
fn points_series(label: String, rows: &[IdxSize], xs: &[f64], ys: &[f64]) -> Series {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|&i| (xs[i as usize], ys[i as usize]))
        .collect();
    Series {
        label,
        points: pts.iter().map(|&(x, y)| (x, y, f64::NAN, 1)).collect(),
        trend: least_squares(&pts),
    }
}

/// The least-squares line (slope, intercept) through `pts`; None with fewer
/// than two points or when every x is the same.
pub fn least_squares(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (pts.len() >= 2 && sxx > 0.0).then(|| (sxy / sxx, my - sxy / sxx * mx))
}

/// Per x value of `rows` (in sorted order) the mean of y and its interval.
fn means_series(
    label: String,
    t: &DataFrame,
    x: &str,
    rows: &[IdxSize],
    xs: &[f64],
    ys: &[f64],
) -> Result<Series> {
    let sub = take(t, rows)?;
    let g = group(&sub, &[x.to_string()])?;
    let points = g
        .rows
        .iter()
        .map(|r| {
            let at: Vec<usize> = r.iter().map(|&k| rows[k as usize] as usize).collect();
            let (m, h) = mean_ci(&at.iter().map(|&i| ys[i]).collect::<Vec<_>>());
            (xs[at[0]], m, h, at.len())
        })
        .collect();
    Ok(Series {
        label,
        points,
        trend: None,
    })
}

/// The title asked for, or one saying what is drawn.
fn title(spec: &PlotSpec, scatter: bool, n_runs: usize) -> String {
    spec.title.clone().unwrap_or_else(|| {
        let by = spec
            .by
            .as_ref()
            .map(|b| format!(" by {b}"))
            .unwrap_or_default();
        let how = if scatter {
            "each run a point, with trend lines"
        } else {
            "mean and 95% CI"
        };
        format!("{} vs {}{by} ({how}; {n_runs} runs)", spec.y, spec.x)
    })
}

fn range(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        return (lo - d, hi + d);
    }
    let pad = (hi - lo) * 0.06;
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &Plot) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| RenderError::Draw(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let all = p.series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y, h, _) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        let h = if h.is_finite() { h } else { 0.0 };
        y0 = y0.min(y - h);
        y1 = y1.max(y + h);
    }
    let (x0, x1) = if p.x_categories.is_empty() {
        range(x0, x1)
    } else {
        (-0.5, p.x_categories.len() as f64 - 0.5)
    };
    let (y0, y1) = range(y0, y1);
    let mut chart = ChartBuilder::on(&root)
        .caption(&p.title, ("sans-serif", 18))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let cats = p.x_categories.clone();
    let fmt_x = move |x: &f64| {
        if cats.is_empty() {
            fmt_num(*x)
        } else {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
                cats[i as usize].clone()
            } else {
                String::new()
            }
        }
    };
    let n_labels = if p.x_categories.is_empty() {
        10
    } else {
        p.x_categories.len() * 2 + 1
    };
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(n_labels)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&|y| fmt_num(*y))
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 12))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    let n = p.series.len();
    let span = x1 - x0;
    for (k, s) in p.series.iter().enumerate() {
        let c = series_color(k);
        let col = RGBColor(c.0, c.1, c.2);
        // Dodge overlapping error bars a little.
        let dx = if n > 1 && !p.scatter {
            (k as f64 - (n - 1) as f64 / 2.0) * span * 0.006
        } else {
            0.0
        };
        if p.scatter {
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&(x, y, _, _)| Circle::new((x, y), 3, col.mix(0.75).filled())),
                )
                .map_err(e)?;
            let xs = s.points.iter().map(|p| p.0);
            let (lo, hi) = (
                xs.clone().fold(f64::INFINITY, f64::min),
                xs.fold(f64::NEG_INFINITY, f64::max),
            );
            let line: Vec<(f64, f64)> = match s.trend {
                Some((a, b)) => vec![(lo, a * lo + b), (hi, a * hi + b)],
                None => Vec::new(),
            };
            chart
                .draw_series(LineSeries::new(line, col.stroke_width(2)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                });
        } else {
            let line: Vec<(f64, f64)> = s.points.iter().map(|&(x, m, _, _)| (x + dx, m)).collect();
            chart
                .draw_series(LineSeries::new(line.clone(), col.stroke_width(2)))
                .map_err(e)?
                .label(&s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                });
            chart
                .draw_series(
                    line.iter()
                        .map(|&(x, m)| Circle::new((x, m), 4, col.filled())),
                )
                .map_err(e)?;
            let cap = span * 0.008;
            for &(x, m, h, _) in s.points.iter().filter(|p| p.2.is_finite()) {
                let x = x + dx;
                for seg in [
                    vec![(x, m - h), (x, m + h)],
                    vec![(x - cap, m - h), (x + cap, m - h)],
                    vec![(x - cap, m + h), (x + cap, m + h)],
                ] {
                    chart
                        .draw_series(std::iter::once(PathElement::new(seg, col.stroke_width(1))))
                        .map_err(e)?;
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(190, 190, 190))
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// The plot as an SVG document.
pub fn to_svg(p: &Plot) -> Result<String> {
    register_font();
    let mut s = String::new();
    draw(SVGBackend::with_string(&mut s, SIZE).into_drawing_area(), p)?;
    Ok(s)
}

/// The plot as PNG bytes.
pub fn to_png(p: &Plot) -> Result<Vec<u8>> {
    register_font();
    let mut buf = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    draw(
        super::raster::Raster::new(&mut buf, SIZE).into_drawing_area(),
        p,
    )?;
    super::canvas::encode_png(&buf, SIZE.0, SIZE.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::frame::frame;
    use polars::prelude::Column;

    #[test]
    fn the_trend_is_the_least_squares_line() {
        let (slope, intercept) = least_squares(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((slope - 2.0).abs() < 1e-12 && (intercept - 1.0).abs() < 1e-12);
        assert_eq!(least_squares(&[(1.0, 1.0)]), None);
        assert_eq!(least_squares(&[(1.0, 1.0), (1.0, 2.0)]), None);
    }

    #[test]
    fn confidence_interval_uses_student_t() {
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12);
        assert!((h - 4.303 * (1.0f64 / 3.0).sqrt()).abs() < 1e-9);
        assert!(mean_ci(&[5.0]).1.is_nan());
    }

    fn runs(parameters: &[&str]) -> SweepRuns {
        SweepRuns {
            table: frame(vec![
                Column::new("robots".into(), [20i64, 10, 20, 10, 10]),
                Column::new("letters".into(), [5i64, 1, 7, 3, 8]),
                Column::new("sel".into(), ["b", "a", "a", "b", "a"]),
            ])
            .unwrap(),
            parameters: parameters.iter().map(|s| s.to_string()).collect(),
            note: None,
        }
    }

    fn spec(x: &str, by: Option<&str>) -> PlotSpec {
        PlotSpec {
            x: x.into(),
            y: "letters".into(),
            by: by.map(str::to_string),
            title: None,
            points: false,
        }
    }

    #[test]
    fn a_parameter_on_x_gives_means_per_value_in_order() {
        let p = build(&runs(&["robots"]), &spec("robots", Some("sel"))).unwrap();
        assert!(!p.scatter);
        let labels: Vec<&str> = p.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["sel = a", "sel = b"]);
        let a: Vec<(f64, f64, usize)> =
            p.series[0].points.iter().map(|p| (p.0, p.1, p.3)).collect();
        assert_eq!(a, [(10.0, 4.5, 2), (20.0, 7.0, 1)]);
    }

    #[test]
    fn a_column_not_named_a_parameter_is_drawn_as_points() {
        // The same column, unknown as a parameter: each run a point.
        let p = build(&runs(&[]), &spec("robots", None)).unwrap();
        assert!(p.scatter);
        assert_eq!(p.series[0].points.len(), 5);
        assert!(p.series[0].trend.is_some());
    }

    #[test]
    fn text_on_x_is_placed_in_sorted_order() {
        let p = build(&runs(&[]), &spec("sel", None)).unwrap();
        assert_eq!(p.x_categories, ["a", "b"]);
        let pts: Vec<(f64, usize)> = p.series[0].points.iter().map(|p| (p.0, p.3)).collect();
        assert_eq!(pts, [(0.0, 3), (1.0, 2)]);
        let mut points = spec("sel", None);
        points.points = true;
        assert!(
            build(&runs(&[]), &points)
                .unwrap_err()
                .to_string()
                .contains("cannot be drawn as points")
        );
        let err = build(&runs(&[]), &spec("nope", None))
            .unwrap_err()
            .to_string();
        assert!(err.contains("no column `nope`"), "{err}");
    }
}
