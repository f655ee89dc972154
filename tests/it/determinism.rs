//! Determinism: a run is fully determined by (scenario, seed): the same
//! inputs give bit-identical `runs` and `robots` tables, in process and
//! through the CLI's Parquet files; a different seed gives a different run.

use super::{TempDir, run, scenario};
use broth::engine::Engine;
use broth::output::frame::value;
use broth::output::{
    DataFrame, RunTables, Table, first_difference, identical, read_parquet, run_tables,
};
use std::process::Command;

/// Tables of one run; the same wall time for every run so wall columns agree.
fn tables(overrides: &[&str]) -> RunTables {
    let sim = run(&scenario(overrides));
    run_tables(&sim, 1.0).expect("run tables")
}

/// `t` without the named columns.
fn without(t: &DataFrame, cols: &[&str]) -> DataFrame {
    t.drop_many(cols.iter().copied())
}

/// Asserts that two tables are identical, floats bit for bit.
fn assert_same(a: &DataFrame, b: &DataFrame, what: &str) {
    if let Some(d) = first_difference(a, b) {
        panic!("{what}: {d}");
    }
}

#[test]
fn same_seed_gives_identical_tables() {
    let a = tables(&["duration=60", "seed=7"]);
    let b = tables(&["duration=60", "seed=7"]);
    assert_eq!(a.runs.height(), 1);
    assert_eq!(a.robots.height(), 20);
    assert_same(
        &a.runs,
        &b.runs,
        "runs tables differ between two identical runs",
    );
    assert_same(
        &a.robots,
        &b.robots,
        "robots tables differ between two identical runs",
    );
}

#[test]
fn same_seed_gives_identical_final_state() {
    let s = scenario(&["duration=30", "seed=3"]);
    let (a, b) = (run(&s), run(&s));
    for (ra, rb) in a.world().robots.iter().zip(&b.world().robots) {
        assert_eq!(
            ra.pos.x.to_bits(),
            rb.pos.x.to_bits(),
            "robot {:?} x",
            ra.id
        );
        assert_eq!(
            ra.pos.y.to_bits(),
            rb.pos.y.to_bits(),
            "robot {:?} y",
            ra.id
        );
        assert_eq!(ra.task, rb.task, "robot {:?} task", ra.id);
    }
    assert_eq!(a.world().letters_placed, b.world().letters_placed);
    assert_eq!(a.world().requests.len(), b.world().requests.len());
}

#[test]
fn different_seeds_give_different_runs() {
    let ids = ["run_id", "seed", "scenario_hash"];
    let a = tables(&["duration=60", "seed=0"]);
    let b = tables(&["duration=60", "seed=1"]);
    // The configuration is the same, so the hash is the same ...
    let cell = |t: &DataFrame, c: &str| value(t, c, 0).unwrap();
    assert_eq!(
        cell(&a.runs, "scenario_hash"),
        cell(&b.runs, "scenario_hash")
    );
    assert_ne!(cell(&a.runs, "run_id"), cell(&b.runs, "run_id"));
    // ... but what happened differs, not just the id columns.
    assert!(
        !identical(&without(&a.runs, &ids), &without(&b.runs, &ids)),
        "seeds 0 and 1 gave the same run metrics"
    );
    assert!(
        !identical(&without(&a.robots, &ids), &without(&b.robots, &ids)),
        "seeds 0 and 1 gave the same robot metrics"
    );
}

#[test]
fn invariant_checks_and_cycle_log_do_not_change_the_run() {
    let s = scenario(&["duration=30", "seed=5"]);
    let a = run(&s);
    let mut b = broth::sim::Simulation::new(&s);
    b.core_mut().check_invariants(false);
    b.core_mut().keep_cycles(true);
    b.run(|_| {});
    let (ta, tb) = (run_tables(&a, 1.0).unwrap(), run_tables(&b, 1.0).unwrap());
    assert_same(&ta.runs, &tb.runs, "runs");
    assert_same(&ta.robots, &tb.robots, "robots");
    // The kept cycle log agrees with the metrics.
    let cycles = value(&ta.runs, "cycles", 0);
    assert!(
        matches!(cycles, Some(broth::output::Value::I64(n)) if n as usize == b.core().cycle_log().expect("the cycle log is kept").len()),
        "cycles column {cycles:?} vs {} logged cycles",
        b.core().cycle_log().expect("the cycle log is kept").len()
    );
}

