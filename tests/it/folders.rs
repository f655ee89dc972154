//! Data that cannot be lost or mixed, through the `broth` binary: a sweep
//! folder belongs to one plan, parts count only when they read back whole,
//! `summarize` reports what is missing, a run's result set is swapped in
//! whole, and run and sweep folders keep apart.

use super::{TempDir, broth};
use broth::output::Table;
use broth::output::dataset::part_files;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const SWEEP: &str = r#"
name = "folders"
duration = 20.0
seeds = 2
[world]
robots = 8
[avoidance]
actions = ["best_evade:0.02", "best_evade:2.0"]
[sweep]
"avoidance.selector" = ["fixed:0", "population_mix:0.5"]
"#;

/// A scenario file and an output folder in a fresh temp dir.
fn setup(tag: &str) -> (TempDir, PathBuf, PathBuf) {
    let tmp = TempDir::new(tag);
    let file = tmp.path().join("sweep.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = tmp.path().join("out");
    (tmp, file, out)
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ];
    args.extend_from_slice(extra);
    broth(&args)
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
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

/// The `n` of the summary rows of `letters_placed`, as text.
fn summary_ns(dir: &Path) -> (Vec<String>, String) {
    let o = broth(&[
        "summarize",
        dir.to_str().unwrap(),
        "--metric",
        "letters_placed",
        "--format",
        "csv",
    ]);
    ok(&o);
    let ns = stdout(&o)
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().to_string())
        .collect();
    (ns, stderr(&o))
}

