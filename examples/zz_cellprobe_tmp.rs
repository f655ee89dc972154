use broth::scenario::Scenario;
use broth::sim::Simulation;
fn main() {
    let s = Scenario::default();
    let mut sim = Simulation::new(&s).unwrap();
    sim.check_invariants = false;
    let cell = 9.2f64;
    let cells = |sim: &Simulation| -> Vec<(i64, i64)> {
        sim.world
            .robots
            .iter()
            .map(|r| ((r.pos.x / cell) as i64, (r.pos.y / cell) as i64))
            .collect()
    };
    let mut prev = cells(&sim);
    let (mut same, mut changes) = (0u64, 0u64);
    let mut moving = 0u64;
    while !sim.finished() {
        sim.step();
        let c = cells(&sim);
        let n = c.iter().zip(&prev).filter(|(a, b)| a != b).count() as u64;
        changes += n;
        if n == 0 {
            same += 1;
        }
        moving += sim.world.robots.iter().filter(|r| r.speed > 0.0).count() as u64;
        prev = c;
    }
    println!(
        "steps {} with no cell change {} ({:.1}%), cell changes/step {:.3}, moving robots/step {:.1}",
        sim.steps,
        same,
        same as f64 / sim.steps as f64 * 100.0,
        changes as f64 / sim.steps as f64,
        moving as f64 / sim.steps as f64
    );
}
