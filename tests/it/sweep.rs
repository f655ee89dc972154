//! Sweeps: a run's rows do not depend on `--jobs`, `--shard` or being
//! interrupted and resumed, and they are the rows `broth run` gives.

use super::TempDir;
use broth::engine::Engine;
use broth::output::dataset::{part_files, read_dataset};
use broth::output::frame::{value, values};
use broth::output::{DataFrame, Table, Value, first_difference, run_tables};
use broth::scenario::load_str;
use broth::sim::Simulation;
use broth::sweep::{
    Shard, SweepError, SweepOptions, SweepPlan, prepare_folder, run_prepared_until, run_sweep,
};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

const SWEEP: &str = r#"
name = "sweep-test"
duration = 20.0
warmup = 5.0
seeds = 3
[world]
robots = 12
[avoidance]
actions = ["best_evade:0.02", "best_evade:2.0"]
selector = "population_mix:0.5"
[sweep]
"avoidance.selector" = ["population_mix:0.0", "individual_mix:0.5"]
"world.robots" = [8, 12]
"#;

fn plan() -> SweepPlan {
    let base = load_str(SWEEP, "sweep-test.toml", &[]).unwrap_or_else(|e| panic!("{e}"));
    SweepPlan::new(&base).unwrap_or_else(|e| panic!("{e}"))
}

fn opts(out: &Path, jobs: usize, shard: Shard) -> SweepOptions {
    SweepOptions {
        out: out.to_path_buf(),
        jobs,
        threads_per_run: 1,
        shard,
        force: false,
        optional: [
            (Table::Cycles, serde_json::Value::Null),
            (Table::Series, serde_json::json!(10.0)),
        ]
        .into(),
    }
}

const WHOLE: Shard = Shard { k: 0, n: 1 };

/// Every table of a sweep folder, in path order.
fn dataset(dir: &Path) -> Vec<DataFrame> {
    [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .map(|t| read_dataset(dir, t).unwrap_or_else(|e| panic!("{t}: {e}")))
        .collect()
}

/// Asserts that two folders hold the same rows in every table, floats bit for bit.
fn assert_same_dataset(a: &Path, b: &Path) {
    for (k, (x, y)) in dataset(a).iter().zip(dataset(b).iter()).enumerate() {
        if let Some(d) = first_difference(x, y) {
            panic!("table {k} of {} vs {}: {d}", a.display(), b.display());
        }
    }
}

#[test]
fn plan_crosses_axes_with_seeds() {
    let p = plan();
    assert_eq!(p.len(), 2 * 2 * 3);
    assert_eq!(p.keys, ["avoidance.selector", "world.robots"]);
    let runs: Vec<_> = p.runs().map(|r| r.unwrap()).collect();
    let mut ids: Vec<&str> = runs.iter().map(|r| r.run_id.as_str()).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 12, "run ids are unique");
    assert_eq!(runs[0].scenario.world().unwrap().robots, 8);
    assert_eq!(runs[3].scenario.world().unwrap().robots, 12);
    assert_eq!(
        runs[6].scenario.avoidance().selector.text(),
        "individual_mix:0.5"
    );
    assert_eq!(runs[6].scenario.world().unwrap().robots, 8);
    // Runs resolved one by one, or shard by shard, are the same runs.
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(p.run(i).unwrap().run_id, r.run_id);
        assert_eq!(r.index, i);
    }
    let sharded: Vec<String> = (0..5)
        .flat_map(|k| p.shard_runs(Shard { k, n: 5 }).map(|r| r.unwrap()))
        .map(|r| r.run_id)
        .collect();
    let mut a = sharded.clone();
    a.sort();
    let mut b: Vec<String> = runs.iter().map(|r| r.run_id.clone()).collect();
    b.sort();
    assert_eq!(a, b);
    assert_eq!(
        (0..5)
            .map(|k| p.shard_len(Shard { k, n: 5 }))
            .sum::<usize>(),
        12
    );
    // A planned run is the run `broth run` makes of the same file, seed and values.
    let r = &runs[10];
    let single = load_str(
        SWEEP,
        "sweep-test.toml",
        &[
            format!("seed={}", r.seed),
            "avoidance.selector=individual_mix:0.5".to_string(),
            "world.robots=12".to_string(),
        ],
    )
    .unwrap();
    assert_eq!(broth::scenario::run_id(&single), r.run_id);
}

#[test]
fn shards_and_jobs_give_the_same_rows_as_a_whole_sweep() {
    let p = plan();
    let whole = TempDir::new("sweep-whole");
    run_sweep(&p, &opts(whole.path(), 1, WHOLE), |_| {}).unwrap();
    let sharded = TempDir::new("sweep-sharded");
    for k in 0..3 {
        let r = run_sweep(&p, &opts(sharded.path(), 2, Shard { k, n: 3 }), |_| {}).unwrap();
        assert_eq!((r.ran, r.skipped), (4, 0), "shard {k}/3");
    }
    let a = part_files(whole.path(), Table::Runs).unwrap();
    let b = part_files(sharded.path(), Table::Runs).unwrap();
    let rel = |v: Vec<std::path::PathBuf>, root: &Path| {
        v.into_iter()
            .map(|x| x.strip_prefix(root).unwrap().to_path_buf())
            .collect::<Vec<_>>()
    };
    assert_eq!(rel(a, whole.path()), rel(b, sharded.path()));
    assert_same_dataset(whole.path(), sharded.path());
    assert_eq!(
        read_dataset(whole.path(), Table::Runs).unwrap().height(),
        12
    );
}

