//! Runs a sweep plan on N threads into a hive-partitioned dataset.
//!
//! Each run's rows are written as their own part files, atomically (temp
//! file, then rename), each followed by its SHA-256 digest beside it
//! (`output::digest`): `robots` (and the optional tables) first, `runs` last.
//! A run counts as finished only when every part the folder's tables call
//! for matches its digest and reads back whole ([`verify_part`]); damaged
//! parts are reported and the run is done again. An interrupted sweep loses
//! only runs in flight.
//!
//! A folder belongs to one plan ([`PlanIdentity`]): its manifest records the
//! plan, a sweep with a different plan is refused ([`SweepError::Refused`]), and a
//! sweep of the same plan with more seeds or axis values extends it (the
//! manifest then describes the union). Memory does not grow with the number
//! of runs: the plan is resolved run by run and a worker keeps one run.

use super::error::{FolderError, SweepError};
use super::{PlanIdentity, PlannedRun, Shard, SweepPlan};
use crate::engine::Engine;
use crate::env::Environment;
use crate::output::dataset::{Expect, part_path, verify_part, without_columns};
use crate::output::digest;
use crate::output::{
    self, FolderKind, Manifest, OutputError, Table, write_manifest, write_parquet,
};
use crate::scenario::{Scenario, Seeds};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub out: PathBuf,
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Threads each run's step uses (at least 1; results do not depend on it).
    pub threads_per_run: usize,
    pub shard: Shard,
    /// Start over: delete the folder's results first.
    pub force: bool,
    /// Optional tables to write ([`Table::is_optional`]), each with its
    /// option (`Null` when it takes none). A folder records them; a later
    /// sweep asking for one with another option is refused, as its parts
    /// would mix.
    pub optional: BTreeMap<Table, serde_json::Value>,
}

/// Progress of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Runs simulated so far in this invocation.
    pub ran: usize,
    /// Runs of the shard found finished and skipped so far.
    pub skipped: usize,
    /// Runs in the shard.
    pub total: usize,
}

/// What a sweep did.
#[derive(Debug, Clone, Default)]
pub struct SweepReport {
    /// Runs simulated.
    pub ran: usize,
    /// Runs found finished and skipped.
    pub skipped: usize,
    /// Runs whose parts were damaged, reported and run again (counted in `ran`).
    pub damaged: Vec<String>,
    /// Runs in the shard.
    pub total: usize,
    /// What was decided about the folder (extending the plan, adding tables, ...).
    pub notes: Vec<String>,
}

/// The folder after [`prepare_folder`]: the tables its runs must have, the
/// notes, and the folder's lock, held (shared with other sweeps of the same
/// plan) until the sweep is done.
#[derive(Debug)]
pub struct Prepared {
    /// The tables every run of the folder writes, in [`Table::WRITE_ORDER`].
    pub tables: Vec<Table>,
    /// The option of each optional table written (see [`SweepOptions::optional`]).
    pub options: BTreeMap<Table, serde_json::Value>,
    pub notes: Vec<String>,
    /// The manifest written for the folder (describing the union plan).
    pub manifest: Manifest,
    /// The folder's lock, shared ([`output::Hold::Shared`]).
    pub lock: output::FolderLock,
}

/// The state of one planned run in a folder.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    Finished,
    Missing,
    /// A part exists but does not read back whole: which and why.
    Damaged(String),
}

