//! Letters placed per 50 s window over a run, for seeds 0..10: shows whether
//! throughput holds up over time. Arguments are `--set`-style overrides:
//!
//! ```sh
//! cargo run --release --example rate -- world.robots=30
//! ```

use broth::engine::Engine;
use broth::sim::Simulation;

fn main() {
    let overrides: Vec<String> = std::env::args().skip(1).collect();
    for seed in 0..10 {
        let s = broth::scenario::builtin(&overrides)
            .unwrap_or_else(|e| panic!("{e}"))
            .with_seed(seed);
        let mut sim = Simulation::new(&s);
        sim.core_mut().check_invariants(false);
        let per_window = (50.0 / s.dt()).round() as u64;
        let (mut last, mut row) = (0, Vec::new());
        while !sim.finished() {
            sim.step();
            if sim.core().steps().is_multiple_of(per_window) {
                row.push(sim.world().letters_placed - last);
                last = sim.world().letters_placed;
            }
        }
        println!(
            "seed {seed}: {:4} letters; per 50 s {row:?}",
            sim.world().letters_placed
        );
    }
}
