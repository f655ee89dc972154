//! The cost of one `Simulation::step()` at 20, 200, 2,000 and 10,000 robots,
//! the largest two also with the decide phase on two threads
//! (`step/N/threads=2`).
//!
//! Each world is scaled with its robot count (`world.scale = robots / 20`) so
//! the robot density stays that of the default world, and is warmed up for
//! `WARMUP_S` simulated seconds first so that robots are busy (driving,
//! queueing, avoiding) rather than all idle at the start. The measured loop
//! then keeps stepping the same simulation; `Throughput::Elements(N)` makes
//! criterion print robot-steps per second.
//!
//! Run: `cargo bench --bench step -- --warm-up-time 1 --measurement-time 5`
//! (building and warming the 10,000-robot world takes a few seconds; a filter
//! such as `-- 'step/(20|200)$'` skips the big worlds).

use broth::engine::Engine;
use broth::scenario::builtin;
use broth::sim::Simulation;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

/// Simulated seconds run before measuring.
const WARMUP_S: f64 = 5.0;

/// Robot counts measured.
const ROBOTS: [u32; 4] = [20, 200, 2_000, 10_000];

/// A warmed-up simulation of `robots` robots in a layout scaled to match.
fn warmed(robots: u32) -> Simulation {
    let scale = robots as f64 / 20.0;
    let s = builtin(&[
        format!("world.robots={robots}"),
        format!("world.scale={scale}"),
        // Long enough that the measured steps never pass the end of the run.
        "duration=1000000".into(),
    ])
    .expect("scaled built-in scenario");
    let mut sim = Simulation::new(&s);
    sim.core_mut().check_invariants(false);
    let warm = (WARMUP_S / s.dt()).round() as u64;
    for _ in 0..warm {
        sim.step();
    }
    sim
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for &n in &ROBOTS {
        // Built on first use, so a filter such as `step/20$` skips the
        // expensive warm-up of the big worlds.
        let mut sim: Option<Simulation> = None;
        g.throughput(Throughput::Elements(n as u64));
        if n >= 10_000 {
            g.sample_size(10);
        } else if n >= 2_000 {
            g.sample_size(20);
        }
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let sim = sim.get_or_insert_with(|| warmed(n));
            b.iter(|| {
                sim.step();
                black_box(sim.core().steps())
            })
        });
        if n >= 2_000 {
            let id = BenchmarkId::new(n.to_string(), "threads=2");
            g.bench_with_input(id, &n, |b, &n| {
                let sim = sim.get_or_insert_with(|| warmed(n));
                sim.set_threads(2).expect("two threads");
                b.iter(|| {
                    sim.step();
                    black_box(sim.core().steps())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