/// Checks every part of run `r` that `tables` call for.
pub fn run_state(out: &Path, r: &PlannedRun, tables: &[Table]) -> RunState {
    let runs = part_path(out, Table::Runs, &r.partition, &r.run_id);
    if !runs.exists() || !digest::sidecar_path(&runs).exists() {
        // Not begun, or cut short before its last part's digest was recorded.
        return RunState::Missing;
    }
    for &t in tables {
        let path = part_path(out, t, &r.partition, &r.run_id);
        if !path.exists() {
            // Finished before this table was asked for (or cut short): not finished, so run it again.
            return RunState::Missing;
        }
        let rows = match t {
            Table::Runs => Some(1),
            Table::Robots => Some(r.scenario.robots() as usize),
            Table::Cycles | Table::Series => None,
        };
        let expect = Expect {
            run_id: &r.run_id,
            seed: r.seed,
            rows,
        };
        if let Err(why) = verify_part(&path, expect).and_then(|()| digest::check_sidecar(&path)) {
            return RunState::Damaged(format!("{} {why}", path.display()));
        }
    }
    RunState::Finished
}

/// Runs one planned run and writes its part files.
fn run_one(
    r: &PlannedRun,
    out: &Path,
    tables: &[Table],
    options: &BTreeMap<Table, serde_json::Value>,
    threads: usize,
) -> Result<(), SweepError> {
    let mut sim = Environment::unattended(&r.scenario).map_err(|e| SweepError::Environment {
        run_id: r.run_id.clone(),
        seed: r.seed,
        message: e.to_string(),
    })?;
    sim.set_threads(threads)
        .map_err(|e| SweepError::Threads(e.to_string()))?;
    sim.check_invariants(false);
    sim.keep_cycles(tables.contains(&Table::Cycles));
    if tables.contains(&Table::Series) {
        let width = options
            .get(&Table::Series)
            .and_then(serde_json::Value::as_f64)
            .ok_or(SweepError::SeriesWidth)?;
        sim.keep_series(width);
    }
    let clock = Instant::now();
    sim.run(|_| {});
    let all = output::run_tables(&sim, clock.elapsed().as_secs_f64())?;
    let keys: Vec<&str> = r.partition.iter().map(|(k, _)| k.as_str()).collect();
    for (name, t) in all.named() {
        if !tables.contains(&name) {
            continue;
        }
        let path = part_path(out, name, &r.partition, &r.run_id);
        output::create_parent(&path)?;
        let t = if name == Table::Runs {
            without_columns(t, &keys)
        } else {
            t.clone()
        };
        write_parquet(&t, &path)?;
        digest::write_sidecar(&path)?;
    }
    Ok(())
}

/// The tables a folder's runs write: the required ones plus `optional`, in [`Table::WRITE_ORDER`].
fn table_set<V>(optional: &BTreeMap<Table, V>) -> Vec<Table> {
    Table::WRITE_ORDER
        .into_iter()
        .filter(|t| !t.is_optional() || optional.contains_key(t))
        .collect()
}

/// The optional tables a folder's manifest records, with their options.
fn recorded_options(m: &Manifest) -> BTreeMap<Table, serde_json::Value> {
    let names: Vec<String> = m
        .extra
        .get("tables")
        .and_then(|v| serde_json::from_value(v.clone()).ok())
        .unwrap_or_default();
    let options = m.extra.get("table_options").and_then(|v| v.as_object());
    names
        .iter()
        .filter_map(|name| name.parse::<Table>().ok())
        .filter(|t| t.is_optional())
        .map(|t| {
            let o = options
                .and_then(|o| o.get(t.name()))
                .cloned()
                .unwrap_or_default();
            (t, o)
        })
        .collect()
}

