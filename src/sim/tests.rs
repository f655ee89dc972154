//! Unit tests of the step pipeline's timeline and selectors: preemption,
//! population and individual mixes, every method and selector running.

use super::*;
use crate::scenario::Scenario;

/// The built-in world with these actions, selector, duration and further overrides.
fn scenario_with(actions: &[&str], selector: &str, duration: f64, more: &[&str]) -> Scenario {
    let actions: Vec<String> = actions.iter().map(|a| format!("\"{a}\"")).collect();
    let mut overrides = vec![
        format!("avoidance.actions=[{}]", actions.join(", ")),
        format!("avoidance.selector={selector}"),
        format!("duration={duration}"),
    ];
    overrides.extend(more.iter().map(|o| o.to_string()));
    crate::scenario::builtin(&overrides).unwrap_or_else(|e| panic!("{e}"))
}

fn scenario(actions: &[&str], selector: &str, duration: f64) -> Scenario {
    scenario_with(actions, selector, duration, &[])
}

/// The original's rule (the default): a collision during a method zeroes
/// the robot's drive and the method's timer runs on, so the robot stands
/// still until the method is over. No cycle is cut short: every BE2000
/// cycle's A lasts at least the method's 2 s, and a frozen robot never
/// moves.
#[test]
fn freeze_lets_the_method_run_out_standing() {
    let mut sim = Simulation::new(&scenario(&["best_evade:2.0"], "fixed:0", 120.0));
    assert_eq!(sim.params.rule, CollisionRule::Freeze);
    sim.core_mut().keep_cycles(true);
    let (mut cycles, mut frozen_steps) = (0, 0);
    while !sim.finished() {
        sim.step();
        for r in &sim.world.robots {
            if let crate::world::Mode::Avoidance(a) = &r.mode
                && a.frozen
            {
                frozen_steps += 1;
                assert_eq!(r.speed, 0.0, "robot {} moves while frozen", r.id.0);
            }
        }
        for c in sim.core_mut().take_cycles() {
            cycles += 1;
            assert!(!c.preempted, "a cycle was cut short under the freeze rule");
            assert!(c.a >= 2.0 - 1e-9, "a BE2000 cycle avoided only {} s", c.a);
        }
    }
    assert!(
        cycles > 0 && frozen_steps > 0,
        "{cycles} cycles, {frozen_steps} frozen robot-steps"
    );
}

/// The paper's rule: a collision during a method closes the cycle with P = 0
/// and A = the whole cycle (marked preempted), and declares a new conflict
/// at once: the robot's next cycle opens at the same instant, with a fresh
/// choice, and its method starts when the penalty ends.
#[test]
fn redeclare_closes_the_cycle_and_opens_the_next_at_once() {
    let s = scenario_with(
        &["best_evade:0.02", "best_evade:2.0"],
        "random",
        120.0,
        &["avoidance.collision_rule=redeclare"],
    );
    let mut sim = Simulation::new(&s);
    sim.core_mut().keep_cycles(true);
    let penalty = sim.table().collision_penalty;
    let mut log: Vec<Vec<Cycle>> = vec![Vec::new(); sim.world.robots.len()];
    let mut preempted = 0;
    while !sim.finished() {
        sim.step();
        for c in sim.core_mut().take_cycles() {
            if c.preempted {
                preempted += 1;
                assert_eq!(c.p, 0.0);
                // A = 0 when the method's first move was refused.
                assert!(c.a == 0.0 || c.ei == 1.0, "EI {} with P = 0", c.ei);
                let r = &sim.world.robots[c.robot.idx()];
                assert!(
                    (r.blocked_until - (c.end + penalty)).abs() < 1e-9,
                    "robot {} preempted at {} but blocked until {}",
                    c.robot.0,
                    c.end,
                    r.blocked_until
                );
                let next = r.cycle.expect("a new conflict was declared at once");
                assert_eq!(next.start, c.end);
            }
            log[c.robot.idx()].push(c);
        }
    }
    assert!(preempted > 0, "no cycle was preempted in 120 s");
    for cycles in &log {
        for w in cycles.windows(2) {
            if w[0].preempted {
                assert_eq!(w[1].start, w[0].end);
            }
        }
    }
}

