//! Plots of a sweep (`broth plot`): a metric against a parameter or another
//! metric, one series per value of a third column, drawn with plotters to
//! SVG or PNG.
//!
//! The sweep folder is a hive-partitioned dataset: every `*.parquet` file
//! under `DIR/runs/` (recursively) is read and its rows concatenated; a
//! column missing from a file is taken from the `key=value` folders on its
//! path. A folder holding a single `runs.parquet` (from `broth run --out`)
//! is read too.
//!
//! Two kinds of chart, chosen from the x column:
//! * x is a **parameter** (a dotted key such as `world.robots`, a top-level
//!   key such as `duration`, or any text column): per series and x value the
//!   mean of y and its 95% confidence interval (Student t, mean ± t·s/√n),
//!   drawn as a line through the means with error bars — the paper's
//!   Figure 6 view. Text values are placed in sorted order on the x axis.
//! * x is a **metric** (or `--points` is given): each run is a point, with a
//!   least-squares trend line per series — the Figure 7 view.

use super::font::register_font;
use super::style::series_color;
use crate::output::dataset::read_dataset;
use crate::output::{ColumnData, Table, read_parquet};
use crate::sweep::stats::describe;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Picture size of a plot, px.
pub const SIZE: (u32, u32) = (960, 640);

/// Top-level scenario keys that are parameters although they have no dot.
const TOP_PARAMS: &[&str] = &["name", "duration", "warmup", "seed", "dt"];

/// One cell of a sweep column.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Num(f64),
    Text(String),
}

impl Cell {
    fn num(&self) -> Option<f64> {
        match self {
            Cell::Num(x) => Some(*x),
            Cell::Text(_) => None,
        }
    }
    /// The value as a label.
    pub fn label(&self) -> String {
        match self {
            Cell::Num(x) => fmt_num(*x),
            Cell::Text(s) => s.clone(),
        }
    }
}

