//! The decision point: a run whose robots take their actions from outside
//! (`avoidance.selector = "external"`) stops at every conflict, and when
//! the caller answers with the actions a built-in selector would have
//! drawn, it is the same run bit for bit — one code path, both worlds, both
//! collision rules. Bad answers are refused and change nothing.

use super::scenario;
use broth::engine::rng::{self, Stream};
use broth::engine::{DecisionError, Engine, Occasion, Progress};
use broth::env::Environment;
use broth::events::Cycle;
use broth::scenario::{Scenario, load_str};
use broth::world::RobotId;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A run to its end by `advance`, answering every waiting robot with
/// `policy(robot, request time)`; returns the environment, the decision
/// points it stopped at and the requests answered.
fn drive(s: &Scenario, mut policy: impl FnMut(usize) -> u16) -> (Environment, u64, u64) {
    let mut env = Environment::new(s).expect("builds");
    env.check_invariants(true);
    env.keep_cycles(true);
    let (mut stops, mut answered) = (0, 0);
    while !env.finished() {
        if env.advance() == Progress::Decide {
            let given: Vec<(RobotId, u16)> = (env.core().waiting())
                .map(|r| (r.robot, policy(r.robot.idx())))
                .collect();
            assert!(!given.is_empty(), "a decision point with nobody waiting");
            stops += 1;
            answered += given.len() as u64;
            env.answer(&given).expect("a full, valid answer");
        }
    }
    (env, stops, answered)
}

/// The run with its built-in selector.
fn builtin(s: &Scenario) -> Environment {
    let mut env = Environment::new(s).expect("builds");
    env.check_invariants(true);
    env.keep_cycles(true);
    env.run(|_| {});
    env
}

/// What the `random` selector draws for robot `i`: uniform over the
/// actions from the robot's learner stream.
fn random_policy(s: &Scenario, n: usize) -> impl FnMut(usize) -> u16 {
    let k = s.avoidance().actions.len() as u16;
    let mut streams: Vec<ChaCha8Rng> = rng::per_robot(s.seed(), Stream::RobotLearner, n);
    move |i| streams[i].random_range(0..k)
}

/// The same cycles, bit for bit, and the same counts.
fn assert_same_run(a: &Environment, b: &Environment, what: &str) {
    let (ca, cb): (&[Cycle], &[Cycle]) = (
        a.core().cycle_log().expect("kept"),
        b.core().cycle_log().expect("kept"),
    );
    assert!(
        ca.len() > 20,
        "{what}: too few cycles to test anything ({})",
        ca.len()
    );
    assert_eq!(ca.len(), cb.len(), "{what}: cycles");
    for (x, y) in ca.iter().zip(cb) {
        assert_eq!(x, y, "{what}: a cycle differs");
    }
    let (ma, mb) = (a.core().metrics(), b.core().metrics());
    assert_eq!(
        (ma.letters_placed, ma.collisions, ma.conflicts),
        (mb.letters_placed, mb.collisions, mb.conflicts),
        "{what}: letters, collisions, conflicts"
    );
    assert_eq!(a.t().to_bits(), b.t().to_bits(), "{what}: end time");
    assert_eq!(a.steps(), b.steps(), "{what}: steps");
}

fn warehouse(rule: &str, selector: &str) -> Scenario {
    scenario(&[
        "duration=60",
        "avoidance.actions=[\"best_evade:0.02\", \"best_evade:2.0\"]",
        &format!("avoidance.selector={selector}"),
        &format!("avoidance.collision_rule={rule}"),
        "seed=5",
    ])
}