/// `population_mix:0.3` with 20 robots puts exactly 6 robots on action 0 for good.
#[test]
fn population_mix_fixes_six_of_twenty() {
    for seed in 0..5 {
        let s = scenario_with(
            &["best_evade:0.02", "best_evade:2.0"],
            "population_mix:0.3",
            60.0,
            &[&format!("seed={seed}")],
        );
        let mut sim = Simulation::new(&s);
        let zero: Vec<usize> = (0..20)
            .filter(|&i| sim.core().learners()[i].policy == crate::learning::Policy::Fixed(0))
            .collect();
        assert_eq!(zero.len(), 6, "seed {seed}");
        sim.run(|_| {});
        for (i, r) in sim.core().metrics().robots.iter().enumerate() {
            let on_zero = r.actions[0].cycles;
            let on_one = r.actions[1].cycles;
            if zero.contains(&i) {
                assert_eq!(on_one, 0, "robot {i} should only use action 0");
            } else {
                assert_eq!(on_zero, 0, "robot {i} should only use action 1");
            }
        }
    }
}

/// The robots chosen for action 0 depend on the seed.
#[test]
fn population_mix_choice_depends_on_seed() {
    let picks = |seed| {
        let s = scenario_with(
            &["best_evade:0.02", "best_evade:2.0"],
            "population_mix:0.3",
            1.0,
            &[&format!("seed={seed}")],
        );
        let sim = Simulation::new(&s);
        (0..20)
            .map(|i| sim.core().learners()[i].policy.clone())
            .collect::<Vec<_>>()
    };
    assert_ne!(picks(0), picks(1));
    assert_eq!(picks(2), picks(2));
}

/// `individual_mix:0.3`: the swarm's fraction of cycles on action 0 is
/// within a binomial bound (4 sd) of 0.3.
#[test]
fn individual_mix_swarm_fraction() {
    let mut sim = Simulation::new(&scenario(
        &["best_evade:0.02", "best_evade:2.0"],
        "individual_mix:0.3",
        300.0,
    ));
    sim.run(|_| {});
    let zero: u64 = sim
        .core()
        .metrics()
        .robots
        .iter()
        .map(|r| r.actions[0].cycles)
        .sum();
    let all: u64 = sim
        .core()
        .metrics()
        .robots
        .iter()
        .map(|r| r.actions.iter().map(|a| a.cycles).sum::<u64>())
        .sum();
    assert!(all > 1000, "only {all} cycles");
    let sd = (all as f64 * 0.3 * 0.7).sqrt();
    assert!(
        (zero as f64 - 0.3 * all as f64).abs() < 4.0 * sd,
        "{zero} of {all} cycles on action 0"
    );
}

/// Every method, used by the whole swarm, runs the default world for 600 s
/// with invariants checked every step, and places letters.
#[test]
fn every_method_runs_the_default_world() {
    for m in [
        "repel:0.02",
        "noise:0.02",
        "aggression",
        "best_evade:0.02",
        "best_evade:2.0",
        "original",
        "dynamic_window:0.5",
    ] {
        let mut sim = Simulation::new(&scenario(&[m], "fixed:0", 600.0));
        sim.core_mut().check_invariants(true);
        sim.run(|_| {});
        assert!(
            sim.core().metrics().letters_placed > 20,
            "{m}: only {} letters placed",
            sim.core().metrics().letters_placed
        );
        assert!(sim.core().metrics().conflicts > 0, "{m}: no conflicts");
    }
}

/// Every selector and every A0 estimator runs, and learners change their Q-values.
#[test]
fn every_selector_and_estimator_runs() {
    let actions = ["best_evade:0.02", "best_evade:2.0"];
    for sel in [
        "fixed:1",
        "random",
        "individual_mix:0.4",
        "population_mix:0.5",
        "q_learning",
        "ctql",
        "ei_adaptation",
        "ei_learning",
    ] {
        for a0 in [
            "zero",
            "same",
            "avg_time",
            "avg_actions",
            "min_actions",
            "max_actions",
        ] {
            if !sel.contains("q_learning") && sel != "ctql" && a0 != "zero" {
                continue;
            }
            let a0_key = format!("learning.a0={a0}");
            let s = scenario_with(&actions, sel, 60.0, &["learning.reward=aei", &a0_key]);
            let mut sim = Simulation::new(&s);
            sim.core_mut().check_invariants(true);
            sim.run(|_| {});
            let cycles: u64 = sim
                .core()
                .metrics()
                .robots
                .iter()
                .map(|r| r.actions.iter().map(|a| a.cycles).sum::<u64>())
                .sum();
            assert!(cycles > 0, "{sel}/{a0}: no cycles");
            let learned = sim
                .core()
                .learners()
                .iter()
                .any(|l| l.q.iter().any(|&q| q != 0.0));
            assert_eq!(
                learned,
                sim.core().learners()[0].policy.learns(),
                "{sel}/{a0}"
            );
        }
    }
}