fn cli_run(dir: &std::path::Path, seed: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(["run", "--seed", seed, "--set", "duration=20", "--out"])
        .arg(dir)
        .output()
        .expect("run broth");
    assert!(
        out.status.success(),
        "broth run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn cli_runs_with_the_same_seed_write_equal_parquet() {
    let wall = ["wall_seconds", "sim_seconds_per_wall_second"];
    let (d1, d2) = (TempDir::new("det1"), TempDir::new("det2"));
    cli_run(d1.path(), "11");
    cli_run(d2.path(), "11");
    for file in ["runs.parquet", "robots.parquet"] {
        let a = read_parquet(&d1.path().join(file)).expect("read first");
        let b = read_parquet(&d2.path().join(file)).expect("read second");
        assert!(a.height() > 0, "{file} is empty");
        assert_same(
            &without(&a, &wall),
            &without(&b, &wall),
            &format!("{file} differs between two runs of seed 11"),
        );
    }
    // The files hold what the library computes for the same scenario.
    let lib = tables(&["duration=20", "seed=11"]);
    let runs = read_parquet(&d1.path().join("runs.parquet")).unwrap();
    let robots = read_parquet(&d1.path().join("robots.parquet")).unwrap();
    assert_same(
        &without(&runs, &wall),
        &without(&lib.runs, &wall),
        "CLI runs.parquet differs from the library's runs table",
    );
    assert_same(
        &without(&robots, &wall),
        &without(&lib.robots, &wall),
        "CLI robots.parquet differs from the library's robots table",
    );
}

/// A world large enough that the decide phase runs on several threads: 2,000
/// robots on a layout of scale 100, for a few simulated seconds (long enough
/// for conflicts, collisions, pickups and replans). Warm-up 0, so every step
/// counts in the tables.
fn crowd() -> broth::scenario::Scenario {
    scenario(&[
        "world.scale=100",
        "world.robots=2000",
        "duration=3",
        "warmup=0",
        "seed=4",
    ])
}

/// The crowd's tables on `threads` threads: by `Simulation::run` (whose loop
/// runs inside the pool), or `stepped`, by calling `step` from this thread.
fn tables_on(threads: usize, stepped: bool) -> (RunTables, Vec<broth::sim::Cycle>, u64) {
    let mut sim = broth::sim::Simulation::new(&crowd());
    sim.core_mut().check_invariants(false);
    sim.core_mut().keep_cycles(true);
    sim.set_threads(threads).unwrap();
    assert_eq!(sim.threads(), threads);
    if stepped {
        while !sim.finished() {
            sim.step();
        }
    } else {
        sim.run(|_| {});
    }
    let log = sim
        .core()
        .cycle_log()
        .expect("the cycle log is kept")
        .to_vec();
    (
        run_tables(&sim, 1.0).unwrap(),
        log,
        sim.core().metrics().conflicts,
    )
}

/// The same tables, bit for bit, and the same cycle log, on 1, 2 and 4
/// threads (in the manner of rapier's thread-count determinism test), and
/// on 2 threads stepped from outside the pool.
#[test]
fn thread_count_does_not_change_a_bit() {
    let (one, log1, conflicts) = tables_on(1, false);
    assert!(
        conflicts > 100,
        "the crowd had too few conflicts to test anything: {conflicts}"
    );
    for (threads, stepped) in [(2, false), (4, false), (2, true)] {
        let (t, log, _) = tables_on(threads, stepped);
        assert_same(
            &one.runs,
            &t.runs,
            &format!("runs table differs on {threads} threads"),
        );
        assert_same(
            &one.robots,
            &t.robots,
            &format!("robots table differs on {threads} threads"),
        );
        assert_eq!(log.len(), log1.len(), "cycles on {threads} threads");
        for (a, b) in log1.iter().zip(&log) {
            assert_eq!(
                (
                    a.robot,
                    a.start.to_bits(),
                    a.end.to_bits(),
                    a.reward.to_bits()
                ),
                (
                    b.robot,
                    b.start.to_bits(),
                    b.end.to_bits(),
                    b.reward.to_bits()
                ),
                "a cycle differs on {threads} threads"
            );
        }
    }
}

/// `broth run` refuses zero threads, naming the flag.
#[test]
fn cli_refuses_zero_threads() {
    for (cmd, flag) in [("run", "--threads"), ("sweep", "--threads-per-run")] {
        let mut args = vec![cmd];
        if cmd == "sweep" {
            args.push("tests/data/regression.toml");
            args.extend(["--out", "target/never-written"]);
        }
        args.extend([flag, "0"]);
        let out = super::broth(&args);
        assert!(!out.status.success(), "broth {cmd} {flag} 0 succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("{flag} must be at least 1")),
            "broth {cmd} {flag} 0: {err}"
        );
    }
}

/// 200 robots on a layout of scale 10 (four chunks of the decide phase).
const CROWD_SETS: [&str; 8] = [
    "--set",
    "world.robots=200",
    "--set",
    "world.scale=10",
    "--set",
    "duration=5",
    "--set",
    "seed=2",
];

/// `broth run --threads 1` and `--threads 3` write the same tables.
#[test]
fn cli_thread_count_does_not_change_the_tables() {
    let wall = ["wall_seconds", "sim_seconds_per_wall_second"];
    let dirs = [TempDir::new("threads1"), TempDir::new("threads3")];
    for (d, threads) in dirs.iter().zip(["1", "3"]) {
        let mut args = vec!["run", "--threads", threads, "--cycles", "--out"];
        args.push(d.path().to_str().unwrap());
        args.extend(CROWD_SETS);
        let out = super::broth(&args);
        assert!(
            out.status.success(),
            "broth run --threads {threads}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for file in ["runs.parquet", "robots.parquet", "cycles.parquet"] {
        let a = read_parquet(&dirs[0].path().join(file)).expect("read --threads 1");
        let b = read_parquet(&dirs[1].path().join(file)).expect("read --threads 3");
        assert!(a.height() > 0, "{file} is empty");
        let cols: Vec<&str> = wall
            .iter()
            .copied()
            .filter(|c| a.column(c).is_ok())
            .collect();
        assert_same(
            &without(&a, &cols),
            &without(&b, &cols),
            &format!("{file} differs between --threads 1 and --threads 3"),
        );
    }
}

/// `broth sweep --threads-per-run 2` writes the same part files, byte for
/// byte, as one thread per run.
#[test]
fn sweep_threads_per_run_does_not_change_the_parts() {
    let tmp = TempDir::new("sweep-threads");
    let file = tmp.path().join("crowd.toml");
    std::fs::write(
        &file,
        "name = \"crowd\"\nduration = 3.0\nseeds = 2\n[world]\nrobots = 200\nscale = 10\n",
    )
    .unwrap();
    let parts = |threads: &str| {
        let out = tmp.path().join(format!("t{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_broth"))
            .args(["sweep", file.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--jobs", "1", "--threads-per-run", threads])
            .output()
            .expect("run broth sweep");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut files = Vec::new();
        for t in [Table::Runs, Table::Robots] {
            for p in broth::output::dataset::part_files(&out, t).unwrap() {
                let rel = p.strip_prefix(&out).unwrap().to_path_buf();
                files.push((rel, std::fs::read(&p).unwrap()));
            }
        }
        files
    };
    let (one, two) = (parts("1"), parts("2"));
    assert_eq!(
        one.len(),
        4,
        "2 runs, 2 tables: {one:?}",
        one = one.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((p, a), (q, b)) in one.iter().zip(&two) {
        assert_eq!(p, q, "the same part files");
        assert!(a == b, "{} differs on two threads per run", p.display());
    }
}
