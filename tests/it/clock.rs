//! The event clock: each step runs to the earliest event still pending,
//! within the floor and the cap; a robot whose decision time has passed
//! asks for no step of its own, so light traffic takes longer steps.

use super::scenario;
use broth::engine::Engine;
use broth::sim::Simulation;

/// The step lengths of the default world with `overrides` (the last step,
/// cut at the run's end, left out), with the clock's floor and cap.
fn steps(overrides: &[&str]) -> (Vec<f64>, f64, f64) {
    let s = scenario(overrides);
    let w = s.world().expect("a warehouse scenario");
    let floor = w.tolerance / 3.0 / w.max_velocity;
    let cap = 1.8 * w.robot_radius / w.max_velocity;
    let mut sim = Simulation::new(&s);
    let mut dts = Vec::new();
    while sim.core().t() < s.duration() {
        sim.step();
        dts.push(sim.last_dt());
    }
    dts.pop();
    (dts, floor, cap)
}

/// The share of steps at the floor.
fn at_floor(dts: &[f64], floor: f64) -> f64 {
    dts.iter().filter(|&&d| d <= floor * (1.0 + 1e-9)).count() as f64 / dts.len() as f64
}

#[test]
fn every_step_lies_between_the_floor_and_the_cap() {
    for robots in ["world.robots=2", "world.robots=20"] {
        let (dts, floor, cap) = steps(&[robots, "duration=60"]);
        let (lo, hi) = dts.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
        assert!(
            lo >= floor * (1.0 - 1e-9) && hi <= cap * (1.0 + 1e-9),
            "{robots}: steps from {lo} to {hi} s, outside [{floor}, {cap}]"
        );
    }
}

/// With three robots most updates come from no robot's own event (they
/// accelerate blind toward −x or −y, or have just reached a waypoint, and
/// decide at the updates the others' events bring), so most steps are
/// longer than the floor; with forty some event is nearly always due.
#[test]
fn light_traffic_takes_longer_steps_than_dense_traffic() {
    let (light, floor, _) = steps(&["world.robots=3", "duration=120"]);
    let (dense, _, _) = steps(&["world.robots=40", "duration=120"]);
    let (l, d) = (at_floor(&light, floor), at_floor(&dense, floor));
    assert!(
        l < 0.5,
        "3 robots: {:.1} % of steps at the floor",
        100.0 * l
    );
    assert!(
        d > l + 0.2,
        "40 robots: {:.1} % at the floor, 3 robots {:.1} %",
        100.0 * d,
        100.0 * l
    );
    let mean = light.iter().sum::<f64>() / light.len() as f64;
    assert!(
        mean > 1.5 * floor,
        "3 robots: mean step {mean} s, floor {floor} s"
    );
}

/// The fixed clock steps by `dt` whatever the traffic.
#[test]
fn the_fixed_clock_steps_by_dt() {
    let (dts, _, _) = steps(&[
        "world.robots=3",
        "duration=10",
        "clock=\"fixed\"",
        "dt=0.02",
    ]);
    assert!(
        dts.iter().all(|&d| (d - 0.02).abs() < 1e-9),
        "steps {:?}",
        &dts[..5]
    );
}
