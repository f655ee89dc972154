//! The cluster paths of `docs/cluster.md`, for real: the Slurm job-array
//! script submitted to a running cluster, and the GNU parallel script, each
//! writing one small sweep as shards into one folder, give the same part
//! files, bit for bit, as the same sweep run whole.
//!
//! Without `sbatch` and a responding cluster (or without `parallel`) a test
//! skips with a `SKIPPED` line on the terminal (`super::require`), so that `cargo test` works on any machine. CI
//! starts a single-node cluster (`scripts/ci_slurm.sh`) and sets
//! `BROTH_REQUIRE_SLURM=1` and `BROTH_REQUIRE_PARALLEL=1`: then a missing or
//! failed cluster fails the test, saying why.

use super::{TempDir, root};
use broth::output::Table;
use broth::output::dataset::part_files;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SWEEP: &str = r#"
name = "cluster"
duration = 10.0
seeds = 3
[world]
robots = 8
[avoidance]
actions = ["best_evade:0.02", "best_evade:2.0"]
selector = "population_mix:0.5"
[sweep]
"world.robots" = [8, 12]
"#;

/// Says why the test cannot run: a failure when `BROTH_REQUIRE_{name}=1`, else a visible notice.
fn unavailable(name: &str, why: &str) {
    super::require::missing(
        name,
        &format!("{why} (see scripts/ci_slurm.sh and .ci/run)"),
    );
}

fn works(cmd: &str, args: &[&str]) -> Result<String, String> {
    match Command::new(cmd).args(args).output() {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).into_owned()),
        Ok(o) => Err(format!(
            "`{cmd} {}` failed ({}): {}",
            args.join(" "),
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Err(format!("`{cmd}` cannot be run: {e}")),
    }
}

/// (relative path, bytes) of every part of every table of a sweep folder.
fn dataset(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    [Table::Runs, Table::Robots, Table::Cycles]
        .into_iter()
        .flat_map(|t| part_files(dir, t).unwrap())
        .map(|p| {
            (
                p.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

/// The sweep run whole, with `broth sweep`.
fn whole(tmp: &Path, file: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let out = tmp.join("whole");
    let o = Command::new(env!("CARGO_BIN_EXE_broth"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
            "--cycles",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = dataset(&out);
    assert_eq!(d.len(), 3 * 6, "6 runs, 3 tables");
    d
}

/// Asserts that `dir` holds the whole sweep's parts and that `broth status` finds it complete.
fn same_as_whole(tmp: &Path, file: &Path, dir: &Path, how: &str) {
    let got = dataset(dir);
    let want = whole(tmp, file);
    let names = |d: &[(PathBuf, Vec<u8>)]| d.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want), "{how}: the same part files");
    for ((p, a), (_, b)) in got.iter().zip(&want) {
        assert!(
            a == b,
            "{how}: {} differs from the whole sweep's",
            p.display()
        );
    }
    let st = Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(["status", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{how}: {}",
        String::from_utf8_lossy(&st.stderr)
    );
}

/// Runs `cmd`, killing it if it is still running after `limit` (a cluster
/// that never schedules the job would otherwise hang the test suite).
fn run_bounded(mut cmd: Command, limit: Duration) -> Result<std::process::Output, String> {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    let start = Instant::now();
    loop {
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            return child.wait_with_output().map_err(|e| e.to_string());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{cmd:?} still running after {} s", limit.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn a_slurm_job_array_gives_the_rows_of_the_whole_sweep() {
    const VAR: &str = "SLURM";
    if let Err(why) = works("sbatch", &["--version"]) {
        return unavailable(VAR, &format!("no Slurm here: {why}"));
    }
    match works("sinfo", &["-h", "-o", "%T"]) {
        Ok(states)
            if states
                .lines()
                .any(|s| ["idle", "mixed", "allocated"].contains(&s.trim())) => {}
        Ok(states) => {
            return unavailable(
                VAR,
                &format!(
                    "the Slurm cluster has no usable node (states: {:?})",
                    states.trim()
                ),
            );
        }
        Err(why) => return unavailable(VAR, &format!("the Slurm cluster does not answer: {why}")),
    }
    let tmp = TempDir::new("slurm");
    let file = tmp.path().join("cluster.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = tmp.path().join("shared");
    // The script as docs/cluster.md submits it; the command line overrides the
    // #SBATCH lines that do not fit a small machine (8 CPUs, 4 GB per task).
    let mut cmd = Command::new("sbatch");
    cmd.current_dir(root())
        .args(["--wait", "--cpus-per-task=1", "--mem=200M", "--time=10"])
        .arg(format!("--output={}/slurm-%A_%a.log", tmp.path().display()))
        .arg("scripts/slurm_sweep.sh")
        .arg("--cycles")
        .env("SCENARIO", &file)
        .env("OUT", &out)
        .env("BROTH", env!("CARGO_BIN_EXE_broth"));
    let o = match run_bounded(cmd, Duration::from_secs(900)) {
        Ok(o) => o,
        Err(why) => {
            let q = works("squeue", &[]).unwrap_or_else(|e| e);
            panic!("the job array did not finish: {why}; squeue: {q}");
        }
    };
    let logs: String = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect();
    assert!(
        o.status.success(),
        "sbatch --wait failed ({}): {}\n{}\ntask logs:\n{logs}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        logs.matches("broth sweep").count(),
        16,
        "16 array tasks ran:\n{logs}"
    );
    same_as_whole(tmp.path(), &file, &out, "slurm job array");
}

#[test]
fn gnu_parallel_shards_give_the_rows_of_the_whole_sweep() {
    const VAR: &str = "PARALLEL";
    if let Err(why) = works("parallel", &["--version"]) {
        return unavailable(VAR, &format!("no GNU parallel here: {why}"));
    }
    let tmp = TempDir::new("parallel");
    let file = tmp.path().join("cluster.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = tmp.path().join("shared");
    let mut cmd = Command::new("bash");
    cmd.current_dir(root())
        .arg("scripts/parallel_sweep.sh")
        .arg(&file)
        .arg(&out)
        .arg("--cycles")
        .env("HOSTS", ":,:")
        .env("SHARDS", "4")
        .env("JOBS", "1")
        .env("BROTH", env!("CARGO_BIN_EXE_broth"))
        .stdin(Stdio::null());
    let o = run_bounded(cmd, Duration::from_secs(600)).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        o.status.success(),
        "parallel_sweep.sh failed ({}): {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    same_as_whole(tmp.path(), &file, &out, "GNU parallel");
}
