//! Whole runs, from `Simulation::new` to the end of `run`, invariant checks off.
//!
//! - `run/default_20_robots_600s`: the built-in default world (20 robots,
//!   600 s simulated), the run a user makes with `broth run` and no scenario.
//! - `run/200_robots_scale10_60s`: 200 robots in a layout scaled ×10, 60 s
//!   simulated.
//!
//! Both include building the world (layout, stock, words) since a user pays
//! for it too; it is a small part of the total.
//!
//! Run: `cargo bench --bench run -- --warm-up-time 1 --measurement-time 5`

use broth::engine::Engine;
use broth::scenario::{Scenario, builtin};
use broth::sim::Simulation;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn whole_run(s: &Scenario) -> u64 {
    let mut sim = Simulation::new(s);
    sim.core_mut().check_invariants(false);
    sim.run(|_| {});
    sim.core().metrics().letters_placed
}

fn run(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    let default = Scenario::default();
    g.bench_function("default_20_robots_600s", |b| {
        b.iter(|| black_box(whole_run(&default)))
    });
    let big = builtin(&[
        "world.robots=200".into(),
        "world.scale=10".into(),
        "duration=60".into(),
    ])
    .expect("scaled built-in scenario");
    g.bench_function("200_robots_scale10_60s", |b| {
        b.iter(|| black_box(whole_run(&big)))
    });
    g.finish();
}

criterion_group!(benches, run);
criterion_main!(benches);