#[test]
fn interrupted_then_resumed_gives_the_same_rows() {
    let p = plan();
    let whole = TempDir::new("sweep-uninterrupted");
    run_sweep(&p, &opts(whole.path(), 2, WHOLE), |_| {}).unwrap();
    // An "interrupted" sweep: only some runs finished, one left only its
    // robots part (killed before its runs part), and a temp file lies around.
    let cut = TempDir::new("sweep-interrupted");
    run_sweep(&p, &opts(cut.path(), 2, Shard { k: 0, n: 2 }), |_| {}).unwrap();
    let runs_parts = part_files(cut.path(), Table::Runs).unwrap();
    std::fs::remove_file(&runs_parts[0]).unwrap();
    std::fs::write(
        runs_parts[1].with_file_name(".part-x.parquet.tmp-1-0"),
        b"half a file",
    )
    .unwrap();
    let r = run_sweep(&p, &opts(cut.path(), 2, WHOLE), |_| {}).unwrap();
    assert_eq!((r.ran, r.skipped), (7, 5));
    assert_same_dataset(whole.path(), cut.path());
    // A second rerun finds everything finished.
    let r = run_sweep(&p, &opts(cut.path(), 2, WHOLE), |_| {}).unwrap();
    assert_eq!((r.ran, r.skipped), (0, 12));
}

#[test]
fn a_stopped_sweep_keeps_its_finished_runs_and_goes_on_when_run_again() {
    let p = plan();
    let dir = TempDir::new("sweep-stopped");
    let o = opts(dir.path(), 1, WHOLE);
    // Told to stop from the first progress report that shows a finished run.
    let stop = AtomicBool::new(false);
    let prepared = prepare_folder(&p, &o).unwrap();
    let e = run_prepared_until(
        &p,
        &o,
        prepared,
        |pr| {
            if pr.ran >= 2 {
                stop.store(true, Ordering::Relaxed);
            }
        },
        &stop,
    )
    .unwrap_err();
    assert!(e.to_string().contains("run the same sweep again"), "{e}");
    let SweepError::Stopped {
        ran,
        skipped,
        total,
    } = e
    else {
        panic!("expected Stopped, got {e}");
    };
    assert_eq!((ran, skipped, total), (2, 0, 12));
    assert_eq!(
        part_files(dir.path(), broth::output::Table::Runs)
            .unwrap()
            .len(),
        2
    );
    let r = run_sweep(&p, &o, |_| {}).unwrap();
    assert_eq!((r.ran, r.skipped), (10, 2));
    // A stop that comes after the last run changes nothing.
    let again = AtomicBool::new(false);
    let prepared = prepare_folder(&p, &o).unwrap();
    let r = run_prepared_until(
        &p,
        &o,
        prepared,
        |pr| {
            if pr.skipped == pr.total {
                again.store(true, Ordering::Relaxed);
            }
        },
        &again,
    )
    .unwrap();
    assert_eq!((r.ran, r.skipped), (0, 12));
}

#[test]
fn sweep_rows_are_the_rows_of_a_single_run() {
    let p = plan();
    let dir = TempDir::new("sweep-vs-run");
    run_sweep(&p, &opts(dir.path(), 2, WHOLE), |_| {}).unwrap();
    let runs = read_dataset(dir.path(), Table::Runs).unwrap();
    let ids = values(&runs, "run_id").unwrap();
    for r in [p.run(0).unwrap(), p.run(7).unwrap(), p.run(11).unwrap()] {
        let mut sim = Simulation::new(&r.scenario);
        sim.core_mut().check_invariants(false);
        sim.run(|_| {});
        let single = run_tables(&sim, 1.0).unwrap();
        let row = ids
            .iter()
            .position(|x| *x == Value::Str(r.run_id.clone()))
            .expect("run in dataset");
        for name in single.runs.get_column_names() {
            let name = name.as_str();
            assert!(runs.column(name).is_ok(), "column {name} missing");
            let got = value(&runs, name, row);
            let want = value(&single.runs, name, 0);
            // Partition columns come back typed from the path; floats compare bit for bit.
            let same = got == want;
            assert!(
                same,
                "run {}: column {name}: sweep {got:?} vs run {want:?}",
                r.run_id
            );
        }
    }
}

#[test]
fn force_starts_over() {
    let p = plan();
    let dir = TempDir::new("sweep-force");
    run_sweep(&p, &opts(dir.path(), 2, WHOLE), |_| {}).unwrap();
    let mut o = opts(dir.path(), 2, WHOLE);
    o.force = true;
    let r = run_sweep(&p, &o, |_| {}).unwrap();
    assert_eq!((r.ran, r.skipped), (12, 0));
}

#[test]
fn an_optional_table_with_another_option_is_refused() {
    // Optional tables are one mechanism: a table whose option (an interval,
    // say) differs from the one its parts were written with would mix rows.
    let p = plan();
    let dir = TempDir::new("sweep-table-option");
    run_sweep(&p, &opts(dir.path(), 2, WHOLE), |_| {}).unwrap();
    let mut o = opts(dir.path(), 2, WHOLE);
    o.optional = [(Table::Cycles, serde_json::json!(5.0))].into();
    let err = run_sweep(&p, &o, |_| {}).unwrap_err();
    assert!(err.is_refused(), "{err}");
    assert!(
        err.to_string()
            .contains("cycles parts written with option null"),
        "{err}"
    );
    // Without the table asked for, the folder's own option is kept.
    let mut o = opts(dir.path(), 2, WHOLE);
    o.optional = Default::default();
    let r = run_sweep(&p, &o, |_| {}).unwrap();
    assert_eq!((r.ran, r.skipped), (0, 12));
    assert!(
        r.notes.iter().any(|n| n.contains("holds cycles parts")),
        "{:?}",
        r.notes
    );
}
