//! Profiling target: one whole default run (20 robots, 600 s simulated),
//! invariant checks off, as `benches/run.rs` measures it.
//!
//! `cargo build --release --example profile_run`, then e.g.
//! `perf record -F 2000 -g target/release/examples/profile_run` or
//! `valgrind --tool=callgrind target/release/examples/profile_run`.
//!
//! Arguments (all optional): `REPS ROBOTS DURATION`: repeat the run REPS
//! times (more samples for `perf`), with ROBOTS robots in a layout scaled by
//! ROBOTS / 20, for DURATION simulated seconds. Defaults: 1, 20, 600.

use broth::engine::Engine;
use broth::scenario::builtin;
use broth::sim::Simulation;
use std::time::Instant;

fn main() {
    let arg = |i: usize, default: &str| {
        std::env::args()
            .nth(i)
            .unwrap_or_else(|| default.to_string())
    };
    let reps: u32 = arg(1, "1").parse().expect("REPS");
    let robots: u32 = arg(2, "20").parse().expect("ROBOTS");
    let duration: f64 = arg(3, "600").parse().expect("DURATION");
    let s = builtin(&[
        format!("world.robots={robots}"),
        format!("world.scale={}", robots as f64 / 20.0),
        format!("duration={duration}"),
    ])
    .expect("scenario");
    for _ in 0..reps {
        let t0 = Instant::now();
        let mut sim = Simulation::new(&s);
        sim.core_mut().check_invariants(false);
        let built = t0.elapsed().as_secs_f64();
        sim.run(|_| {});
        let wall = t0.elapsed().as_secs_f64();
        eprintln!(
            "{robots} robots, {} steps, {} letters placed, {} conflicts: {built:.3} s to build, {wall:.3} s wall, {:.1} µs/step",
            sim.core().steps(),
            sim.core().metrics().letters_placed,
            sim.core().metrics().conflicts,
            (wall - built) / sim.core().steps() as f64 * 1e6
        );
    }
}
