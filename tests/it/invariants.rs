//! Invariants: whole runs with `check_invariants` on (no overlap, inside the
//! map, nothing NaN, letters conserved — a break panics inside `step`), the
//! accounting identities of the metrics, and proof that `Simulation::check`
//! does report a broken state.

use super::{run, scenario};
use broth::engine::{Broken, Engine};
use broth::output::frame::value;
use broth::output::{DataFrame, Value, run_tables};
use broth::sim::Simulation;
use glam::DVec2;

/// Σ A over the actions of a robots-table row (the `action{k}_avoidance_time` columns).
fn row_sum_a(robots: &DataFrame, row: usize) -> f64 {
    robots
        .get_column_names()
        .into_iter()
        .filter(|n| n.starts_with("action") && n.ends_with("_avoidance_time"))
        .map(|n| real(robots, n, row))
        .sum()
}

/// What a row's NaNs are judged against: its own Σ A, and how many robots of
/// the run had any avoidance time in their cycles.
struct NanContext {
    sum_a: f64,
    robots_with_a: usize,
}

/// Why a NaN in column `name` of row `row` is legitimate, if it is: per-cycle
/// means of a row (or of one action) with no closed cycles, time fractions of
/// a row with no avoidance time in its cycles, and the diversity of a swarm in
/// which fewer than two robots had any.
fn nan_reason(t: &DataFrame, name: &str, row: usize, cx: &NanContext) -> Option<String> {
    if name == "diversity" {
        return (cx.robots_with_a < 2)
            .then(|| format!("{} robots with avoidance time", cx.robots_with_a));
    }
    if name == "action0_fraction_time" {
        return (cx.sum_a == 0.0).then(|| "no avoidance time in cycles".to_string());
    }
    // `action{k}_mean_*`: no cycles of action k in this row.
    if let Some(rest) = name.strip_prefix("action")
        && let Some((k, what)) = rest.split_once('_')
        && k.parse::<u32>().is_ok()
        && what.starts_with("mean_")
    {
        let n = int(t, &format!("action{k}_cycles"), row);
        return (n == 0).then(|| format!("action{k}_cycles = 0"));
    }
    let per_cycle =
        name == "preempted_share" || name.starts_with("mean_") || name == "action0_fraction_cycles";
    let n = int(t, "cycles", row);
    (per_cycle && n == 0).then(|| "cycles = 0".to_string())
}

fn int(t: &DataFrame, col: &str, row: usize) -> i64 {
    match value(t, col, row) {
        Some(Value::I64(v)) => v,
        other => panic!("column {col}: expected i64, got {other:?}"),
    }
}

fn real(t: &DataFrame, col: &str, row: usize) -> f64 {
    match value(t, col, row) {
        Some(Value::F64(v)) => v,
        other => panic!("column {col}: expected f64, got {other:?}"),
    }
}

/// Every NaN of `t` is legitimate (see `nan_reason`); nothing is infinite.
fn assert_no_unexplained_nan(t: &DataFrame, what: &str, cx: impl Fn(usize) -> NanContext) {
    for col in t.columns() {
        let name = col.name().as_str();
        if let Ok(v) = col.f64() {
            for (row, x) in v.into_no_null_iter().enumerate() {
                assert!(!x.is_infinite(), "{what} row {row}: {name} is infinite");
                if x.is_nan() {
                    assert!(
                        nan_reason(t, name, row, &cx(row)).is_some(),
                        "{what} row {row}: {name} is NaN though it has cycles (cycles = {})",
                        int(t, "cycles", row)
                    );
                }
            }
        }
    }
}