/// Groups: the first group's robots use its selector.
#[test]
fn groups_assign_selectors_by_id() {
    let s = scenario_with(
        &["best_evade:0.02", "best_evade:2.0"],
        "fixed:1",
        1.0,
        &[r#"avoidance.groups=[{robots=6, selector="fixed:0"}, {robots=4, selector="random"}]"#],
    );
    let sim = Simulation::new(&s);
    use crate::learning::Policy;
    for i in 0..20 {
        let want = if i < 6 {
            Policy::Fixed(0)
        } else if i < 10 {
            Policy::Random
        } else {
            Policy::Fixed(1)
        };
        assert_eq!(sim.core().learners()[i].policy, want, "robot {i}");
        assert_eq!(
            sim.core().groups()[i],
            if i < 6 {
                0
            } else if i < 10 {
                1
            } else {
                2
            }
        );
    }
}

/// What conflict scans vouch for (`Robot::seen`) only saves work: runs with
/// it and with it turned off end in the same state, bit for bit, while a
/// good share of robot-steps could skip the scan. The invariants (checked
/// every step) also check that each record told the truth.
#[test]
fn horizons_change_nothing() {
    let all = [
        "original",
        "repel:0.02",
        "noise:0.02",
        "aggression",
        "best_evade:0.02",
        "dynamic_window:0.5",
    ];
    for (actions, selector, duration, more) in [
        (&["original"][..], "fixed:0", 300.0, &[][..]),
        (&all[..], "random", 120.0, &["world.robots=40"][..]),
        (
            &["original"][..],
            "fixed:0",
            60.0,
            &["world.robots=80", "world.scale=4", "seed=3"][..],
        ),
    ] {
        let s = scenario_with(actions, selector, duration, more);
        let end = |horizons: bool| {
            let mut sim = Simulation::new(&s);
            sim.core_mut().check_invariants(true);
            if !horizons {
                sim.params.horizon.max_time = 0.0;
            }
            let (mut covered, mut steps) = (0u64, 0u64);
            while !sim.finished() {
                sim.step();
                let next = sim.core().t();
                let h = sim.params.horizon;
                covered += (sim.world.robots.iter())
                    .filter(|r| h.scan_needless(&r.seen, next, r.carrying.is_some()))
                    .count() as u64;
                steps += sim.world.robots.len() as u64;
            }
            let robots: Vec<String> = sim
                .world
                .robots
                .iter()
                .map(|r| format!("{:?} {:?} {:?}", r.pos, r.vel, r.task))
                .collect();
            let metrics = format!("{:?}", sim.core().metrics().run_metrics(1.0));
            (robots, metrics, covered as f64 / steps as f64)
        };
        let (on, off) = (end(true), end(false));
        assert_eq!(on.0, off.0, "{actions:?} {more:?}: robots differ");
        assert_eq!(on.1, off.1, "{actions:?} {more:?}: metrics differ");
        assert_eq!(off.2, 0.0);
        assert!(
            on.2 > 0.2,
            "{actions:?} {more:?}: horizons covered only {:.3} of robot-steps",
            on.2
        );
    }
}

/// The invariants catch a scan record that claims too much: a robot said
/// to have no other robot within twice the evade distance while one stands
/// within the evade distance of it.
#[test]
fn a_false_horizon_breaks_the_invariants() {
    let mut sim = Simulation::new(&scenario(&["original"], "fixed:0", 600.0));
    let evade = sim.params.conflict.evade_distance;
    let close = |sim: &Simulation| {
        let p = &sim.spatial.snapshot;
        (0..p.len()).find(|&i| (0..p.len()).any(|j| j != i && p[j].distance(p[i]) <= evade))
    };
    let i = loop {
        sim.step();
        assert!(sim.check().is_ok());
        if let Some(i) = close(&sim) {
            break i;
        }
        assert!(
            !sim.finished(),
            "no two robots ever came within the evade distance"
        );
    };
    sim.world.robots[i].seen = crate::world::Seen {
        at: sim.core().t(),
        robot: 2.0 * evade,
        bucket: 0.0,
    };
    let e = sim
        .check()
        .expect_err("a false horizon passes the invariants");
    assert!(
        matches!(e, crate::engine::Broken::Horizon { robot, .. } if robot == i),
        "{e}"
    );
}
