//! `broth sweep` and `broth summarize`.

use super::Failure;
use super::run::load_scenario;
use anyhow::{Context, anyhow};
use broth::output::{self, Table, write_parquet};
use broth::sweep::summary::{DEFAULT_METRICS, summarize};
use broth::sweep::{
    FolderStatus, Progress, Shard, SweepError, SweepOptions, SweepPlan, folder_status,
    prepare_folder, run_prepared,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Arguments of `broth sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scenario file with a `[sweep]` section and `seeds`.
    pub scenario: PathBuf,
    /// Output folder (a hive-partitioned dataset plus manifest.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Threads each run's step uses (default 1: the runs themselves are
    /// parallel); results are the same for any number.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub threads_per_run: usize,
    /// Run only slice K of N (K from 0), e.g. `--shard $SLURM_ARRAY_TASK_ID/16`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Override a key: KEY=VALUE, VALUE read as TOML (a bare word is a string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start over: delete the datasets already in --out.
    #[arg(long)]
    pub force: bool,
    /// Skip runs already finished (the default; kept for scripts that say it).
    #[arg(long, default_value_t = true)]
    pub resume: bool,
    /// Also write the cycles dataset.
    #[arg(long)]
    pub cycles: bool,
    /// Also write the series dataset: counts in bins of SECONDS over each run.
    #[arg(long, value_name = "SECONDS")]
    pub series: Option<f64>,
}

/// Arguments of `broth status`.
#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    /// A sweep output folder.
    pub dir: PathBuf,
    /// Also say which shards of N (`--shard K/N`) the missing and damaged runs belong to.
    #[arg(long)]
    pub shards: Option<usize>,
}

/// `broth status` of a run folder: every file its manifest names is there
/// and matches its digest (exit 0), or what is not (exit 1).
fn run_status(dir: &Path, m: &output::Manifest) -> Result<(), Failure> {
    let wrong = output::digest::check_set(dir, m);
    let run = m
        .extra
        .get("run_id")
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let seed = m.seeds.first().copied().unwrap_or_default();
    let n = m.files.len().saturating_sub(1);
    if wrong.is_empty() {
        println!("complete: run {run} (seed {seed}), {n} files match their digests");
        return Ok(());
    }
    for w in &wrong {
        eprintln!("status: damaged: {w}");
    }
    Err(Failure {
        code: 1,
        error: anyhow!(
            "{}: damaged: {} of the {n} files of run {run} (seed {seed}) are not as written; run it again with --force",
            dir.display(),
            wrong.len()
        ),
    })
}

/// `broth status`: exit 0 when every planned run is finished (a run
/// folder: its files match their digests), 1 when not.
pub fn status_cmd(args: &StatusArgs) -> Result<(), Failure> {
    output::settle(&args.dir).map_err(Failure::input)?;
    if let Ok(m) = output::read_manifest(&args.dir)
        && m.kind() == Some(output::FolderKind::Run)
    {
        return run_status(&args.dir, &m);
    }
    let st = folder_status(&args.dir)
        .map_err(|e| Failure::input(anyhow!("{}: {e}", args.dir.display())))?;
    report_status(&args.dir, &st, "status");
    if let Some(n) = args.shards.filter(|&n| n > 0) {
        let shards: std::collections::BTreeSet<usize> = st
            .missing
            .iter()
            .map(|(i, _, _)| i % n)
            .chain(st.damaged.iter().map(|(i, _)| i % n))
            .collect();
        let list: Vec<String> = shards.iter().map(|k| k.to_string()).collect();
        println!(
            "shards of {n} to run again: {}",
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(",")
            }
        );
    }
    if st.missing.is_empty() && st.damaged.is_empty() {
        println!("complete: {} of {} runs", st.finished.len(), st.planned);
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            error: anyhow!(
                "{}: incomplete: {} missing, {} damaged of {} runs",
                args.dir.display(),
                st.missing.len(),
                st.damaged.len(),
                st.planned
            ),
        })
    }
}

/// Output format of `broth summarize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Table,
    Csv,
    Parquet,
}

