//! The foraging arena: invariants over whole runs, determinism, the shipped
//! arena scenarios, the CLI on them (run, sweep, snapshot, replay), refused
//! input, and a fixed-seed statistical contrast the paper reports.

use super::{TempDir, broth, root};
use broth::engine::{Broken, Engine};
use broth::env::{Environment, RunOutput};
use broth::foraging::{Arena, State};
use broth::metrics::Yield;
use broth::output::run_tables;
use broth::scenario::{Scenario, load, load_str};

/// The shipped krembot scenario with overrides.
fn krembot(overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load(&root().join("scenarios/foraging/krembot.toml"), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs an arena to the end with invariant checks after every step.
fn run_checked(s: &Scenario) -> Arena {
    let mut a = Arena::new(s).unwrap_or_else(|e| panic!("Arena::new: {e}"));
    a.core_mut().check_invariants(true);
    a.run(|_| {});
    a
}

#[test]
fn the_arena_keeps_its_invariants_and_robots_forage() {
    for robots in ["4", "8"] {
        let s = krembot(&[
            &format!("foraging.robots={robots}"),
            "duration=600",
            "warmup=0",
        ]);
        let mut a = Arena::new(&s).unwrap();
        a.core_mut().check_invariants(true);
        a.core_mut().keep_cycles(true);
        let (mut taken, mut delivered, mut conflicts) = (0u64, 0u64, 0u64);
        while !a.finished() {
            a.step();
            // The step drained its events into the metrics; count them from the state instead.
            taken = a.items_moved().0;
            delivered = a.items_moved().1;
        }
        conflicts += a.core().metrics().conflicts;
        let carried = a.bots().iter().filter(|b| b.carrying()).count() as u64;
        assert_eq!(taken, delivered + carried, "{robots} robots");
        assert!(
            delivered >= 5,
            "{robots} robots delivered only {delivered} items in 600 s"
        );
        assert_eq!(
            a.core().metrics().yield_,
            Yield::Items {
                collected: delivered
            }
        );
        assert!(conflicts > 0, "{robots} robots never met");
        assert!(
            !a.core()
                .cycle_log()
                .expect("the cycle log is kept")
                .is_empty()
        );
    }
}

#[test]
fn check_catches_an_overlap_and_a_lost_item() {
    let s = krembot(&["duration=10", "warmup=0"]);
    let mut a = Arena::new(&s).unwrap();
    assert!(a.check().is_ok());
    let p = a.bots()[0].pos;
    a.bots_mut()[1].pos = p;
    a.bots_mut()[1].pos.x += 1.0;
    let e = a.check().unwrap_err();
    assert!(
        matches!(
            e,
            Broken::Overlap { a: 0, b: 1, .. } | Broken::StaleCopy { robot: 1, .. }
        ),
        "{e}"
    );
    // A robot going home with an item it never took.
    let mut b = Arena::new(&s).unwrap();
    b.bots_mut()[0].state = State::GoHome;
    assert!(matches!(
        b.check().unwrap_err(),
        Broken::Items { carried: 1, .. }
    ));
}

#[test]
fn same_seed_same_tables_other_seed_other_run() {
    let tables = |seed: &str| {
        let s = krembot(&["duration=300", "warmup=100", &format!("seed={seed}")]);
        let a = run_checked(&s);
        run_tables(&a, 1.0).unwrap()
    };
    let (a, b, c) = (tables("3"), tables("3"), tables("4"));
    assert_eq!(a.runs, b.runs);
    assert_eq!(a.robots, b.robots);
    assert_ne!(a.runs, c.runs, "seeds 3 and 4 gave the same run");
    assert_eq!(a.robots.height(), 4);
}

#[test]
fn the_environment_runs_the_arena_with_the_shared_metrics() {
    let s = krembot(&["duration=200", "warmup=0"]);
    let mut env = Environment::new(&s).unwrap();
    assert!(matches!(env, Environment::Foraging(_)));
    env.keep_cycles(true);
    env.run(|_| {});
    let t = run_tables(&env, 1.0).unwrap();
    let names: Vec<&str> = t
        .runs
        .get_column_names()
        .into_iter()
        .map(|n| n.as_str())
        .collect();
    for col in [
        "items_collected",
        "items_per_minute",
        "coordination_overhead",
        "action0_fraction_time",
        "time_evading_share",
        "foraging.robots",
        "avoidance.selector",
    ] {
        assert!(names.contains(&col), "runs lacks {col}: {names:?}");
    }
    for col in [
        "letters_placed",
        "bucket_pickups",
        "bucket_setdowns",
        "letter_station_idle",
        "word_station_idle",
        "world.robots",
        "planning.crowding_cost",
    ] {
        assert!(!names.contains(&col), "runs has the warehouse's {col}");
    }
    assert!(t.cycles.is_some_and(|c| c.height() > 0));
    assert_eq!(env.metrics().robots.len(), 4);
    // The same rows as the arena run on its own.
    let a = run_checked(&s);
    assert_eq!(run_tables(&a, 1.0).unwrap().runs, t.runs);
}

#[test]
fn a_warehouse_scenario_stays_a_warehouse() {
    let s = Scenario::default();
    assert!(s.foraging().is_none());
    assert!(matches!(
        Environment::new(&s).unwrap(),
        Environment::Warehouse(_)
    ));
}

#[test]
fn an_empty_foraging_table_selects_the_arena_with_defaults() {
    let s = load_str("[foraging]\n", "t.toml", &[]).unwrap();
    assert_eq!(
        s.foraging(),
        Some(&broth::scenario::ForagingParams::default())
    );
    assert_eq!(s.robots(), 4);
}

#[test]
fn warehouse_keys_in_an_arena_scenario_are_refused_or_left_out() {
    // A warehouse value the arena would ignore is refused, naming the arena's key.
    let e = load_str(
        "[world]\nrobots = 8\n\n[foraging]\nrobots = 4\n",
        "arena.toml",
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("arena.toml:2:1") && e.contains("`foraging.robots`"),
        "{e}"
    );
    // At its default (as a manifest's scenario text holds it) it is left out of the columns.
    let s = load_str(
        "[world]\nrobots = 20\n\n[foraging]\nrobots = 4\n",
        "arena.toml",
        &[],
    )
    .unwrap();
    assert_eq!(s.robots(), 4);
    let cols: Vec<String> = broth::scenario::flat_params(&s)
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    assert!(cols.iter().all(|k| !k.starts_with("world.")), "{cols:?}");
}

#[test]
fn an_arena_that_does_not_fit_is_refused_with_the_key() {
    let e = load_str("[foraging]\nrobots = 200\n", "small.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("small.toml") && e.contains("foraging") && e.contains("do not fit"),
        "{e}"
    );
    let e = load_str("[foraging]\nstation_radius = 20\n", "big.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("big.toml") && e.contains("station"), "{e}");
    let e = load_str("[foraging]\nturn_time = -1\n", "neg.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("neg.toml:2") && e.contains("foraging.turn_time"),
        "{e}"
    );
    let e = load_str("[foraging]\nrobotz = 3\n", "typo.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml:2") && e.contains("robots"), "{e}");
}

#[test]
fn cli_run_json_prints_items_collected() {
    let out = broth(&[
        "run",
        "scenarios/foraging/krembot.toml",
        "--json",
        "--set",
        "duration=120",
        "--set",
        "warmup=0",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["items_collected"].as_i64().is_some(), "{v}");
    assert!(v.get("letters_placed").is_none());
    let text = broth(&[
        "run",
        "scenarios/foraging/krembot.toml",
        "--set",
        "duration=60",
        "--set",
        "warmup=0",
    ]);
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("items collected") && text.contains("4 robots"),
        "{text}"
    );
}

#[test]
fn cli_validate_and_defaults_know_the_arena() {
    let out = broth(&["validate", "scenarios/foraging/krembot.toml"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("foraging arena"));
    let d = broth(&["defaults"]);
    let d = String::from_utf8_lossy(&d.stdout);
    assert!(
        d.contains("# [foraging]") && d.contains("# turn_time = 0.48"),
        "{d}"
    );
}

#[test]
fn every_figure_8_and_10_sweep_runs_short() {
    let dir = root().join("scenarios/paper");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n.starts_with("fig8-") || n.starts_with("fig10-")
        })
        .collect();
    files.sort();
    assert_eq!(files.len(), 3, "{files:?}");
    for f in files {
        let s = load(&f, &[]).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(s.foraging().is_some(), "{}", f.display());
        assert_eq!(
            (s.duration(), s.warmup()),
            (3600.0, 2700.0),
            "{}",
            f.display()
        );
        let tmp = TempDir::new("fig-foraging");
        let out = tmp.path().join("sweep");
        let path = f.to_string_lossy().to_string();
        let o = broth(&[
            "sweep",
            &path,
            "--out",
            out.to_str().unwrap(),
            "--set",
            "seeds=1",
            "--set",
            "duration=30",
            "--set",
            "warmup=10",
        ]);
        assert!(
            o.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        // The default metrics are those of the warehouse's the arena has, and its items.
        let sum = broth(&["summarize", out.to_str().unwrap()]);
        assert!(
            sum.status.success(),
            "{}",
            String::from_utf8_lossy(&sum.stderr)
        );
        let text = String::from_utf8_lossy(&sum.stdout);
        assert!(
            text.contains("items_collected") && text.contains("conflicts"),
            "{text}"
        );
        assert!(!text.contains("letters_placed"), "{text}");
    }
}

#[test]
fn snapshot_and_replay_draw_the_arena() {
    let tmp = TempDir::new("arena-pictures");
    let svg = tmp.path().join("a.svg");
    let o = broth(&[
        "snapshot",
        "scenarios/foraging/krembot.toml",
        "--at",
        "30",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    // The LED colours, the stations and the home light.
    let magenta = broth::render::arena::WANDER.hex();
    let station = broth::render::arena::STATION.hex();
    assert!(text.contains(&station) && text.contains("items collected"));
    assert_eq!(
        text.matches(&station).count(),
        11 + 1,
        "11 stations and the legend"
    );
    assert!(text.contains(&magenta) || text.contains(&broth::render::arena::GO_HOME.hex()));
    let png = tmp.path().join("a.png");
    let o = broth(&[
        "snapshot",
        "scenarios/foraging/krembot.toml",
        "--at",
        "5",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let html = tmp.path().join("r.html");
    let o = broth(&[
        "replay",
        "scenarios/foraging/krembot.toml",
        "--to",
        "20",
        "--out",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("homeRadius") && page.contains(&magenta));
    assert!(String::from_utf8_lossy(&o.stderr).contains("201 frames"));
}

#[test]
fn items_are_counted_in_the_window_only() {
    let s = krembot(&["duration=400", "warmup=200"]);
    let mut a = Arena::new(&s).unwrap();
    let mut before = 0;
    while !a.finished() {
        let start = a.core().t();
        a.step();
        if start < 200.0 - 1e-9 {
            before = a.items_moved().1;
        }
    }
    let counted = items(&a);
    assert!(
        a.items_moved().1 > before,
        "nothing delivered in the window"
    );
    assert_eq!(counted, a.items_moved().1 - before);
    let per_robot: u64 = a
        .core()
        .metrics()
        .robots
        .iter()
        .map(|r| r.items_collected)
        .sum();
    assert_eq!(per_robot, counted);
}

/// The paper's Figure 8 (bottom): with 8 robots a heterogeneous swarm beats
/// the homogeneous all-BE500 one. In broth's arena a quarter of the robots on
/// BE500 (population_mix:0.25) collects far more in the last 15 min of an
/// hour than all on BE500: 210 against 152 items over 10 seeds
/// (docs/validation.md, "The arena's unmeasured assumptions"). Here 8
/// fixed seeds of the full protocol, with Welch's t.
#[test]
fn eight_robots_a_mixed_swarm_beats_all_be500() {
    let items = |selector: &str| -> Vec<f64> {
        (0..8)
            .map(|seed| {
                let s = krembot(&[
                    "foraging.robots=8",
                    &format!("avoidance.selector=\"{selector}\""),
                    &format!("seed={seed}"),
                ]);
                let mut a = Arena::new(&s).unwrap();
                a.core_mut().check_invariants(false);
                a.run(|_| {});
                items(&a) as f64
            })
            .collect()
    };
    let (mixed, be500) = (items("population_mix:0.25"), items("population_mix:1.0"));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let var = |v: &[f64]| {
        let m = mean(v);
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
    };
    let t = (mean(&mixed) - mean(&be500)) / (var(&mixed) / 8.0 + var(&be500) / 8.0).sqrt();
    assert!(
        t > 3.0,
        "mixed {mixed:?} (mean {}) vs all BE500 {be500:?} (mean {}): Welch t = {t:.2}",
        mean(&mixed),
        mean(&be500)
    );
}

/// Items brought home in the window.
fn items(a: &Arena) -> u64 {
    match a.core().metrics().yield_ {
        Yield::Items { collected } => collected,
        Yield::Letters => panic!("an arena run counts items"),
    }
}