/// The manifest of a sweep folder.
fn manifest(
    plan: &SweepPlan,
    tables: &[Table],
    shard: Shard,
    started: &str,
    finished: &str,
) -> Manifest {
    let id = plan.identity();
    let axes: serde_json::Map<String, serde_json::Value> = plan
        .keys
        .iter()
        .zip(&plan.axes)
        .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
        .collect();
    let mut extra = serde_json::Map::new();
    extra.insert(output::KIND_KEY.into(), FolderKind::Sweep.into());
    extra.insert("sweep_keys".into(), plan.keys.clone().into());
    extra.insert(
        "plan".into(),
        serde_json::json!({
            "hash": id.hash,
            "keys": id.keys,
            "axes": axes,
            "seeds": serde_json::to_value(plan.base.seeds()).unwrap_or_default(),
            "runs": plan.len(),
            "fixed": id.fixed,
        }),
    );
    let names: Vec<&str> = tables.iter().map(|t| t.name()).collect();
    extra.insert("tables".into(), names.into());
    extra.insert("shard".into(), format!("{}/{}", shard.k, shard.n).into());
    let seeds = match plan.base.seeds() {
        Seeds::Count(n) if *n <= 1000 => (0..*n).collect(),
        Seeds::Count(_) => Vec::new(),
        Seeds::List(v) => v.clone(),
    };
    Manifest {
        broth_version: output::VERSION.to_string(),
        scenario_name: plan.base.name().to_string(),
        scenario_hash: crate::scenario::scenario_hash(&plan.base),
        scenario_toml: toml::to_string(&plan.base).unwrap_or_default(),
        seeds,
        started: started.to_string(),
        finished: finished.to_string(),
        files: tables.iter().map(|t| format!("{t}/")).collect(),
        digests: BTreeMap::new(),
        extra,
    }
}

/// The plan a sweep folder's manifest records, and the tables its runs write.
pub fn folder_plan(dir: &Path, m: &Manifest) -> Result<(SweepPlan, Vec<Table>), FolderError> {
    let label = output::manifest_path(dir).display().to_string();
    let base =
        crate::scenario::load_str(&m.scenario_toml, &label, &[]).map_err(FolderError::Scenario)?;
    let plan = SweepPlan::new(&base).map_err(FolderError::Plan)?;
    Ok((plan, table_set(&recorded_options(m))))
}

/// How one plan differs from another, key by key.
fn differences(old: &PlanIdentity, new: &PlanIdentity) -> Vec<String> {
    let mut out = Vec::new();
    if old.keys != new.keys {
        out.push(format!(
            "swept keys [{}] → [{}]",
            old.keys.join(", "),
            new.keys.join(", ")
        ));
    }
    let keys: BTreeSet<&String> = old.fixed.keys().chain(new.fixed.keys()).collect();
    for k in keys {
        if new.keys.contains(k) || old.keys.contains(k) {
            continue;
        }
        let (a, b) = (old.fixed.get(k), new.fixed.get(k));
        if a != b {
            let show =
                |v: Option<&serde_json::Value>| v.map_or("(unset)".to_string(), |v| v.to_string());
            out.push(format!("{k} = {} → {}", show(a), show(b)));
        }
    }
    out
}

/// The union of two seed lists: a count when both are counts, else the old
/// list followed by the new seeds it lacks.
fn union_seeds(old: &Seeds, new: &Seeds) -> Seeds {
    match (old, new) {
        (Seeds::Count(a), Seeds::Count(b)) => Seeds::Count(*a.max(b)),
        _ => {
            let mut seen: BTreeSet<u64> = BTreeSet::new();
            let mut out = Vec::new();
            let mut push = |s: u64| {
                if seen.insert(s) {
                    out.push(s);
                }
            };
            for s in [old, new] {
                match s {
                    Seeds::Count(n) => (0..*n).for_each(&mut push),
                    Seeds::List(v) => v.iter().copied().for_each(&mut push),
                }
            }
            Seeds::List(out)
        }
    }
}