fn fmt_num(x: f64) -> String {
    if x.is_finite() && x == x.round() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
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

/// The runs of a sweep folder (`DIR/runs/…`, partition columns from the
/// paths) or of a single run folder (`DIR/runs.parquet`), as one table.
fn read_runs(dir: &Path) -> Result<Table, String> {
    // A sweep folder: only its plan's runs whose parts read back whole.
    let is_sweep = crate::output::read_manifest(dir)
        .is_ok_and(|m| m.extra.get("kind").and_then(|k| k.as_str()) == Some("sweep"));
    if is_sweep {
        let st = crate::sweep::folder_status(dir)?;
        if st.finished.len() < st.planned || !st.unknown.is_empty() {
            eprintln!(
                "plot: {}: {} of {} planned runs finished ({} missing, {} damaged, {} stray parts left out); plotting the finished ones (`broth status` lists the rest)",
                dir.display(),
                st.finished.len(),
                st.planned,
                st.missing.len(),
                st.damaged.len(),
                st.unknown.len()
            );
        }
        if !st.finished.is_empty() {
            return crate::output::dataset::read_parts(dir, "runs", st.finished)
                .map_err(|e| format!("{}: {e}", dir.display()));
        }
    }
    let runs = read_dataset(dir, "runs").map_err(|e| format!("{}: {e}", dir.display()))?;
    if runs.n_rows() > 0 {
        return Ok(runs);
    }
    let single = dir.join("runs.parquet");
    if single.is_file() {
        return read_parquet(&single).map_err(|e| format!("{}: {e}", single.display()));
    }
    Err(format!(
        "{}: no runs found: expected *.parquet files under {} (a sweep folder) or a runs.parquet",
        dir.display(),
        dir.join("runs").display()
    ))
}

fn column_cells(col: &ColumnData) -> Vec<Cell> {
    match col {
        ColumnData::F64(v) => v.iter().map(|&x| Cell::Num(x)).collect(),
        ColumnData::I64(v) => v.iter().map(|&x| Cell::Num(x as f64)).collect(),
        ColumnData::U64(v) => v.iter().map(|&x| Cell::Num(x as f64)).collect(),
        ColumnData::Bool(v) => v.iter().map(|&x| Cell::Num(x as u8 as f64)).collect(),
        ColumnData::Str(v) => v.iter().map(|s| Cell::Text(s.clone())).collect(),
    }
}

/// Reads `columns` of every run of a sweep folder: one row per run.
pub fn read_sweep(dir: &Path, columns: &[&str]) -> Result<Vec<Vec<Cell>>, String> {
    let table = read_runs(dir)?;
    let mut cols = Vec::new();
    for &c in columns {
        match table.get(c) {
            Some(col) => cols.push(column_cells(col)),
            None => {
                let available: Vec<&str> = table.names().collect();
                return Err(format!(
                    "{}: no column `{c}`; its columns: {}",
                    dir.display(),
                    available.join(", ")
                ));
            }
        }
    }
    Ok((0..table.n_rows())
        .map(|i| cols.iter().map(|c| c[i].clone()).collect())
        .collect())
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

fn sort_cells(v: &mut [Cell]) {
    v.sort_by(|a, b| match (a, b) {
        (Cell::Num(x), Cell::Num(y)) => x.total_cmp(y),
        (Cell::Num(_), Cell::Text(_)) => std::cmp::Ordering::Less,
        (Cell::Text(_), Cell::Num(_)) => std::cmp::Ordering::Greater,
        (Cell::Text(x), Cell::Text(y)) => x.cmp(y),
    });
}

fn distinct(mut v: Vec<Cell>) -> Vec<Cell> {
    sort_cells(&mut v);
    v.dedup();
    v
}

/// Builds the plot of `spec` from a sweep's rows (columns x, y[, by]).
pub fn build(rows: &[Vec<Cell>], spec: &PlotSpec) -> Result<Plot, String> {
    let xs: Vec<Cell> = rows.iter().map(|r| r[0].clone()).collect();
    let categorical = xs.iter().any(|c| matches!(c, Cell::Text(_)));
    let is_param = spec.x.contains('.') || TOP_PARAMS.contains(&spec.x.as_str()) || categorical;
    let scatter = spec.points || !is_param;
    if categorical && scatter {
        return Err(format!(
            "--x {}: a text column cannot be drawn as points; drop --points",
            spec.x
        ));
    }
    let cats = if categorical {
        distinct(xs.clone())
    } else {
        Vec::new()
    };
    let x_of = |c: &Cell| match c {
        Cell::Num(x) => *x,
        Cell::Text(_) => cats.iter().position(|k| k == c).unwrap_or(0) as f64,
    };
    let by_vals: Vec<Cell> = match &spec.by {
        Some(_) => distinct(rows.iter().map(|r| r[2].clone()).collect()),
        None => vec![Cell::Text("all runs".into())],
    };
    let mut series = Vec::new();
    let mut used = 0;
    for bv in &by_vals {
        let mine: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| spec.by.is_none() || &r[2] == bv)
            .filter_map(|r| Some((x_of(&r[0]), r[1].num()?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        used += mine.len();
        let label = match &spec.by {
            Some(b) => format!("{b} = {}", bv.label()),
            None => bv.label(),
        };
        if scatter {
            let n = mine.len() as f64;
            let (mx, my) = (
                mine.iter().map(|p| p.0).sum::<f64>() / n,
                mine.iter().map(|p| p.1).sum::<f64>() / n,
            );
            let sxx: f64 = mine.iter().map(|p| (p.0 - mx).powi(2)).sum();
            let sxy: f64 = mine.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let trend = (mine.len() >= 2 && sxx > 0.0).then(|| (sxy / sxx, my - sxy / sxx * mx));
            let points = mine.iter().map(|&(x, y)| (x, y, f64::NAN, 1)).collect();
            series.push(Series {
                label,
                points,
                trend,
            });
        } else {
            let mut groups: BTreeMap<i64, (f64, Vec<f64>)> = BTreeMap::new();
            for (x, y) in mine {
                groups
                    .entry((x * 1e9).round() as i64)
                    .or_insert((x, Vec::new()))
                    .1
                    .push(y);
            }
            let points = groups
                .values()
                .map(|(x, ys)| {
                    let (m, h) = mean_ci(ys);
                    (*x, m, h, ys.len())
                })
                .collect();
            series.push(Series {
                label,
                points,
                trend: None,
            });
        }
    }
    if used == 0 {
        return Err(format!(
            "no run has a numeric `{}` together with `{}`: nothing to plot",
            spec.y, spec.x
        ));
    }
    let title = spec.title.clone().unwrap_or_else(|| {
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
        format!("{} vs {}{by} ({how}; {} runs)", spec.y, spec.x, rows.len())
    });
    Ok(Plot {
        title,
        x_label: spec.x.clone(),
        y_label: spec.y.clone(),
        x_categories: cats.iter().map(Cell::label).collect(),
        series,
        scatter,
        runs: rows.len(),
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

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &Plot) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing the plot failed: {e}");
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
pub fn to_svg(p: &Plot) -> Result<String, String> {
    register_font();
    let mut s = String::new();
    draw(SVGBackend::with_string(&mut s, SIZE).into_drawing_area(), p)?;
    Ok(s)
}

/// The plot as PNG bytes.
pub fn to_png(p: &Plot) -> Result<Vec<u8>, String> {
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

    #[test]
    fn confidence_interval_uses_student_t() {
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12);
        assert!((h - 4.303 * (1.0f64 / 3.0).sqrt()).abs() < 1e-9);
        assert!(mean_ci(&[5.0]).1.is_nan());
    }
}
