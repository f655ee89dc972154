//! `broth run` and `broth validate`.

use super::{Failure, RunArgs};
use anyhow::Context;
use broth::engine::Engine;
use broth::env::{Environment, RunOutput};
use broth::output::{self, Manifest, write_manifest_at, write_parquet};
use broth::scenario::{self, Scenario, scenario_hash};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Loads the scenario named on the command line (or the built-in one).
pub fn load_scenario(
    path: Option<&Path>,
    set: &[String],
    seed: Option<u64>,
) -> Result<Scenario, Failure> {
    let mut overrides = set.to_vec();
    if let Some(seed) = seed {
        overrides.push(format!("seed={seed}"));
    }
    let loaded = match path {
        Some(p) => scenario::load(p, &overrides),
        None => scenario::builtin(&overrides),
    };
    loaded.map_err(|e| Failure::input(anyhow::anyhow!("{e}")))
}

/// `broth validate`: report every problem, or say the file is fine.
pub fn validate(path: &Path, set: &[String]) -> Result<(), Failure> {
    // Validation covers everything a run could fail on, the world fit included.
    let s = load_scenario(Some(path), set, None)?;
    println!(
        "{}: ok (scenario \"{}\", {} robots{}, {} s, actions [{}], selector {})",
        path.display(),
        s.name(),
        s.robots(),
        if s.foraging().is_some() {
            " in the foraging arena"
        } else {
            ""
        },
        s.duration(),
        actions_text(&s),
        s.avoidance().selector
    );
    Ok(())
}

/// Checks a `--series` bin width against `broth::sweep::limits`: at
/// least one time step, and at most `MAX_SERIES_BINS` bins over a run of
/// `duration` s.
pub(super) fn check_series(w: f64, dt: f64, duration: f64) -> Result<f64, Failure> {
    broth::sweep::limits::check_series("--series", w, dt, duration)
        .map_err(|e| Failure::input(anyhow::anyhow!(e)))
}

/// Where `broth run --out` writes: the folder, its lock and the staged set.
struct OutSet {
    dir: PathBuf,
    staging: output::Staging,
    /// The folder's lock, held exclusively until the set is committed.
    _lock: output::FolderLock,
}

/// Checks `--out` before anything is simulated: not in use by another broth
/// (its lock is taken, exclusively, for the whole run), not holding results
/// (unless `--force`), writable (the staging folder is created), and rid of
/// what interrupted writes left behind (a commit cut short is finished).
fn prepare_out(dir: &Path, force: bool) -> Result<OutSet, Failure> {
    output::check_out_path(dir).map_err(Failure::input)?;
    output::ensure_dir(dir).map_err(Failure::input)?;
    let gate = output::Gate::enter(dir).map_err(Failure::input)?;
    let lock = gate
        .lock(
            output::Hold::Exclusive,
            &output::holder_text("broth run --out"),
        )
        .map_err(Failure::input)?;
    output::finish_commit(dir)?;
    drop(gate);
    let replace = output::existing_results(dir);
    if !replace.is_empty() && !force {
        let what = if replace.iter().any(|r| r.ends_with('/')) {
            "a sweep dataset"
        } else {
            "results"
        };
        return Err(Failure::input(anyhow::anyhow!(
            "output folder {} already holds {what} ({}); pass --force to replace them, or choose another --out",
            dir.display(),
            replace.join(", ")
        )));
    }
    output::clean_leftovers(dir, false);
    let staging = output::Staging::begin(dir).map_err(Failure::input)?;
    Ok(OutSet {
        dir: dir.to_path_buf(),
        staging,
        _lock: lock,
    })
}