/// Decides what the sweep may do with its folder, cleans what interrupted
/// writes left there, and writes the folder's manifest. Refusals are
/// [`SweepError::Refused`].
///
/// The decision is made holding the folder's gate, and the folder lock is
/// taken shared (exclusive with `--force`, then shared once the folder is
/// emptied): sweeps of the same plan started at once all go ahead, one of
/// another plan is refused, and a folder a `broth run` or a `--force` holds
/// is refused at once (see [`output::lock`]).
pub fn prepare_folder(plan: &SweepPlan, opts: &SweepOptions) -> Result<Prepared, SweepError> {
    let out = &opts.out;
    let refuse = SweepError::Refused;
    output::check_out_path(out).map_err(|e| refuse(e.to_string()))?;
    output::ensure_dir(out).map_err(|e| refuse(e.to_string()))?;
    let gate = output::Gate::enter(out)?;
    let who = output::holder_text(&format!(
        "broth sweep of plan {} (shard {}/{})",
        &plan.identity().hash[..12],
        opts.shard.k,
        opts.shard.n
    ));
    let hold = if opts.force {
        output::Hold::Exclusive
    } else {
        output::Hold::Shared
    };
    let mut lock = gate.lock(hold, &who).map_err(|e| match e {
        OutputError::Busy { .. } if opts.force => {
            refuse(format!("{e} (--force would delete what it is writing)"))
        }
        OutputError::Busy { .. } => refuse(e.to_string()),
        other => other.into(),
    })?;
    output::finish_commit(out)?;
    let mut notes = Vec::new();
    let mut optional = opts.optional.clone();
    let mut union = plan.base.clone();
    if opts.force {
        output::remove_results(out)?;
    } else if let Some((old, m)) = folder_sweep(out)? {
        check_same_plan(out, &old, &m, plan)?;
        let (extended, grew) = extend_plan(&old.base, &plan.base);
        union = extended;
        if !grew.is_empty() {
            notes.push(format!(
                "extending the sweep in {}: {}",
                out.display(),
                grew.join("; ")
            ));
        }
        notes.extend(merge_options(out, &m, &mut optional, opts)?);
    }
    let union_plan = SweepPlan::new(&union)?;
    if union_plan.len() as u128 > crate::scenario::MAX_PLAN_RUNS {
        return Err(refuse(format!(
            "extending the sweep in {} would make a plan of {} runs; at most {} are allowed: use another --out",
            out.display(),
            union_plan.len(),
            crate::scenario::MAX_PLAN_RUNS
        )));
    }
    let tables = table_set(&optional);
    let mut m = manifest(&union_plan, &tables, opts.shard, &output::now_rfc3339(), "");
    m.extra.insert(
        "table_options".into(),
        serde_json::Value::Object(
            optional
                .iter()
                .map(|(t, o)| (t.name().to_string(), o.clone()))
                .collect(),
        ),
    );
    write_manifest(out, &m)
        .map_err(|e| refuse(format!("cannot write into {}: {e}", out.display())))?;
    if lock.hold() == output::Hold::Exclusive {
        gate.share(&mut lock, &who)?;
    }
    drop(gate);
    output::clean_leftovers(out, true);
    Ok(Prepared {
        tables,
        options: optional,
        notes,
        manifest: m,
        lock,
    })
}

/// What `prepare_folder` says after a refusal of a folder's contents.
const FORCE_HINT: &str = "use another --out, or --force to replace them";

/// The sweep a folder already holds, with its manifest: None for a folder
/// with no results; refused when it holds a single run, datasets without a
/// manifest, or a manifest or plan that cannot be read.
fn folder_sweep(out: &Path) -> Result<Option<(SweepPlan, Manifest)>, SweepError> {
    let refuse = SweepError::Refused;
    let found = output::existing_results(out);
    let run_files: Vec<&String> = found.iter().filter(|f| f.ends_with(".parquet")).collect();
    let m = match output::read_manifest(out) {
        Ok(m) => Some(m),
        Err(OutputError::Io { cause, .. }) if cause.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => {
            return Err(refuse(format!(
                "output folder {} has a manifest.json that cannot be read ({e}), so its plan is unknown; use another --out, or --force to replace its results",
                out.display()
            )));
        }
    };
    if !run_files.is_empty() || m.as_ref().and_then(Manifest::kind) == Some(FolderKind::Run) {
        return Err(refuse(format!(
            "output folder {} holds the results of a single run (broth run: {}); a sweep needs a folder of its own: {FORCE_HINT}",
            out.display(),
            found.join(", ")
        )));
    }
    match m {
        Some(m) => {
            let (old, _) = folder_plan(out, &m).map_err(|why| {
                refuse(format!(
                    "output folder {} holds a sweep whose plan cannot be read ({why}); {FORCE_HINT}",
                    out.display()
                ))
            })?;
            Ok(Some((old, m)))
        }
        None if !found.is_empty() => Err(refuse(format!(
            "output folder {} holds datasets ({}) but no manifest.json, so its plan is unknown; {FORCE_HINT}",
            out.display(),
            found.join(", ")
        ))),
        None => Ok(None),
    }
}