/// The metric identities of a finished run with warmup 0.
fn assert_accounting(sim: &Simulation) {
    let t = run_tables(sim, 1.0).expect("tables");
    let (runs, robots) = (&t.runs, &t.robots);
    let n = robots.height();
    let sum_a: Vec<f64> = (0..n).map(|r| row_sum_a(robots, r)).collect();
    let robots_with_a = sum_a.iter().filter(|&&a| a > 0.0).count();
    let swarm_a: f64 = sum_a.iter().sum();
    assert_no_unexplained_nan(runs, "runs", |_| NanContext {
        sum_a: swarm_a,
        robots_with_a,
    });
    assert_no_unexplained_nan(robots, "robots", |r| NanContext {
        sum_a: sum_a[r],
        robots_with_a,
    });
    assert_eq!(n, sim.world().robots.len());
    let placed = int(runs, "letters_placed", 0);
    assert_eq!(
        placed as u64,
        sim.world().letters_placed,
        "letters_placed vs world (warmup 0)"
    );
    let per_robot: i64 = (0..n).map(|r| int(robots, "letters_placed", r)).sum();
    assert_eq!(
        per_robot, placed,
        "robots' letters_placed do not sum to the run's"
    );
    for col in ["collisions", "conflicts", "cycles"] {
        let sum: i64 = (0..n).map(|r| int(robots, col, r)).sum();
        assert_eq!(
            sum,
            int(runs, col, 0),
            "robots' {col} do not sum to the run's"
        );
    }
    assert!(int(runs, "words_completed", 0) <= placed);
    assert!(int(runs, "cycles", 0) <= int(runs, "conflicts", 0));
    // Every step of every robot is program, avoidance or blocked.
    let window = sim.core().scenario().duration() - sim.core().scenario().warmup();
    for r in 0..n {
        let total = real(robots, "time_program", r)
            + real(robots, "time_avoidance", r)
            + real(robots, "time_blocked", r);
        assert!(
            (total - window).abs() < 1e-6 * window.max(1.0),
            "robot {r}: times sum to {total}, window {window}"
        );
    }
    let co = real(runs, "coordination_overhead", 0);
    let avoid = real(runs, "time_avoidance", 0);
    assert!(
        (co - avoid / window).abs() < 1e-9 * co.abs().max(1.0),
        "CO {co} != time_avoidance / window"
    );
    assert!(real(runs, "distance", 0) > 0.0);
}

#[test]
fn default_world_600s_keeps_invariants_seed_0() {
    let sim = run(&scenario(&["seed=0"]));
    assert!(
        sim.world().letters_placed > 100,
        "only {} letters placed in 600 s",
        sim.world().letters_placed
    );
    assert_accounting(&sim);
}

#[test]
fn default_world_600s_keeps_invariants_seed_1() {
    let sim = run(&scenario(&["seed=1"]));
    assert!(
        sim.world().letters_placed > 100,
        "only {} letters placed in 600 s",
        sim.world().letters_placed
    );
    assert!(
        sim.core().metrics().words_completed > 0,
        "no word completed in 600 s"
    );
    assert_accounting(&sim);
}

#[test]
fn crowded_world_keeps_invariants() {
    let sim = run(&scenario(&["world.robots=60", "duration=120", "seed=2"]));
    assert!(sim.world().letters_placed > 0);
    assert_accounting(&sim);
}

#[test]
fn scaled_world_keeps_invariants() {
    let sim = run(&scenario(&[
        "world.scale=2.0",
        "world.robots=40",
        "duration=60",
    ]));
    assert_eq!(sim.world().buckets.len(), 136);
    assert!(sim.world().letters_placed > 0);
    assert_accounting(&sim);
}

#[test]
fn every_method_keeps_invariants() {
    for m in [
        "repel:0.02",
        "noise:0.02",
        "aggression",
        "best_evade:0.02",
        "best_evade:2.0",
        "original",
    ] {
        let actions = format!("avoidance.actions=[\"{m}\"]");
        let sim = run(&scenario(&[&actions, "duration=60"]));
        assert!(
            sim.core().metrics().conflicts > 0,
            "{m}: no conflicts in 60 s"
        );
        assert!(
            sim.world().letters_placed > 0,
            "{m}: no letters placed in 60 s"
        );
        assert_accounting(&sim);
    }
}

#[test]
fn mixed_selectors_keep_invariants() {
    for sel in ["random", "individual_mix:0.5", "population_mix:0.3"] {
        let sel = format!("avoidance.selector=\"{sel}\"");
        let sim = run(&scenario(&[
            "avoidance.actions=[\"best_evade:0.02\", \"best_evade:2.0\"]",
            &sel,
            "duration=60",
        ]));
        assert_accounting(&sim);
    }
}

#[test]
fn warmup_excludes_early_letters() {
    let full = run(&scenario(&["duration=60"]));
    let late = run(&scenario(&["duration=60", "warmup=30"]));
    // The warmup changes only what is measured, not what happens.
    assert_eq!(full.world().letters_placed, late.world().letters_placed);
    assert!(late.core().metrics().letters_placed <= full.core().metrics().letters_placed);
    assert_eq!(
        full.core().metrics().letters_placed,
        full.world().letters_placed
    );
}

