//! Integration tests of broth, one module per concern, plus the helpers they
//! share (scenarios, whole runs, temporary folders).
//!
//! * `decisions` — the decision point: outside answers, one code path, bad answers.
//! * `determinism` — same scenario and seed → identical tables; other seeds differ.
//! * `invariants` — whole runs keep the step invariants; `check()` catches breaks.
//! * `planning` — A* on the default layout: one-way edges, loaded rule, queues.
//! * `layers` — imports follow the layers `ARCHITECTURE.md` declares; no import loops.
//! * `layout` — scaled layouts: tiles, connectivity across tile boundaries, counts.
//! * `allocation` — the greedy allocator's tasks and claims.
//! * `stations` — station service: one robot at a time, timings, capacities.
//! * `scenarios` — every shipped scenario file loads and runs.
//! * `cli` — the `broth` binary: output, files, exit codes and messages.
//! * `clock` — the event clock: steps within the floor and the cap, longer in light traffic.
//! * `sweep` — sweeps: shards, jobs and resumption give the same rows as a
//!   whole run, and the rows are those of `broth run`.
//! * `foraging` — the foraging arena: invariants, determinism, its scenarios
//!   through the CLI, refused input, a fixed-seed contrast of the paper.
//! * `regression` — fixed-seed sweeps: broth against the original's measured
//!   runs, the Figure 6 ordering, mixed swarms, and a golden summary.
//! * `render` — pictures: the replay viewer in headless Chromium, snapshots, plots.
//! * `scenario_invalid` — every file in `scenarios/invalid/` is refused with its message.
//! * `bounds`, `folders`, `fuzz`, `cluster` — bounded inputs, result folders
//!   that cannot be lost or mixed, the fuzzed parser, Slurm and GNU parallel.
//! * `concurrency` — processes at once on one folder (locks),
//!   kill -9 during `run --force` (one atomic swap), damaged bytes (digests).
//! * `require` — the skip of a test whose tool is missing: visible, and a
//!   failure under `BROTH_REQUIRE_<NAME>=1`.

mod allocation;
mod bounds;
mod cli;
mod clock;
mod cluster;
mod concurrency;
mod decisions;
mod determinism;
mod folders;
mod foraging;
mod fuzz;
mod invariants;
mod layers;
mod layout;
mod planning;
mod regression;
mod render;
mod require;
mod scenario_invalid;
mod scenarios;
mod stations;
mod sweep;

use broth::engine::Engine;
use broth::scenario::{Scenario, builtin};
use broth::sim::Simulation;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The built-in default scenario with `--set`-style overrides.
pub fn scenario(overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    builtin(&o).unwrap_or_else(|e| panic!("overrides {overrides:?}: {e}"))
}

/// Builds a simulation with invariant checks on, and runs it to the end.
pub fn run(s: &Scenario) -> Simulation {
    let mut sim = Simulation::new(s);
    sim.core_mut().check_invariants(true);
    sim.run(|_| {});
    sim
}

/// The repository root.
/// Runs the `broth` binary with `args` from the repository root.
pub fn broth(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run broth")
}

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, uniquely named folder under the system temp dir, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static N: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "broth-test-{tag}-{}-{}-{nanos}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