/// Refuses a folder whose sweep was written by another broth version or
/// is another plan (naming how the plans differ).
fn check_same_plan(
    out: &Path,
    old: &SweepPlan,
    m: &Manifest,
    plan: &SweepPlan,
) -> Result<(), SweepError> {
    let refuse = SweepError::Refused;
    if m.broth_version != output::VERSION {
        return Err(refuse(format!(
            "output folder {} holds a sweep written by broth {}, and this is broth {}: their results would differ for the same run ids; {FORCE_HINT}",
            out.display(),
            m.broth_version,
            output::VERSION
        )));
    }
    let (a, b) = (old.identity(), plan.identity());
    if a.hash != b.hash {
        let diff = differences(&a, &b);
        return Err(refuse(format!(
            "output folder {} holds a different sweep: {}; its runs would be mixed with this one's: {FORCE_HINT}",
            out.display(),
            if diff.is_empty() {
                "the plans differ".to_string()
            } else {
                diff.join("; ")
            }
        )));
    }
    Ok(())
}

/// The plan of the same configuration as `old` and `new` with the seeds
/// and axis values of both (`old`'s first, in their order), and what `new`
/// adds to `old`, one entry per grown list.
fn extend_plan(old: &Scenario, new: &Scenario) -> (Scenario, Vec<String>) {
    let seeds = union_seeds(old.seeds(), new.seeds());
    let mut grew = Vec::new();
    if seeds != *old.seeds() {
        grew.push(format!(
            "seeds {} → {}",
            describe_seeds(old.seeds()),
            describe_seeds(&seeds)
        ));
    }
    let mut axes = new.sweep().clone();
    for (k, values) in axes.iter_mut() {
        let mut merged = old.sweep().get(k).cloned().unwrap_or_default();
        let added: Vec<String> = values
            .iter()
            .filter(|v| !merged.contains(v))
            .map(|v| v.to_string())
            .collect();
        for v in values.iter() {
            if !merged.contains(v) {
                merged.push(v.clone());
            }
        }
        if !added.is_empty() {
            grew.push(format!("{k} + [{}]", added.join(", ")));
        }
        *values = merged;
    }
    (new.with_plan(seeds, axes), grew)
}

/// The optional tables' options of a folder's sweep into `optional`: an
/// option the folder's parts were written with is kept (a different one
/// asked for is refused), and a table added is named. Returns the notes.
fn merge_options(
    out: &Path,
    m: &Manifest,
    optional: &mut BTreeMap<Table, serde_json::Value>,
    opts: &SweepOptions,
) -> Result<Vec<String>, SweepError> {
    let mut notes = Vec::new();
    let recorded = recorded_options(m);
    for (t, old_option) in &recorded {
        match optional.get(t) {
            Some(o) if o != old_option => {
                return Err(SweepError::Refused(format!(
                    "output folder {} holds {t} parts written with option {old_option}, and this sweep asks for {o}; they would be mixed: {FORCE_HINT}",
                    out.display()
                )));
            }
            Some(_) => {}
            None => {
                optional.insert(*t, old_option.clone());
                notes.push(format!(
                    "the folder holds {t} parts, so runs write them too"
                ));
            }
        }
    }
    for t in opts.optional.keys() {
        if !recorded.contains_key(t) {
            notes.push(format!(
                "adding {t}: finished runs without a {t} part are run again to write it"
            ));
        }
    }
    Ok(notes)
}