fn fresh() -> Simulation {
    let mut sim = Simulation::new(&scenario(&["duration=10"]));
    sim.core_mut().check_invariants(true);
    for _ in 0..50 {
        sim.step();
    }
    sim.check().expect("a fresh run is consistent");
    sim
}

#[test]
fn check_detects_unconserved_letters() {
    let mut sim = fresh();
    sim.world_mut().letters_placed += 1;
    let e = sim.check().expect_err("letters_placed + 1 not detected");
    assert!(
        matches!(e, Broken::Letters { placed, created, .. } if placed > 0 && created > 0),
        "{e}"
    );
    assert!(e.to_string().contains("letters not conserved"), "{e}");
}

#[test]
fn check_detects_letters_vanishing_from_a_bucket() {
    let mut sim = fresh();
    let b = sim
        .world()
        .buckets
        .iter()
        .position(|b| b.count > 0)
        .expect("a bucket with letters");
    let t = sim.world().buckets[b].letters[0].0;
    assert!(sim.world_mut().buckets[b].take(t));
    let e = sim.check().expect_err("a lost letter not detected");
    assert!(matches!(e, Broken::Letters { .. }), "{e}");
}

#[test]
fn check_detects_robot_outside_map() {
    let mut sim = fresh();
    sim.world_mut().robots[3].pos = DVec2::new(-50.0, 10.0);
    let e = sim.check().expect_err("robot outside the map not detected");
    assert!(matches!(e, Broken::Outside { robot: 3, .. }), "{e}");
}

#[test]
fn check_detects_non_finite_state() {
    let mut sim = fresh();
    sim.world_mut().robots[2].speed = f64::NAN;
    let e = sim.check().expect_err("NaN speed not detected");
    assert!(matches!(e, Broken::NonFinite { robot: 2, .. }), "{e}");
}

#[test]
fn check_detects_a_stored_bucket_its_spot_does_not_name() {
    // Two stored buckets swap spots but not positions: the stored-bucket
    // index still agrees with the positions, the spots' index does not.
    let mut sim = fresh();
    let stored: Vec<usize> = (0..sim.world().buckets.len())
        .filter(|&b| sim.world().buckets[b].is_stored())
        .take(2)
        .collect();
    let [a, b] = stored[..] else {
        panic!("two stored buckets");
    };
    let (pa, pb) = (sim.world().buckets[a].place, sim.world().buckets[b].place);
    sim.world_mut().buckets[a].place = pb;
    sim.world_mut().buckets[b].place = pa;
    let e = sim
        .check()
        .expect_err("a bucket on a spot that names another not detected");
    assert!(
        matches!(e, Broken::SpotIndex { bucket, .. } if bucket == a || bucket == b),
        "{e}"
    );
}

#[test]
#[should_panic(expected = "invariant broken")]
fn step_panics_on_a_broken_invariant() {
    let mut sim = fresh();
    sim.world_mut().letters_placed += 4;
    sim.step();
}

#[test]
fn check_detects_overlap_through_public_positions() {
    let mut sim = fresh();
    sim.world_mut().robots[1].pos = sim.world_mut().robots[0].pos;
    let e = sim
        .check()
        .expect_err("robots 0 and 1 on the same spot not detected");
    assert!(
        matches!(
            e,
            Broken::Overlap { a: 0, b: 1, .. } | Broken::StaleCopy { robot: 0 | 1, .. }
        ),
        "{e}"
    );
}

/// 2,000 robots with the decide phase on two threads: the invariants
/// (among them node loads in step with the robots' waypoints) hold after
/// every step, checked by the step itself.
#[test]
fn parallel_crowd_keeps_invariants() {
    let s = scenario(&[
        "world.scale=100",
        "world.robots=2000",
        "duration=2",
        "warmup=0",
        "seed=9",
    ]);
    let mut sim = broth::sim::Simulation::new(&s);
    sim.core_mut().check_invariants(true);
    sim.set_threads(2).unwrap();
    while !sim.finished() {
        sim.step();
    }
    assert!(
        sim.core().metrics().conflicts > 0,
        "no conflict among 2,000 robots"
    );
}
