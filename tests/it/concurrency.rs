//! Issue 26 through the `broth` binary: several processes on one output
//! folder at once (folder locks), kill -9 at random moments during
//! `run --out --force` (one atomic swap), and bytes damaged after writing
//! (digests).

use super::{TempDir, broth};
use broth::output::Table;
use broth::output::dataset::part_files;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const SWEEP: &str = r#"
name = "concurrency"
duration = 5.0
seeds = 2
[world]
robots = 8
[avoidance]
actions = ["best_evade:0.02", "best_evade:2.0"]
[sweep]
"avoidance.selector" = ["fixed:0", "population_mix:0.5"]
"#;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Starts `broth args…` without waiting for it.
fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(args)
        .current_dir(super::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start broth")
}

/// Starts every command at once and waits for all of them.
fn all_at_once(commands: &[Vec<String>]) -> Vec<Output> {
    let children: Vec<Child> = commands
        .iter()
        .map(|c| spawn(&c.iter().map(String::as_str).collect::<Vec<_>>()))
        .collect();
    children
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect()
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// A scenario file in a fresh temp dir.
fn setup(tag: &str) -> (TempDir, PathBuf) {
    let tmp = TempDir::new(tag);
    let file = tmp.path().join("sweep.toml");
    std::fs::write(&file, SWEEP).unwrap();
    (tmp, file)
}

/// `broth sweep` of `file` into `out` with `extra` arguments, to its end.
fn sweep(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let args = sweep_args(file, out, extra);
    broth(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn sweep_args(file: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = args(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ]);
    a.extend(args(extra));
    a
}

/// (relative path, bytes) of every part file of a table.
fn parts(dir: &Path, table: Table) -> Vec<(PathBuf, Vec<u8>)> {
    part_files(dir, table)
        .unwrap()
        .into_iter()
        .map(|p| {
            (
                p.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

#[test]
fn sweeps_of_different_plans_started_together_do_not_mix() {
    for attempt in 0..4 {
        let (tmp, file) = setup("plans-together");
        let out = tmp.path().join("out");
        let outs = all_at_once(&[
            sweep_args(&file, &out, &[]),
            sweep_args(&file, &out, &["--set", "duration=6"]),
        ]);
        let ok: Vec<&Output> = outs.iter().filter(|o| o.status.success()).collect();
        let refused: Vec<&Output> = outs.iter().filter(|o| !o.status.success()).collect();
        assert_eq!(
            (ok.len(), refused.len()),
            (1, 1),
            "attempt {attempt}: one goes ahead, one is refused: {:?}",
            outs.iter().map(stderr).collect::<Vec<_>>()
        );
        assert_eq!(refused[0].status.code(), Some(2), "{}", stderr(refused[0]));
        assert!(
            stderr(refused[0]).contains("holds a different sweep"),
            "{}",
            stderr(refused[0])
        );
        // The folder holds the four runs of one plan, every one of them whole.
        assert_eq!(parts(&out, Table::Runs).len(), 4, "attempt {attempt}");
        let st = broth(&["status", out.to_str().unwrap()]);
        assert!(st.status.success(), "{}", stderr(&st));
        assert!(
            stdout(&st).contains("complete: 4 of 4 runs"),
            "{}",
            stdout(&st)
        );
    }
}

#[test]
fn sweeps_of_one_plan_share_a_folder() {
    let (tmp, file) = setup("one-plan");
    let whole = tmp.path().join("whole");
    let o = sweep(&file, &whole, &["--cycles"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A Slurm array's tasks start at the same moment; two more repeat the whole plan.
    let out = tmp.path().join("out");
    let outs = all_at_once(&[
        sweep_args(&file, &out, &["--cycles", "--shard", "0/3"]),
        sweep_args(&file, &out, &["--cycles", "--shard", "1/3"]),
        sweep_args(&file, &out, &["--cycles", "--shard", "2/3"]),
        sweep_args(&file, &out, &["--cycles"]),
        sweep_args(&file, &out, &["--cycles"]),
    ]);
    for o in &outs {
        assert!(o.status.success(), "{}", stderr(o));
    }
    let st = broth(&["status", out.to_str().unwrap()]);
    assert!(
        stdout(&st).contains("complete: 4 of 4 runs"),
        "{}",
        stdout(&st)
    );
    for t in [Table::Runs, Table::Robots, Table::Cycles] {
        assert_eq!(parts(&out, t), parts(&whole, t), "{t}");
    }
    assert_eq!(
        manifest(&out)["extra"]["plan"],
        manifest(&whole)["extra"]["plan"]
    );
    assert!(manifest(&out)["extra"]["plan"]["hash"].is_string());
    assert_eq!(
        manifest(&out)["extra"]["tables"],
        manifest(&whole)["extra"]["tables"]
    );
}

#[test]
fn a_run_and_a_sweep_at_once_keep_apart() {
    for attempt in 0..3 {
        let (tmp, file) = setup("run-and-sweep");
        let out = tmp.path().join("out");
        let d = out.to_str().unwrap();
        let outs = all_at_once(&[
            args(&["run", "--set", "duration=5", "--out", d]),
            sweep_args(&file, &out, &[]),
        ]);
        let ok = outs.iter().filter(|o| o.status.success()).count();
        let errs: Vec<String> = outs.iter().map(stderr).collect();
        assert_eq!(ok, 1, "attempt {attempt}: {errs:?}");
        for o in outs.iter().filter(|o| !o.status.success()) {
            assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        }
        let m = manifest(&out);
        match m["extra"]["kind"].as_str() {
            Some("run") => {
                assert!(!out.join("runs").exists(), "attempt {attempt}: {errs:?}");
                assert!(outs[0].status.success());
            }
            Some("sweep") => {
                assert!(!out.join("runs.parquet").exists(), "attempt {attempt}");
                assert!(outs[1].status.success());
            }
            other => panic!("attempt {attempt}: kind {other:?}"),
        }
        let st = broth(&["status", d]);
        assert!(st.status.success(), "attempt {attempt}: {}", stderr(&st));
    }
}

/// Whether some process holds the folder lock of `dir` (the test tries to take it).
fn lock_held(dir: &Path) -> bool {
    let Ok(f) = std::fs::File::open(dir.join(broth::output::LOCK_FILE)) else {
        return false;
    };
    matches!(f.try_lock_shared(), Err(std::fs::TryLockError::WouldBlock))
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused_at_once() {
    let tmp = TempDir::new("busy-run");
    let out = tmp.path().join("out");
    let d = out.to_str().unwrap();
    let first = spawn(&["run", "--seed", "1", "--set", "duration=120", "--out", d]);
    let started = Instant::now();
    while !lock_held(&out) && started.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = broth(&["run", "--seed", "2", "--set", "duration=5", "--out", d]);
    let err = stderr(&second);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains("is in use by another broth: broth run --out (process"),
        "{err}"
    );
    assert!(stdout(&second).is_empty(), "refused before simulating");
    let sweep = broth(&[
        "sweep",
        "scenarios/default.toml",
        "--set",
        "duration=5",
        "--out",
        d,
    ]);
    assert_eq!(sweep.status.code(), Some(2), "{}", stderr(&sweep));
    assert!(
        stderr(&sweep).contains("in use by another broth"),
        "{}",
        stderr(&sweep)
    );
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success(), "{}", stderr(&first));
    assert_eq!(manifest(&out)["seeds"], serde_json::json!([1]));
    // Two started at the same moment: one writes, the other is refused.
    let again = tmp.path().join("again");
    let a = again.to_str().unwrap();
    let outs = all_at_once(&[
        args(&["run", "--seed", "1", "--set", "duration=5", "--out", a]),
        args(&["run", "--seed", "2", "--set", "duration=5", "--out", a]),
    ]);
    assert_eq!(outs.iter().filter(|o| o.status.success()).count(), 1);
    let winner = if outs[0].status.success() { 1 } else { 2 };
    assert_eq!(manifest(&again)["seeds"], serde_json::json!([winner]));
    let st = broth(&["status", a]);
    assert!(st.status.success(), "{}", stderr(&st));
}

/// The bytes of a run folder's tables that do not depend on the clock.
fn set_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    ["robots.parquet", "cycles.parquet", "series.parquet"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                std::fs::read(dir.join(n)).unwrap_or_default(),
            )
        })
        .collect()
}

#[test]
fn kill_during_run_force_leaves_one_whole_set() {
    let tmp = TempDir::new("kill");
    let run = |seed: &str, dir: &Path| {
        args(&[
            "run",
            "--seed",
            seed,
            "--set",
            "duration=5",
            "--cycles",
            "--series",
            "1",
            "--force",
            "--out",
            dir.to_str().unwrap(),
        ])
    };
    // The sets of both seeds written whole, and how long a run takes.
    let mut reference = Vec::new();
    let mut took = Duration::ZERO;
    for seed in ["1", "2"] {
        let dir = tmp.path().join(format!("ref{seed}"));
        let clock = Instant::now();
        let o = all_at_once(&[run(seed, &dir)]).remove(0);
        took = took.max(clock.elapsed());
        assert!(o.status.success(), "{}", stderr(&o));
        reference.push(set_bytes(&dir));
    }
    let out = tmp.path().join("out");
    let o = all_at_once(&[run("1", &out)]).remove(0);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut current = 1u64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let (mut old_kept, mut new_whole, mut mid_commit) = (0, 0, 0);
    for i in 0..40 {
        let next = 3 - current;
        let mut child = spawn(
            &run(&next.to_string(), &out)
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
        );
        // Half the kills anywhere in the run, half near its end, where the set is written.
        let at = if i % 2 == 0 {
            took.mul_f64(rng.random_range(0.0..1.1))
        } else {
            took.mul_f64(rng.random_range(0.75..1.05))
        };
        std::thread::sleep(at);
        let _ = child.kill();
        let _ = child.wait();
        // The next broth to open the folder sees one whole set: the old one or the new one.
        mid_commit += usize::from(out.join(broth::output::COMMIT_DIR).exists());
        let st = broth(&["status", out.to_str().unwrap()]);
        assert!(
            st.status.success(),
            "kill {i} after {at:?}: {}",
            stderr(&st)
        );
        assert!(!out.join(broth::output::COMMIT_DIR).exists());
        let m = manifest(&out);
        let seed = m["seeds"][0].as_u64().unwrap();
        assert!(seed == current || seed == next, "kill {i}: seed {seed}");
        assert_eq!(
            set_bytes(&out),
            reference[seed as usize - 1],
            "kill {i} after {at:?}: the tables of seed {seed}"
        );
        let runs = broth::output::read_parquet(&out.join("runs.parquet")).unwrap();
        assert_eq!(
            broth::output::frame::values(&runs, "seed").unwrap(),
            [broth::output::Value::U64(seed)],
            "kill {i}: runs.parquet of the same set"
        );
        if seed == current {
            old_kept += 1;
        } else {
            new_whole += 1;
        }
        current = seed;
    }
    eprintln!(
        "40 kills: {old_kept} left the old set, {new_whole} the new one ({mid_commit} in the middle of moving it in, finished by the next broth)"
    );
}

/// Flips one byte in the middle of `path` (inside its data pages, not its footer).
fn flip_middle(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    let i = bytes.len() / 3;
    bytes[i] ^= 0x55;
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn damaged_data_pages_are_caught_and_left_out() {
    let (tmp, file) = setup("data-pages");
    let out = tmp.path().join("out");
    let d = out.to_str().unwrap();
    let o = sweep(&file, &out, &["--cycles"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good: Vec<_> = [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .map(|t| parts(&out, t))
        .collect();
    flip_middle(&part_files(&out, Table::Runs).unwrap()[0]);
    flip_middle(&part_files(&out, Table::Cycles).unwrap()[3]);
    let st = broth(&["status", d]);
    assert_eq!(st.status.code(), Some(1), "{}", stdout(&st));
    let err = stderr(&st);
    assert!(err.contains("2 damaged"), "{err}");
    assert!(err.contains("does not match its recorded digest"), "{err}");
    // summarize and plot leave the damaged runs out, say so, and go on.
    let o = broth(&[
        "summarize",
        d,
        "--metric",
        "letters_placed",
        "--format",
        "csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("summarising the 2 finished runs only"),
        "{}",
        stderr(&o)
    );
    let svg = tmp.path().join("p.svg");
    let o = broth(&[
        "plot",
        d,
        "--x",
        "avoidance.selector",
        "--y",
        "letters_placed",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("2 damaged"), "{}", stderr(&o));
    // A resume runs exactly the damaged runs again and restores the bits.
    let o = sweep(&file, &out, &["--cycles"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("ran 2 (2 of them damaged before)"),
        "{}",
        stderr(&o)
    );
    let now: Vec<_> = [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .map(|t| parts(&out, t))
        .collect();
    assert_eq!(now, good);

    // A run folder: status and plot check its files against the manifest's digests.
    let single = tmp.path().join("single");
    let s = single.to_str().unwrap();
    let o = broth(&["run", "--set", "duration=5", "--out", s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let st = broth(&["status", s]);
    assert!(st.status.success(), "{}", stderr(&st));
    assert!(
        stdout(&st).contains("files match their digests"),
        "{}",
        stdout(&st)
    );
    flip_middle(&single.join("robots.parquet"));
    let st = broth(&["status", s]);
    assert_eq!(st.status.code(), Some(1), "{}", stderr(&st));
    assert!(
        stderr(&st).contains("robots.parquet does not match"),
        "{}",
        stderr(&st)
    );
    let o = broth(&[
        "plot",
        s,
        "--x",
        "seed",
        "--y",
        "letters_placed",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("damaged"), "{}", stderr(&o));
}

#[test]
fn folder_messages_say_what_the_folder_is() {
    let (tmp, file) = setup("messages");
    let single = tmp.path().join("single");
    let s = single.to_str().unwrap();
    let o = broth(&["run", "--set", "duration=5", "--out", s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = broth(&["summarize", s]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds a single run (broth run --out), not a sweep")
            && !stderr(&o).contains("Some("),
        "{}",
        stderr(&o)
    );
    // A sweep folder whose manifest is damaged is not taken for one without a manifest.
    let out = tmp.path().join("out");
    let args = sweep_args(&file, &out, &[]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = broth(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(out.join("manifest.json"), b"{ not json").unwrap();
    let o = broth(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has a manifest.json that cannot be read")
            && !stderr(&o).contains("no manifest.json"),
        "{}",
        stderr(&o)
    );
}