fn arena(selector: &str) -> Scenario {
    let text = format!(
        "duration = 60.0\ndt = 0.05\nseed = 2\n\n[avoidance]\n\
         actions = [\"best_evade:0.5\", \"best_evade:2.0\"]\nselector = \"{selector}\"\n\n\
         [foraging]\nrobots = 8\n"
    );
    load_str(&text, "arena.toml", &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn an_outside_policy_replaying_random_is_the_random_run_in_the_warehouse() {
    for rule in ["freeze", "redeclare"] {
        let inside = builtin(&warehouse(rule, "random"));
        let s = warehouse(rule, "external");
        let n = s.robots() as usize;
        let (outside, stops, answered) = drive(&s, random_policy(&s, n));
        assert!(stops > 0 && answered >= stops, "{rule}: {stops} stops");
        assert_eq!(
            answered,
            outside.core().metrics().conflicts,
            "{rule}: one answer per conflict"
        );
        assert_same_run(&inside, &outside, rule);
    }
}

#[test]
fn an_outside_policy_replaying_random_is_the_random_run_in_the_arena() {
    let inside = builtin(&arena("random"));
    let s = arena("external");
    let (outside, stops, _) = drive(&s, random_policy(&s, 8));
    assert!(stops > 0);
    assert_same_run(&inside, &outside, "arena");
}

/// Under the redeclare rule a collision during a method is a decision of
/// its own, at the step's second decision point.
#[test]
fn a_collision_under_redeclare_asks_again() {
    let s = warehouse("redeclare", "external");
    let mut env = Environment::new(&s).expect("builds");
    let mut occasions = [0u32; 2];
    while !env.finished() {
        if env.advance() == Progress::Decide {
            let given: Vec<(RobotId, u16)> = (env.core().waiting())
                .inspect(|r| occasions[(r.occasion == Occasion::Collision) as usize] += 1)
                .map(|r| (r.robot, 1))
                .collect();
            env.answer(&given).unwrap();
        }
    }
    assert!(occasions[0] > 0 && occasions[1] > 0, "{occasions:?}");
}

/// Only the robots of an `external` group wait; the others choose inside.
#[test]
fn only_external_robots_wait() {
    let s = scenario(&[
        "duration=60",
        "avoidance.actions=[\"best_evade:0.02\", \"best_evade:2.0\"]",
        "avoidance.selector=random",
        r#"avoidance.groups=[{robots=5, selector="external"}]"#,
    ]);
    let (env, stops, answered) = drive(&s, |i| {
        assert!(i < 5, "robot {i} is not in the external group");
        0
    });
    assert!(stops > 0);
    assert!(
        env.core().metrics().conflicts > answered,
        "the others decided too"
    );
}

#[test]
fn bad_answers_are_refused_and_change_nothing() {
    let s = warehouse("freeze", "external");
    let mut env = Environment::new(&s).expect("builds");
    assert_eq!(env.answer(&[]), Err(DecisionError::NothingToDecide));
    while env.advance() != Progress::Decide {}
    let waiting: Vec<RobotId> = env.core().waiting().map(|r| r.robot).collect();
    let first = waiting[0];
    let idle = (0..20)
        .map(RobotId)
        .find(|r| !waiting.contains(r))
        .expect("a robot not deciding");
    let all = |a: u16| waiting.iter().map(|&r| (r, a)).collect::<Vec<_>>();
    let mut twice = all(0);
    twice.push((first, 1));
    let mut extra = all(0);
    extra.push((idle, 0));
    let cases: Vec<(Vec<(RobotId, u16)>, DecisionError)> = vec![
        (
            all(2),
            DecisionError::OutOfRange {
                robot: first.0,
                action: 2,
                n_actions: 2,
            },
        ),
        (
            extra,
            DecisionError::NotDeciding {
                robot: idle.0,
                waiting: waiting.iter().map(|r| r.0).collect(),
            },
        ),
        (twice, DecisionError::Twice { robot: first.0 }),
        (
            all(0)[1..].to_vec(),
            DecisionError::Missing {
                missing: vec![first.0],
            },
        ),
    ];
    let t = env.t();
    for (given, want) in cases {
        assert_eq!(env.answer(&given), Err(want.clone()));
        assert!(!want.to_string().is_empty());
        assert_eq!(
            env.advance(),
            Progress::Decide,
            "still waiting after {want}"
        );
        assert_eq!(env.t(), t);
        let still: Vec<RobotId> = env.core().waiting().map(|r| r.robot).collect();
        assert_eq!(still, waiting);
    }
    env.answer(&all(1)).expect("a good answer");
    assert_eq!(env.core().waiting().count(), 0);
}

/// The command line cannot answer a decision point: it refuses the
/// scenario, naming the key.
#[test]
fn the_cli_refuses_an_external_selector() {
    let out = super::broth(&[
        "run",
        "--set",
        "avoidance.selector=external",
        "--set",
        "duration=1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("avoidance.selector = \"external\"")
            && err.contains("built-in selectors only"),
        "{err}"
    );
}

/// What a deciding robot senses: a robot that set off the cone test lies
/// within the evade distance (in the warehouse, whose cone looks along the
/// facing the observation reports, inside the cone too); the previous cycle
/// is the one the conflict closed; every entry is finite.
#[test]
fn observations_describe_the_conflict() {
    for s in [warehouse("redeclare", "external"), arena("external")] {
        let evade = s.avoidance().evade_distance
            * s.foraging()
                .map_or_else(|| s.world().unwrap().robot_radius, |f| f.robot_radius);
        let half = s.avoidance().cone_half_angle;
        let mut env = Environment::new(&s).expect("builds");
        let (mut robots, mut previous) = (0, 0);
        while !env.finished() {
            if env.advance() != Progress::Decide {
                continue;
            }
            let reqs: Vec<_> = env.core().waiting().copied().collect();
            for r in &reqs {
                let o = env.observe(r);
                let v = o.to_array();
                assert_eq!(v.len(), broth::engine::Observation::FIELDS.len());
                assert!(v.iter().all(|x| x.is_finite()), "{o:?}");
                assert!(o.since_last >= 0.0 && o.since_last <= r.t, "{o:?}");
                if o.occasion == Occasion::Robot {
                    robots += 1;
                    assert!(o.conflict_distance <= evade + 1e-9, "{o:?}");
                    if s.foraging().is_none() {
                        assert!(o.conflict_bearing.abs() <= half + 1e-9, "{o:?}");
                    }
                }
                if let Some(c) = r.closed {
                    previous += 1;
                    assert_eq!(o.previous, Some((c.action, c.a, c.p)));
                    assert_eq!(v[10], f64::from(c.action));
                }
            }
            let given: Vec<_> = reqs.iter().map(|r| (r.robot, 0)).collect();
            env.answer(&given).unwrap();
        }
        assert!(
            robots > 0 && previous > 0,
            "{robots} robot conflicts, {previous} with a previous cycle"
        );
    }
}