/// `broth run`.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let s = args.run.load()?;
    let series = args
        .series
        .map(|w| check_series(w, s.dt(), s.duration()))
        .transpose()?;
    let threads = super::check_threads("--threads", args.threads)?;
    let out = match &args.out {
        Some(dir) => Some(prepare_out(dir, args.force)?),
        None => None,
    };
    let started = output::now_rfc3339();
    let mut sim =
        Environment::unattended(&s).map_err(|e| Failure::input(anyhow::anyhow!("{e}")))?;
    sim.set_threads(threads)
        .map_err(|e| Failure::from(anyhow::anyhow!("{e}")))?;
    sim.keep_cycles(args.cycles);
    if let Some(w) = series {
        sim.keep_series(w);
    }
    let bar = progress_bar(sim.progress_total());
    let clock = Instant::now();
    sim.run(|done| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    });
    let wall = clock.elapsed().as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let tables = output::run_tables(&sim, wall)?;
    if args.json {
        let row = output::run_row(&sim, wall);
        let obj: serde_json::Map<String, serde_json::Value> = row
            .into_iter()
            .filter(|(k, _)| !k.contains('.') && k != "broth_version")
            .map(|(k, v)| (k, v.to_json()))
            .collect();
        println!("{}", serde_json::Value::Object(obj));
    } else {
        print_summary(&sim, wall);
    }
    if let Some(out) = out {
        let dir = out.dir.clone();
        write_set(out, &s, &tables, &started).with_context(|| {
            format!(
                "writing the results into {} (nothing there was changed)",
                dir.display()
            )
        })?;
        if !args.json {
            println!("  wrote {}", dir.display());
        }
    }
    Ok(())
}

/// Writes the run's tables and manifest into the staging folder, then swaps the set in.
fn write_set(
    out: OutSet,
    s: &Scenario,
    tables: &output::RunTables,
    started: &str,
) -> anyhow::Result<()> {
    let mut files = Vec::new();
    let mut names = Vec::new();
    let mut digests = std::collections::BTreeMap::new();
    for (name, table) in tables.named() {
        let file = name.file_name().to_string();
        let path = out.staging.path(&file);
        write_parquet(table, &path)?;
        digests.insert(file.clone(), output::digest::file_digest(&path)?);
        files.push(file);
        names.push(name.name());
    }
    files.push(output::MANIFEST_FILE.to_string());
    let mut extra = serde_json::Map::new();
    extra.insert(output::KIND_KEY.into(), output::FolderKind::Run.into());
    extra.insert("run_id".into(), broth::scenario::run_id(s).into());
    extra.insert("tables".into(), names.into());
    let manifest = Manifest {
        broth_version: output::VERSION.to_string(),
        scenario_name: s.name().to_string(),
        scenario_hash: scenario_hash(s),
        scenario_toml: toml::to_string(s).unwrap_or_default(),
        seeds: vec![s.seed()],
        started: started.to_string(),
        finished: output::now_rfc3339(),
        files,
        digests,
        extra,
    };
    write_manifest_at(&out.staging.path(output::MANIFEST_FILE), &manifest)?;
    out.staging.commit()?;
    Ok(())
}

/// A progress bar on stderr when it is a terminal.
pub(super) fn progress_bar(total: u64) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} simulating [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    Some(bar)
}

/// The action set as the scenario spells it: `a, b, …`.
fn actions_text(s: &Scenario) -> String {
    let names: Vec<String> = s
        .avoidance()
        .actions
        .iter()
        .map(|m| m.canonical())
        .collect();
    names.join(", ")
}

fn print_summary(sim: &Environment, wall: f64) {
    let s = sim.scenario();
    let m = sim.metrics();
    let metrics = m.run_metrics(wall);
    let get = |k: &str| metrics.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
    let real = |k: &str| match get(k) {
        Some(v) => v.as_f64().unwrap_or(f64::NAN),
        None => f64::NAN,
    };
    println!(
        "broth {} · scenario \"{}\" · seed {} · {} robots · actions [{}] · selector {}",
        output::VERSION,
        s.name(),
        s.seed(),
        s.robots(),
        actions_text(s),
        s.avoidance().selector
    );
    println!(
        "  simulated {:.0} s, measured over [{:.0}, {:.0}] s",
        s.duration(),
        s.warmup(),
        s.duration()
    );
    if let broth::metrics::Yield::Items { collected: items } = m.yield_ {
        println!("  items collected         {items:>10}");
    } else {
        println!("  letters placed          {:>10}", m.letters_placed);
        println!("  words completed         {:>10}", m.words_completed);
    }
    println!("  physical collisions     {:>10}", m.collisions);
    println!("  conflicts               {:>10}", m.conflicts);
    println!(
        "  coordination overhead   {:>10.3}",
        real("coordination_overhead")
    );
    println!(
        "  sim seconds / wall s    {:>10.0}   ({wall:.3} s wall)",
        real("sim_seconds_per_wall_second")
    );
}
