//! Profiling target: one whole default run (20 robots, 600 s simulated),
//! invariant checks off, as `benches/run.rs` measures it.
//!
//! `cargo build --release --example profile_run`, then e.g.
//! `perf record -F 2000 -g target/release/examples/profile_run` or
//! `valgrind --tool=callgrind target/release/examples/profile_run`.
//! An optional argument repeats the run (more samples for `perf`).

use broth::scenario::Scenario;
use broth::sim::Simulation;
use std::time::Instant;

fn main() {
    let reps: u32 = std::env::args()
        .nth(1)
        .map_or(1, |a| a.parse().expect("repetitions"));
    let s = Scenario::default();
    for _ in 0..reps {
        let t0 = Instant::now();
        let mut sim = Simulation::new(&s).expect("simulation");
        sim.check_invariants = false;
        sim.run(|_| {});
        eprintln!(
            "{} steps, {} letters placed, {} conflicts, {:.3} s wall",
            sim.steps,
            sim.metrics.letters_placed,
            sim.metrics.conflicts,
            t0.elapsed().as_secs_f64()
        );
    }
}