fn describe_seeds(s: &Seeds) -> String {
    match s {
        Seeds::Count(n) => format!("0..{n}"),
        Seeds::List(v) if v.len() <= 8 => format!("{v:?}"),
        Seeds::List(v) => format!("a list of {}", v.len()),
    }
}

/// Prepares the folder ([`prepare_folder`]) and runs the shard's unfinished runs.
pub fn run_sweep(
    plan: &SweepPlan,
    opts: &SweepOptions,
    on_progress: impl Fn(Progress) + Sync,
) -> Result<SweepReport, SweepError> {
    let prepared = prepare_folder(plan, opts)?;
    run_prepared(plan, opts, prepared, on_progress)
}

/// Runs the shard's unfinished runs into a folder [`prepare_folder`] accepted.
pub fn run_prepared(
    plan: &SweepPlan,
    opts: &SweepOptions,
    prepared: Prepared,
    on_progress: impl Fn(Progress) + Sync,
) -> Result<SweepReport, SweepError> {
    run_prepared_until(plan, opts, prepared, on_progress, &AtomicBool::new(false))
}

/// [`run_prepared`] that stops early when `stop` is set (by another
/// thread: the Python package sets it on Ctrl-C): the workers finish the
/// runs they are running and start no other, and the sweep ends with
/// [`SweepError::Stopped`], the folder as an interrupted sweep leaves it
/// (every finished run kept; the same sweep again goes on).
pub fn run_prepared_until(
    plan: &SweepPlan,
    opts: &SweepOptions,
    prepared: Prepared,
    on_progress: impl Fn(Progress) + Sync,
    stop: &AtomicBool,
) -> Result<SweepReport, SweepError> {
    let tables = prepared.tables.clone();
    let total = plan.shard_len(opts.shard);
    let runs = Mutex::new(plan.shard_runs(opts.shard));
    let ran = AtomicUsize::new(0);
    let skipped = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let first_error: Mutex<Option<SweepError>> = Mutex::new(None);
    let damaged: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let progress = || Progress {
        ran: ran.load(Ordering::Relaxed),
        skipped: skipped.load(Ordering::Relaxed),
        total,
    };
    on_progress(progress());
    let fail = |e: SweepError| {
        failed.store(true, Ordering::Relaxed);
        first_error.lock().expect("error slot").get_or_insert(e);
    };
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1).min(total.max(1)) {
            scope.spawn(|| {
                while !failed.load(Ordering::Relaxed) && !stop.load(Ordering::Relaxed) {
                    let next = runs.lock().expect("run list").next();
                    let r = match next {
                        None => return,
                        Some(Ok(r)) => r,
                        Some(Err(e)) => return fail(e.into()),
                    };
                    match run_state(&opts.out, &r, &tables) {
                        RunState::Finished => {
                            skipped.fetch_add(1, Ordering::Relaxed);
                            on_progress(progress());
                            continue;
                        }
                        RunState::Damaged(why) => damaged.lock().expect("damaged").push(why),
                        RunState::Missing => {}
                    }
                    if let Err(e) = run_one(
                        &r,
                        &opts.out,
                        &tables,
                        &prepared.options,
                        opts.threads_per_run,
                    ) {
                        return fail(e);
                    }
                    ran.fetch_add(1, Ordering::Relaxed);
                    on_progress(progress());
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().expect("error slot") {
        return Err(e);
    }
    let p = progress();
    if stop.load(Ordering::Relaxed) && p.ran + p.skipped < total {
        return Err(SweepError::Stopped {
            ran: p.ran,
            skipped: p.skipped,
            total,
        });
    }
    finish_manifest(&opts.out, prepared.manifest)?;
    drop(prepared.lock);
    let mut damaged = damaged.into_inner().expect("damaged");
    damaged.sort();
    Ok(SweepReport {
        ran: ran.into_inner(),
        skipped: skipped.into_inner(),
        damaged,
        total,
        notes: prepared.notes,
    })
}

/// Marks the folder's manifest finished, at the gate: when another sweep
/// of the plan extended it meanwhile, its (larger) plan is kept and only
/// `finished` and `shard` change.
fn finish_manifest(out: &Path, ours: Manifest) -> Result<(), SweepError> {
    fn plan_hash(m: &Manifest) -> Option<&serde_json::Value> {
        m.extra.get("plan").and_then(|p| p.get("hash"))
    }
    let _gate = output::Gate::enter(out).map_err(SweepError::Manifest)?;
    let mut m = match output::read_manifest(out) {
        Ok(mut now) if plan_hash(&now) == plan_hash(&ours) => {
            let shard = ours.extra.get("shard").cloned().unwrap_or_default();
            now.extra.insert("shard".into(), shard);
            now
        }
        _ => ours,
    };
    m.finished = output::now_rfc3339();
    write_manifest(out, &m).map_err(SweepError::Manifest)
}

/// Where the runs of a sweep folder stand: for `broth summarize` and `broth status`.
#[derive(Debug, Clone, Default)]
pub struct FolderStatus {
    /// The runs part of each finished run, in plan order.
    pub finished: Vec<PathBuf>,
    /// Plan index, run id and seed of each missing run.
    pub missing: Vec<(usize, String, u64)>,
    /// Plan index and reason of each damaged run.
    pub damaged: Vec<(usize, String)>,
    /// `runs` part files that no run of the plan has.
    pub unknown: Vec<PathBuf>,
    /// Runs in the plan.
    pub planned: usize,
}

/// Checks every run of the plan a sweep folder's manifest records.
pub fn folder_status(dir: &Path) -> Result<FolderStatus, FolderError> {
    let m = output::read_manifest(dir).map_err(|e| match &e {
        OutputError::Io { cause, .. } if cause.kind() == std::io::ErrorKind::NotFound => {
            let found = output::existing_results(dir);
            let dir = dir.to_path_buf();
            if found.is_empty() {
                FolderError::Empty { dir }
            } else {
                FolderError::NoManifest { dir, found }
            }
        }
        _ => FolderError::Manifest(e),
    })?;
    let dir_buf = || dir.to_path_buf();
    match m.kind() {
        Some(FolderKind::Sweep) => {}
        Some(FolderKind::Run) => return Err(FolderError::SingleRun { dir: dir_buf() }),
        None => {
            return Err(
                match m.extra.get(output::KIND_KEY).and_then(|k| k.as_str()) {
                    Some(other) => FolderError::OtherKind {
                        dir: dir_buf(),
                        kind: other.to_string(),
                    },
                    None => FolderError::NoKind { dir: dir_buf() },
                },
            );
        }
    }
    let (plan, tables) = folder_plan(dir, &m)?;
    let mut st = FolderStatus {
        planned: plan.len(),
        ..FolderStatus::default()
    };
    let mut known: BTreeSet<PathBuf> = BTreeSet::new();
    for r in plan.runs() {
        let r = r.map_err(FolderError::Plan)?;
        let part = part_path(dir, Table::Runs, &r.partition, &r.run_id);
        match run_state(dir, &r, &tables) {
            RunState::Finished => st.finished.push(part.clone()),
            RunState::Missing => st.missing.push((r.index, r.run_id.clone(), r.seed)),
            RunState::Damaged(why) => st.damaged.push((r.index, why)),
        }
        known.insert(part);
    }
    let all = output::dataset::part_files(dir, Table::Runs).map_err(FolderError::Parts)?;
    st.unknown = all.into_iter().filter(|p| !known.contains(p)).collect();
    Ok(st)
}
