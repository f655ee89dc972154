//! Diagnostics: where robots spend their time in the default world.
use broth::scenario::Scenario;
use broth::sim::Simulation;
use std::collections::BTreeMap;

fn main() {
    let mut s = Scenario::default();
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').unwrap();
        match k {
            "seed" => s.seed = v.parse().unwrap(),
            "robots" => s.world.robots = v.parse().unwrap(),
            "duration" => s.duration = v.parse().unwrap(),
            "actions" => s.avoidance.actions = vec![v.to_string()],
            _ => panic!("{k}"),
        }
    }
    let mut sim = Simulation::new(&s).unwrap();
    sim.check_invariants = false;
    let mut stages: BTreeMap<String, u64> = BTreeMap::new();
    let mut modes: BTreeMap<String, u64> = BTreeMap::new();
    while !sim.finished() {
        sim.step();
        for r in &sim.world.robots {
            *stages.entry(format!("{:?}", r.stage)).or_default() += 1;
            let m = if sim.t < r.blocked_until { "blocked".to_string() } else { format!("{:?}", std::mem::discriminant(&r.mode)) };
            *modes.entry(m).or_default() += 1;
            if let broth::world::Mode::Avoidance(a) = &r.mode {
                let near = sim.world.layout.stations.iter().any(|st| st.pos.distance(r.pos) < 30.0);
                *modes.entry(format!("avoid {:?} near_station={near} stage={:?}", a.phase, r.stage)).or_default() += 1;
            }
        }
    }
    let tot: u64 = stages.values().sum();
    for (k, v) in &stages { println!("stage {k:12} {:.3}", *v as f64 / tot as f64); }
    for (k, v) in &modes { println!("mode {k:30} {:.3}", *v as f64 / tot as f64); }
    println!("letters {} collisions {} conflicts {}", sim.metrics.letters_placed, sim.metrics.collisions, sim.metrics.conflicts);
    println!("bundles ordered {} backlog {}", sim.alloc.stock.bundles_ordered, sim.alloc.stock.backlog.len());
    for (i, st) in sim.world.stations.iter().enumerate() { println!("station {i} {:?} assigned {} bundles {}", st.kind, st.assigned, st.bundles.len()); }
}
