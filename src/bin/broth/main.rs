//! The `broth` binary: clap arguments, subcommands, progress and exit codes.
//!
//! Exit status: 0 on success, 2 for bad input (a scenario error, a bad
//! `--set`, an output folder that already holds results), 1 for any other
//! failure. The library below returns typed errors; this binary wraps them
//! with `anyhow` context and prints the chain.

mod render;
mod run;
mod sweep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// broth: a warehouse order-picking simulator for heterogeneous robot swarms.
#[derive(Debug, Parser)]
#[command(name = "broth", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario (the built-in default world without SCENARIO).
    Run(RunArgs),
    /// Check a scenario file and report every problem.
    Validate {
        /// The scenario file.
        scenario: PathBuf,
        /// Override a key: KEY=VALUE, VALUE read as TOML (a bare word is a string).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Print the full default scenario as commented TOML.
    Defaults,
    /// Run every point of a scenario's [sweep] × seeds into a Parquet dataset.
    Sweep(sweep::SweepArgs),
    /// Summarise a sweep folder: n, mean, sd, 95% CI, min, max per configuration.
    Summarize(sweep::SummarizeArgs),
    /// Check a sweep folder: which planned runs are finished, missing or damaged.
    Status(sweep::StatusArgs),
    /// Run a scenario and write a self-contained HTML replay viewer.
    Replay(render::ReplayArgs),
    /// Write a still of the world at a time, as SVG or PNG.
    Snapshot(render::SnapshotArgs),
    /// Plot a metric of a sweep folder, as SVG or PNG.
    Plot(render::PlotArgs),
}

/// The run a command simulates: shared by `run`, `replay` and `snapshot`.
#[derive(Debug, clap::Args)]
pub struct RunScenario {
    /// The scenario file (default: the built-in default world, scenarios/default.toml).
    pub scenario: Option<PathBuf>,
    /// Seed of the run (overrides the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a key: KEY=VALUE, VALUE read as TOML (a bare word is a string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl RunScenario {
    /// The validated scenario (bad input is a status-2 failure).
    pub fn load(&self) -> Result<broth::scenario::Scenario, Failure> {
        run::load_scenario(self.scenario.as_deref(), &self.set, self.seed)
    }
}

/// Arguments of `broth run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub run: RunScenario,
    /// Write runs.parquet, robots.parquet and manifest.json into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace results already in the --out folder.
    #[arg(long)]
    pub force: bool,
    /// Also write cycles.parquet (one row per avoidance cycle).
    #[arg(long)]
    pub cycles: bool,
    /// Also write series.parquet: letters, words, collisions and conflicts
    /// in bins of SECONDS over the whole run.
    #[arg(long, value_name = "SECONDS")]
    pub series: Option<f64>,
    /// Print the metrics as one flat JSON object on stdout, and nothing else there.
    #[arg(long)]
    pub json: bool,
    /// Threads for the step (default: all cores); results are the same bits
    /// for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Checks a thread-count flag (`--threads`, `--threads-per-run`, `--jobs`)
/// against `broth::sweep::limits`: at least 1 and at most
/// `THREADS_PER_CORE` times the cores; `None` means all cores.
pub fn check_threads(flag: &str, asked: Option<usize>) -> Result<usize, Failure> {
    broth::sweep::limits::check_threads(flag, asked).map_err(|e| Failure::input(anyhow::anyhow!(e)))
}

/// A failure with its exit status.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub error: anyhow::Error,
}

impl Failure {
    /// Bad input (status 2).
    pub fn input(error: impl Into<anyhow::Error>) -> Self {
        Failure {
            code: 2,
            error: error.into(),
        }
    }
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure {
            code: 1,
            error: e.into(),
        }
    }
}

/// Parses the command line, runs the subcommand and maps its failure to an exit status.
fn main() -> ExitCode {
    if let Err(missing) = broth::cpu::supported() {
        eprintln!(
            "error: this broth was built for x86-64-v3 CPUs (the project's .cargo/config.toml), \
             and this CPU lacks {missing}. Build it for any x86-64 CPU instead (the same \
             results, a little slower):\n  RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        return ExitCode::from(1);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Validate { scenario, set } => run::validate(&scenario, &set),
        Command::Sweep(args) => sweep::sweep(&args),
        Command::Summarize(args) => sweep::summarize_cmd(&args),
        Command::Status(args) => sweep::status_cmd(&args),
        Command::Replay(args) => render::replay(&args),
        Command::Snapshot(args) => render::snapshot(&args),
        Command::Plot(args) => render::plot(&args),
        Command::Defaults => {
            print!("{}", broth::scenario::defaults_toml());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}
