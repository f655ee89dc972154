//! Diagnostics: robot states at a time.
use broth::scenario::Scenario;
use broth::sim::Simulation;

fn main() {
    let mut s = Scenario::default();
    let args: Vec<String> = std::env::args().collect();
    s.seed = args[1].parse().unwrap();
    let at: f64 = args[2].parse().unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    sim.check_invariants = false;
    while sim.t < at { sim.step(); }
    for r in &sim.world.robots {
        let next = r.next.map(|n| sim.world.layout.pos[n.idx()]);
        let goal = r.goal.map(|n| sim.world.layout.pos[n.idx()]);
        let mode = match &r.mode { broth::world::Mode::Avoidance(a) => format!("{:?} until {:.2}", a.phase, a.until), _ => "prog".into() };
        println!("{:2} pos ({:6.1},{:6.1}) v {:5.1} {:?} {:10} next {:?} goal {:?} carry {:?} {}", r.id.0, r.pos.x, r.pos.y, r.speed, r.stage, mode, next.map(|p| (p.x, p.y)), goal.map(|p| (p.x,p.y)), r.carrying.map(|b| b.0), format!("{:?}", r.task).chars().take(40).collect::<String>());
    }
    for (i, st) in sim.world.stations.iter().enumerate() { println!("station {i} pos {:?} app {:?} serv {:?} busy {:.1}", sim.world.layout.stations[i].pos, st.approach_holder, st.service_holder, st.busy_until); }
}
