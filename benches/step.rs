//! The cost of one `Simulation::step()` at 20, 200 and 2,000 robots, the
//! largest also with the decide phase on two threads (`step/2000/threads=2`).
//!
//! Each world is scaled with its robot count (`world.scale = robots / 20`) so
//! the robot density stays that of the default world, and is warmed up for
//! `WARMUP_S` simulated seconds first so that robots are busy (driving,
//! queueing, avoiding) rather than all idle at the start. The measured loop
//! then keeps stepping the same simulation; `Throughput::Elements(N)` makes
//! criterion print robot-steps per second.
//!
//! Run: `cargo bench --bench step -- --warm-up-time 1 --measurement-time 5`
//! (building the warmed 2,000-robot world takes minutes; a filter such as
//! `-- 'step/(20|200)$'` skips it).

use broth::scenario::builtin;
use broth::sim::Simulation;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

/// Simulated seconds run before measuring.
const WARMUP_S: f64 = 5.0;

/// Robot counts measured.
///
/// 10,000 robots is left out: a step there costs far more than the ~50 ms
/// limit set for it. The greedy allocator ranks every (bucket holding a
/// requested letter, open request) pair for each idle robot, and both grow
/// with the scaled world, so one assignment is O(N²) and the first step,
/// where all N robots are idle, is O(N³): about 2–3 minutes at 2,000 robots
/// on the machine in `benches/README.md`, so hours at 10,000.
const ROBOTS: [u32; 3] = [20, 200, 2_000];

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
    sim.check_invariants = false;
    let warm = (WARMUP_S / s.dt).round() as u64;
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
        if n >= 2_000 {
            g.sample_size(20);
        }
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let sim = sim.get_or_insert_with(|| warmed(n));
            b.iter(|| {
                sim.step();
                black_box(sim.steps)
            })
        });
        if n >= 2_000 {
            let id = BenchmarkId::new(n.to_string(), "threads=2");
            g.bench_with_input(id, &n, |b, &n| {
                let sim = sim.get_or_insert_with(|| warmed(n));
                sim.set_threads(2).expect("two threads");
                b.iter(|| {
                    sim.step();
                    black_box(sim.steps)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