#[test]
fn a_sweep_folder_refuses_a_different_plan() {
    let (_tmp, file, out) = setup("plan-refused");
    ok(&sweep(&file, &out, &[]));
    let before = parts(&out, Table::Runs);
    assert_eq!(before.len(), 4);
    let o = sweep(&file, &out, &["--set", "duration=30"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("duration = 20.0 → 30.0") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(parts(&out, Table::Runs), before, "nothing written");
    // Also a different set of swept keys.
    let o = sweep(&file, &out, &["--set", "sweep.\"world.robots\"=[8, 12]"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("swept keys"), "{}", stderr(&o));
    // --force starts over with the new plan: only its runs remain.
    ok(&sweep(&file, &out, &["--set", "duration=30", "--force"]));
    assert_eq!(parts(&out, Table::Runs).len(), 4);
    let (ns, _) = summary_ns(&out);
    assert_eq!(ns, ["2", "2"]);
}

#[test]
fn the_same_plan_extends_and_says_so() {
    let (_tmp, file, out) = setup("plan-extend");
    ok(&sweep(&file, &out, &[]));
    let o = sweep(&file, &out, &["--set", "seeds=3"]);
    ok(&o);
    assert!(
        stderr(&o).contains("extending the sweep") && stderr(&o).contains("0..2 → 0..3"),
        "{}",
        stderr(&o)
    );
    let o = sweep(
        &file,
        &out,
        &[
            "--set",
            "sweep.\"avoidance.selector\"=[\"random\"]",
            "--set",
            "seeds=3",
        ],
    );
    ok(&o);
    assert!(
        stderr(&o).contains("avoidance.selector + [\"random\"]"),
        "{}",
        stderr(&o)
    );
    // The manifest describes all of it, so summarize sees every run and no stray ones.
    let (ns, err) = summary_ns(&out);
    assert_eq!(ns, ["3", "3", "3"]);
    assert!(err.is_empty(), "{err}");
    let st = broth(&["status", out.to_str().unwrap()]);
    ok(&st);
    assert!(
        stdout(&st).contains("complete: 9 of 9 runs"),
        "{}",
        stdout(&st)
    );
}

#[test]
fn cycles_added_to_a_finished_sweep_are_written() {
    let (_tmp, file, out) = setup("add-cycles");
    ok(&sweep(&file, &out, &[]));
    let runs = parts(&out, Table::Runs);
    let o = sweep(&file, &out, &["--cycles"]);
    ok(&o);
    assert!(stderr(&o).contains("adding cycles"), "{}", stderr(&o));
    assert_eq!(parts(&out, Table::Cycles).len(), 4, "{}", stderr(&o));
    assert_eq!(parts(&out, Table::Runs), runs, "the same rows, bit for bit");
    // The folder keeps its cycles: a later sweep without --cycles still writes them.
    let o = sweep(&file, &out, &["--set", "seeds=3"]);
    ok(&o);
    assert!(stderr(&o).contains("holds cycles parts"), "{}", stderr(&o));
    assert_eq!(parts(&out, Table::Cycles).len(), 6);
    // The same folder written in one go is the same, part for part.
    let (_t2, file2, whole) = setup("add-cycles-whole");
    ok(&sweep(&file2, &whole, &["--cycles", "--set", "seeds=3"]));
    for t in [Table::Runs, Table::Robots, Table::Cycles] {
        assert_eq!(parts(&out, t), parts(&whole, t), "{t}");
    }
}

#[test]
fn damaged_parts_are_reported_and_run_again() {
    let (_tmp, file, out) = setup("damaged");
    ok(&sweep(&file, &out, &["--cycles"]));
    let good: Vec<_> = [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .map(|t| parts(&out, t))
        .collect();
    let runs = part_files(&out, Table::Runs).unwrap();
    let robots = part_files(&out, Table::Robots).unwrap();
    let cycles = part_files(&out, Table::Cycles).unwrap();
    let len = std::fs::metadata(&runs[0]).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&runs[0])
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    std::fs::write(&runs[1], b"").unwrap();
    let len = std::fs::metadata(&robots[2]).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&robots[2])
        .unwrap()
        .set_len(len - 10)
        .unwrap();
    // A part of another run under this run's name.
    std::fs::copy(&cycles[0], &cycles[3]).unwrap();

    // summarize reports the damage instead of pooling silently: here nothing is left to pool.
    let o = broth(&["summarize", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("0 of 4 planned runs finished, 0 missing, 4 damaged"),
        "{err}"
    );
    assert!(
        err.contains("must end with PAR1") && err.contains("holds rows of run"),
        "{err}"
    );
    let st = broth(&["status", out.to_str().unwrap(), "--shards", "2"]);
    assert_eq!(st.status.code(), Some(1), "{}", stderr(&st));

    let o = sweep(&file, &out, &["--cycles"]);
    ok(&o);
    let err = stderr(&o);
    assert_eq!(err.matches("damaged part, run again").count(), 4, "{err}");
    assert!(err.contains("ran 4 (4 of them damaged before)"), "{err}");
    let now: Vec<_> = [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .map(|t| parts(&out, t))
        .collect();
    assert_eq!(now, good, "the rerun restores the same bits");
}

#[test]
fn summarize_reports_missing_runs_and_stray_parts() {
    let (_tmp, file, out) = setup("missing");
    ok(&sweep(&file, &out, &[]));
    let runs = part_files(&out, Table::Runs).unwrap();
    std::fs::remove_file(&runs[0]).unwrap();
    // A part no run of the plan has (say, copied in from another sweep).
    std::fs::copy(
        &runs[1],
        runs[1].with_file_name("part-0123456789abcdef.parquet"),
    )
    .unwrap();
    let (ns, err) = summary_ns(&out);
    assert_eq!(ns, ["1", "2"], "{err}");
    assert!(
        err.contains("3 of 4 planned runs finished, 1 missing, 0 damaged"),
        "{err}"
    );
    assert!(
        err.contains("1 part files") && err.contains("left out"),
        "{err}"
    );
    // plot, too, draws the finished planned runs only, and says so.
    let svg = out.with_file_name("plot.svg");
    let o = broth(&[
        "plot",
        out.to_str().unwrap(),
        "--x",
        "avoidance.selector",
        "--y",
        "letters_placed",
        "--out",
        svg.to_str().unwrap(),
    ]);
    ok(&o);
    assert!(
        stderr(&o).contains("3 of 4 planned runs finished") && stderr(&o).contains("(3 runs,"),
        "{}",
        stderr(&o)
    );
    let st = broth(&["status", out.to_str().unwrap(), "--shards", "3"]);
    assert_eq!(st.status.code(), Some(1));
    assert!(
        stdout(&st).contains("shards of 3 to run again: "),
        "{}",
        stdout(&st)
    );
}

#[test]
fn run_and_sweep_folders_keep_apart() {
    let (_tmp, file, out) = setup("apart");
    let run_dir = out.with_file_name("run");
    ok(&broth(&[
        "run",
        "--set",
        "duration=5",
        "--out",
        run_dir.to_str().unwrap(),
    ]));
    let o = sweep(&file, &run_dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("results of a single run"),
        "{}",
        stderr(&o)
    );
    assert!(!run_dir.join("runs").exists());
    ok(&sweep(&file, &out, &[]));
    let o = broth(&["run", "--set", "duration=5", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("a sweep dataset"), "{}", stderr(&o));
    assert_eq!(parts(&out, Table::Runs).len(), 4);
}

#[test]
fn force_replaces_the_whole_result_set() {
    let tmp = TempDir::new("force-set");
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    ok(&broth(&[
        "run",
        "--set",
        "duration=5",
        "--cycles",
        "--out",
        d,
    ]));
    assert!(dir.join("cycles.parquet").exists());
    std::fs::write(dir.join("notes.txt"), b"mine").unwrap();
    ok(&broth(&[
        "run",
        "--set",
        "duration=6",
        "--force",
        "--out",
        d,
    ]));
    assert!(
        !dir.join("cycles.parquet").exists(),
        "the old run's cycles went with it"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        m["files"],
        serde_json::json!(["robots.parquet", "runs.parquet", "manifest.json"])
    );
    let runs = broth::output::read_parquet(&dir.join("runs.parquet")).unwrap();
    assert_eq!(
        broth::output::frame::values(&runs, "duration").unwrap(),
        [broth::output::Value::F64(6.0)]
    );
    assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"mine");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ".broth-gate",
            ".broth-lock",
            "manifest.json",
            "notes.txt",
            "robots.parquet",
            "runs.parquet"
        ]
    );
}

/// The pid of a process that has exited.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap_or_default()
        .trim()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '.' || *c == '_')
        .collect()
}

