//! Scenarios: every shipped scenario file outside `scenarios/invalid/` loads
//! and runs (shortened to 30 s), and `scenarios/default.toml` is exactly the
//! built-in default.

use super::root;
use broth::engine::Engine;
use broth::env::RunOutput;
use broth::output::frame::numbers;
use broth::scenario::{Scenario, builtin, defaults_toml, load, load_str, with_value};
use broth::sim::Simulation;
use std::path::{Path, PathBuf};

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read scenarios dir")
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "invalid") {
                continue;
            }
            toml_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

/// Every robot's time in the window is program, avoidance or blocked time,
/// so the three add up to the window: a run cut short, or a step whose time
/// went unaccounted or was counted twice, breaks it.
fn assert_time_accounted(run: &impl RunOutput, file: &Path) {
    let s = run.scenario();
    let window = s.duration() - s.warmup();
    let robots = broth::output::run_tables(run, 0.0)
        .unwrap_or_else(|e| panic!("{}: tables: {e}", file.display()))
        .robots;
    let col =
        |c: &str| numbers(&robots, c).unwrap_or_else(|e| panic!("{}: {c}: {e}", file.display()));
    let (prog, avoid, blocked) = (
        col("time_program"),
        col("time_avoidance"),
        col("time_blocked"),
    );
    assert!(!prog.is_empty(), "{}: no robots", file.display());
    for r in 0..prog.len() {
        let total = prog[r] + avoid[r] + blocked[r];
        assert!(
            (total - window).abs() < 1e-6 * window,
            "{}: robot {r}'s times sum to {total} s, the window is {window} s",
            file.display()
        );
    }
}

#[test]
fn every_scenario_file_loads_and_runs() {
    let mut files = Vec::new();
    toml_files(&root().join("scenarios"), &mut files);
    assert!(
        files.iter().any(|p| p.ends_with("scenarios/default.toml")),
        "scenarios/default.toml missing: {files:?}"
    );
    let overrides = ["duration=30".to_string(), "warmup=0".to_string()];
    for p in &files {
        let s = load(p, &overrides).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(s.duration(), 30.0);
        if s.foraging().is_some() {
            let mut a = broth::foraging::Arena::new(&s)
                .unwrap_or_else(|e| panic!("{}: Arena::new: {e}", p.display()));
            a.core_mut().check_invariants(true);
            a.run(|_| {});
            assert_time_accounted(&a, p);
            continue;
        }
        let mut sim = Simulation::new(&s);
        sim.core_mut().check_invariants(true);
        sim.run(|_| {});
        assert_time_accounted(&sim, p);
        assert_eq!(
            sim.core().metrics().letters_placed,
            sim.world().letters_placed,
            "{}",
            p.display()
        );
    }
}

#[test]
fn default_toml_is_the_builtin_default() {
    let path = root().join("scenarios/default.toml");
    let loaded = load(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded, Scenario::default());
    assert_eq!(builtin(&[]).unwrap(), Scenario::default());
    // The file is the generated text, so it documents every key with its default.
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        defaults_toml(),
        "scenarios/default.toml is out of date; regenerate it with `broth defaults`"
    );
    assert_eq!(
        load_str(&defaults_toml(), "defaults", &[]).unwrap(),
        Scenario::default()
    );
}

#[test]
fn overrides_change_only_their_key() {
    let base = Scenario::default();
    let s = builtin(&["world.robots=33".to_string()]).unwrap();
    assert_eq!(s.world().unwrap().robots, 33);
    let back = with_value(&s, "world.robots", &toml::Value::Integer(20)).unwrap();
    assert_eq!(base.world().unwrap().robots, 20);
    assert_eq!(back, base);
}

/// Scenario hashes name sweep folders and result sets, so a refactor of the
/// scenario types must keep them. These values were printed by broth before
/// the typed scenario (`broth run --out d --set duration=0.02 [...]`,
/// `scenario_hash` in d/manifest.json).
#[test]
fn scenario_hashes_are_stable() {
    use broth::scenario::scenario_hash;
    let cases: [(&[&str], &str); 2] = [
        (
            &["duration=0.02"],
            "8a79141009bef1977fd67601a2dd14c89450e32d3152df05d450b6c18a9b9526",
        ),
        (
            &[
                "duration=0.02",
                "avoidance.selector=ctql",
                "learning.a0=max_actions",
                "avoidance.actions=[\"best_evade:2\",\"noise:1e-1\"]",
            ],
            "771e9407eb81daa27bfb2c0eafce5120c27b5c58b73e2fa41241a97ad2d206e0",
        ),
    ];
    for (set, want) in cases {
        let overrides: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let s = builtin(&overrides).unwrap();
        assert_eq!(scenario_hash(&s), want, "{set:?}");
    }
}