/// Arguments of `broth summarize`.
#[derive(Debug, clap::Args)]
pub struct SummarizeArgs {
    /// A sweep output folder.
    pub dir: PathBuf,
    /// Group by these columns (default: the swept keys).
    #[arg(long, value_delimiter = ',')]
    pub by: Vec<String>,
    /// Metrics to describe (default: the headline metrics the runs table has: letters and words in the warehouse, items in the arena, and the shared ones).
    #[arg(long, value_delimiter = ',')]
    pub metric: Vec<String>,
    /// table (readable), csv (stdout) or parquet (DIR/summary.parquet).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// `broth sweep`.
pub fn sweep(args: &SweepArgs) -> Result<(), Failure> {
    let base = load_scenario(Some(&args.scenario), &args.set, None)?;
    let plan = SweepPlan::new(&base).map_err(|e| Failure::input(anyhow!("{e}")))?;
    let shard = match &args.shard {
        Some(s) => s
            .parse::<Shard>()
            .map_err(|e| Failure::input(anyhow!("--shard: {e}")))?,
        None => Shard { k: 0, n: 1 },
    };
    let jobs = super::check_threads("--jobs", args.jobs)?;
    let threads_per_run = super::check_threads("--threads-per-run", Some(args.threads_per_run))?;
    let mut optional = std::collections::BTreeMap::new();
    if args.cycles {
        optional.insert(Table::Cycles, serde_json::Value::Null);
    }
    if let Some(w) = args.series {
        // The longest run of the plan sets the number of bins.
        let longest = broth::sweep::limits::longest_duration(&base);
        let w = super::run::check_series(w, base.dt(), longest)?;
        optional.insert(Table::Series, serde_json::json!(w));
    }
    let opts = SweepOptions {
        out: args.out.clone(),
        jobs,
        threads_per_run,
        shard,
        force: args.force,
        optional,
    };
    let clock = Instant::now();
    let reporter = Reporter::new(std::io::stderr().is_terminal());
    let classify = |e: SweepError| {
        if e.is_refused() {
            Failure::input(e)
        } else {
            Failure::from(e)
        }
    };
    let prepared = prepare_folder(&plan, &opts).map_err(classify)?;
    for note in &prepared.notes {
        eprintln!("sweep: {note}");
    }
    let report = run_prepared(&plan, &opts, prepared, |p| {
        reporter.update(p, clock.elapsed())
    })
    .map_err(|e| {
        reporter.finish();
        if let Some(p) = *reporter.last.lock().expect("reporter") {
            eprintln!(
                "sweep: stopped: {} runs finished in this invocation and {} were finished before, of {} in the shard; run the same command again to go on",
                p.ran, p.skipped, p.total
            );
        }
        classify(e)
    })?;
    reporter.finish();
    for why in report.damaged.iter().take(20) {
        eprintln!("sweep: damaged part, run again: {why}");
    }
    if report.damaged.len() > 20 {
        eprintln!(
            "sweep: … and {} more damaged runs, run again",
            report.damaged.len() - 20
        );
    }
    eprintln!(
        "sweep: {} runs in the plan, {} in shard {}/{}; ran {}{}, skipped {} already finished, in {:.1} s; dataset in {}",
        plan.len(),
        report.total,
        shard.k,
        shard.n,
        report.ran,
        match report.damaged.len() {
            0 => String::new(),
            n => format!(" ({n} of them damaged before)"),
        },
        report.skipped,
        clock.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

/// Progress on stderr: a bar on a terminal, plain lines every 10 s otherwise.
struct Reporter {
    bar: Option<ProgressBar>,
    last_line: Mutex<Option<Instant>>,
    /// The latest progress, for the message of a sweep that stops on an error.
    last: Mutex<Option<Progress>>,
}

impl Reporter {
    fn new(terminal: bool) -> Self {
        let bar = terminal.then(|| {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} runs [{bar:40}] {pos}/{len} {per_sec} eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b
        });
        Reporter {
            bar,
            last_line: Mutex::new(None),
            last: Mutex::new(None),
        }
    }

    fn update(&self, p: Progress, elapsed: Duration) {
        *self.last.lock().expect("reporter") = Some(p);
        let seen = p.ran + p.skipped;
        if let Some(b) = &self.bar {
            b.set_length(p.total as u64);
            b.set_position(seen as u64);
            return;
        }
        let mut last = self.last_line.lock().expect("reporter");
        let due = last.is_none_or(|t| t.elapsed() >= Duration::from_secs(10)) || seen == p.total;
        if due {
            *last = Some(Instant::now());
            eprintln!("{}", progress_line(p, elapsed.as_secs_f64()));
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// The plain progress line: runs done, the rate, and an estimate of the time
/// left once there is a rate to go by.
pub(crate) fn progress_line(p: Progress, elapsed: f64) -> String {
    let rate = if elapsed > 0.0 {
        p.ran as f64 / elapsed
    } else {
        0.0
    };
    let left = p.total.saturating_sub(p.ran + p.skipped);
    let eta = if left == 0 {
        "done".to_string()
    } else if rate > 0.0 && rate.is_finite() {
        format!("eta {:.0} s", left as f64 / rate)
    } else {
        "eta unknown".to_string()
    };
    format!(
        "sweep: {}/{} runs ({} skipped), {rate:.1} runs/s, {eta}",
        p.ran + p.skipped,
        p.total,
        p.skipped
    )
}

/// The swept keys recorded in a sweep folder's manifest.
fn swept_keys(dir: &Path) -> Vec<String> {
    output::read_manifest(dir)
        .ok()
        .and_then(|m| m.extra.get("sweep_keys").cloned())
        .and_then(|v| serde_json::from_value(v).ok())
        .unwrap_or_default()
}

/// Reports on stderr what of a sweep folder's plan is missing, damaged or unknown.
fn report_status(dir: &Path, st: &FolderStatus, verb: &str) {
    let d = dir.display();
    eprintln!(
        "{verb}: {d}: {} of {} planned runs finished, {} missing, {} damaged",
        st.finished.len(),
        st.planned,
        st.missing.len(),
        st.damaged.len()
    );
    for (i, id, seed) in st.missing.iter().take(10) {
        eprintln!("{verb}: missing run {i} (id {id}, seed {seed})");
    }
    if st.missing.len() > 10 {
        eprintln!("{verb}: … and {} more missing runs", st.missing.len() - 10);
    }
    for (i, why) in st.damaged.iter().take(10) {
        eprintln!("{verb}: damaged run {i}: {why}");
    }
    if st.damaged.len() > 10 {
        eprintln!("{verb}: … and {} more damaged runs", st.damaged.len() - 10);
    }
    if !st.unknown.is_empty() {
        eprintln!(
            "{verb}: {} part files under {d}/runs belong to no run of the plan (left out), e.g. {}",
            st.unknown.len(),
            st.unknown[0].display()
        );
    }
}

/// `broth summarize`.
pub fn summarize_cmd(args: &SummarizeArgs) -> Result<(), Failure> {
    output::settle(&args.dir).map_err(Failure::input)?;
    let st = folder_status(&args.dir).map_err(|e| {
        Failure::input(anyhow!(
            "{}: cannot tell which runs belong to this sweep: {e}",
            args.dir.display()
        ))
    })?;
    let complete = st.missing.is_empty() && st.damaged.is_empty() && st.unknown.is_empty();
    if !complete {
        report_status(&args.dir, &st, "summarize");
        eprintln!(
            "summarize: summarising the {} finished runs only",
            st.finished.len()
        );
    }
    if st.finished.is_empty() {
        return Err(Failure::input(anyhow!(
            "{}: no finished runs to summarise (of {} planned)",
            args.dir.display(),
            st.planned
        )));
    }
    let runs = output::dataset::read_parts(&args.dir, Table::Runs, st.finished.clone())
        .with_context(|| format!("reading {}/runs", args.dir.display()))?;
    let by = if args.by.is_empty() {
        swept_keys(&args.dir)
    } else {
        args.by.clone()
    };
    let metrics: Vec<String> = if args.metric.is_empty() {
        DEFAULT_METRICS
            .iter()
            .filter(|m| runs.column(m).is_ok())
            .map(|s| s.to_string())
            .collect()
    } else {
        args.metric.clone()
    };
    let summary = summarize(&runs, &by, &metrics)
        .map_err(|e| Failure::input(anyhow!("{}: {e}", args.dir.display())))?;
    match args.format {
        Format::Table => print!("{}", summary.to_text()),
        Format::Csv => print!("{}", summary.to_csv()),
        Format::Parquet => {
            let path = args.dir.join("summary.parquet");
            write_parquet(&summary.to_table(), &path)?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plain_progress_line_never_says_nan() {
        for (ran, skipped, total, elapsed) in [
            (0, 0, 10, 0.0),
            (0, 0, 10, 5.0),
            (0, 4, 10, 5.0),
            (0, 10, 10, 0.0),
            (3, 0, 10, 2.0),
            (10, 0, 10, 2.0),
        ] {
            let line = progress_line(
                Progress {
                    ran,
                    skipped,
                    total,
                },
                elapsed,
            );
            assert!(!line.contains("NaN") && !line.contains("inf"), "{line}");
        }
        let p = |ran, skipped| Progress {
            ran,
            skipped,
            total: 10,
        };
        assert!(progress_line(p(0, 0), 5.0).ends_with("eta unknown"));
        assert!(progress_line(p(2, 3), 4.0).ends_with("eta 10 s"));
        assert!(progress_line(p(0, 10), 1.0).ends_with("done"));
    }
}