#[test]
fn leftovers_of_interrupted_writes_are_cleaned() {
    if !Path::new("/proc/self").exists() {
        return super::require::missing(
            "PROC",
            "leftovers are recognised by their process id through /proc, which this system lacks",
        );
    }
    let tmp = TempDir::new("leftovers");
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    ok(&broth(&["run", "--set", "duration=5", "--out", d]));
    let (host, pid) = (hostname(), dead_pid());
    let tmp_file = dir.join(format!(".runs.parquet.tmp-{host}-{pid}-0"));
    let staging = dir.join(format!(".broth-staging-{host}-{pid}-3"));
    std::fs::write(&tmp_file, vec![7u8; 3 << 20]).unwrap();
    std::fs::create_dir(&staging).unwrap();
    std::fs::write(staging.join("robots.parquet"), vec![7u8; 3 << 20]).unwrap();
    // Another machine's, or a live process's, are left alone.
    let other = dir.join(format!(".runs.parquet.tmp-elsewhere-{pid}-0"));
    let live = dir.join(format!(".runs.parquet.tmp-{host}-{}-0", std::process::id()));
    std::fs::write(&other, b"x").unwrap();
    std::fs::write(&live, b"x").unwrap();
    ok(&broth(&[
        "run",
        "--set",
        "duration=5",
        "--force",
        "--out",
        d,
    ]));
    assert!(!tmp_file.exists() && !staging.exists());
    assert!(other.exists() && live.exists());

    // In a sweep folder, deep in the dataset too.
    let (_t, file, out) = setup("leftovers-sweep");
    ok(&sweep(&file, &out, &[]));
    let part = &part_files(&out, Table::Robots).unwrap()[0];
    let stale = part.with_file_name(format!(
        ".{}.tmp-{host}-{pid}-9",
        part.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&stale, b"half").unwrap();
    ok(&sweep(&file, &out, &[]));
    assert!(!stale.exists());
}

#[test]
fn an_unusable_out_is_found_before_simulating() {
    let tmp = TempDir::new("unusable");
    let file = tmp.path().join("plain");
    std::fs::write(&file, b"").unwrap();
    let under_file = file.join("out");
    let o = broth(&["run", "--out", under_file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stdout(&o).is_empty(), "simulated first: {}", stdout(&o));
    let err = stderr(&o);
    assert_eq!(
        err.matches("Not a directory").count(),
        1,
        "the OS cause once: {err}"
    );
    // Pictures too: the run is not simulated for a file that cannot be written.
    for (cmd, name) in [("replay", "r.html"), ("snapshot", "s.svg")] {
        let target = file.join(name);
        let mut args = vec![
            cmd,
            "--set",
            "duration=600",
            "--out",
            target.to_str().unwrap(),
        ];
        if cmd == "snapshot" {
            args.extend(["--at", "600"]);
        }
        let o = broth(&args);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("cannot write there"),
            "{cmd}: {}",
            stderr(&o)
        );
    }
    // A dangling symbolic link is named as one.
    #[cfg(unix)]
    {
        let link = tmp.path().join("link");
        std::os::unix::fs::symlink(tmp.path().join("gone"), &link).unwrap();
        let o = broth(&["run", "--out", link.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            stderr(&o).contains("symbolic link") && !stderr(&o).contains("File exists"),
            "{}",
            stderr(&o)
        );
        assert!(stdout(&o).is_empty());
    }
    // A read-only folder (meaningful when not root, who may write anyway).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = tmp.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        if std::fs::write(ro.join("probe"), b"").is_err() {
            let o = broth(&["run", "--out", ro.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            assert!(stdout(&o).is_empty());
        } else {
            eprintln!(
                "note: running as root, a read-only folder is writable; checked through a file instead"
            );
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

/// A small tmpfs mounted for the test, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_leaves_the_previous_set_whole() {
    let tmp = TempDir::new("disk-full");
    let Some(fs) = Tmpfs::mount(&tmp.path().join("small"), "4m") else {
        return super::require::missing(
            "TMPFS",
            "a full disk is made with a small tmpfs, which needs root and `mount -t tmpfs`",
        );
    };
    let dir = fs.0.join("run");
    let d = dir.to_str().unwrap();
    ok(&broth(&["run", "--set", "duration=5", "--out", d]));
    let before: Vec<(String, Vec<u8>)> = ["runs.parquet", "robots.parquet", "manifest.json"]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(dir.join(n)).unwrap()))
        .collect();
    // Fill the disk, leaving a little room: none, enough for the staging
    // folder, enough for part of a table. Each attempt must fail cleanly.
    let filler = fs.0.join("filler");
    let mut f = std::fs::File::create(&filler).unwrap();
    let chunk = vec![0u8; 4096];
    use std::io::Write;
    while f.write_all(&chunk).is_ok() {}
    let _ = f.sync_all();
    drop(f);
    let full = std::fs::metadata(&filler).unwrap().len();
    for slack in [0, 4096, 8192, 16384, 32768] {
        std::fs::OpenOptions::new()
            .write(true)
            .open(&filler)
            .unwrap()
            .set_len(full - slack)
            .unwrap();
        let o = broth(&[
            "run",
            "--set",
            "duration=60",
            "--cycles",
            "--force",
            "--out",
            d,
        ]);
        let err = stderr(&o);
        assert!(
            matches!(o.status.code(), Some(1 | 2)),
            "slack {slack}: {err}"
        );
        assert_eq!(
            err.matches("No space left on device").count(),
            1,
            "slack {slack}: once: {err}"
        );
        assert!(!err.contains("thrift"), "slack {slack}: {err}");
        for (n, bytes) in &before {
            assert_eq!(
                &std::fs::read(dir.join(n)).unwrap(),
                bytes,
                "slack {slack}: {n} changed"
            );
        }
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names.len(),
            5,
            "slack {slack}: no half-written leftovers (the set and the two lock files): {names:?}"
        );
    }
    drop(fs);
}
