//! Unit tests of the arena's step that need its private state: how long a
//! method runs under each `foraging.method_clock`.

use super::*;
use crate::scenario::load_str;

/// Two robots nose to nose in open table, both on BestEvade for `d` s,
/// under `clock`; robot 0 faces +x with robot 1 ahead of it.
fn nose_to_nose(d: f64, clock: &str) -> Arena {
    let text = format!(
        "dt = 0.05\nduration = 10.0\n\n[avoidance]\nevade_distance = 3.0\n\
         actions = [\"best_evade:{d}\"]\nselector = \"fixed:0\"\n\n\
         [foraging]\nrobots = 2\nmethod_clock = \"{clock}\"\n"
    );
    let s = load_str(&text, "t.toml", &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut a = Arena::new(&s).unwrap();
    a.core_mut().check_invariants(true);
    // Midway between the stations of the middle and top rows, clear of walls.
    let p0 = DVec2::new(75.0, 53.0);
    for (i, (pos, theta)) in [(p0, 0.0), (p0 + DVec2::new(8.0, 0.0), PI)]
        .into_iter()
        .enumerate()
    {
        let b = &mut a.bots[i];
        (b.pos, b.theta, b.wander_heading, b.speed) = (pos, theta, theta, 0.0);
        a.cur_pos[i] = pos;
    }
    a
}

/// Robot 0's first avoidance: (its start, the first decision at which it
/// drives along the method's direction, its end), s, and the decisions in
/// which it drove while avoiding.
fn first_evasion(a: &mut Arena) -> (f64, f64, f64, u32) {
    let (mut start, mut facing, mut driven) = (None, None, 0);
    while !a.finished() {
        let t = a.core().t();
        a.step();
        let b = &a.bots[0];
        match (b.avoiding, start) {
            (Some(active), _) => {
                start.get_or_insert(active.started);
                // Straight away from robot 1: the method's direction is -x.
                assert!(active.dir.distance(DVec2::NEG_X) < 1e-9, "{:?}", active.dir);
                if b.speed > 0.0 {
                    facing.get_or_insert(t);
                    driven += 1;
                }
            }
            (None, Some(s)) => return (s, facing.expect("it drove off"), t, driven),
            (None, None) => {}
        }
    }
    panic!("robot 0 never finished an evasion");
}

/// Under `"start"` BestEvade for D s ends D s after the conflict, turn
/// included; under `"facing"` it ends D s after the robot faces its
/// direction, and it drives for D s. Here the turn is 180°, ten decisions
/// at π / 0.48 s rad/s and dt = 0.05 s (the tenth turns the rest and drives).
#[test]
fn a_method_lasts_its_duration_from_its_start_or_from_facing() {
    let dt = 0.05;
    for d in [0.5, 1.0] {
        let (start, facing, end, driven) = first_evasion(&mut nose_to_nose(d, "start"));
        assert!((facing - start - 9.0 * dt).abs() < 1e-9, "{start} {facing}");
        assert!(
            (end - start - d).abs() < 1e-9,
            "start clock: {start} → {end}"
        );
        assert_eq!(driven, (d / dt).round() as u32 - 9);

        let (start, facing, end, driven) = first_evasion(&mut nose_to_nose(d, "facing"));
        assert!((facing - start - 9.0 * dt).abs() < 1e-9, "{start} {facing}");
        assert!(
            (end - facing - d).abs() < 1e-9,
            "facing clock: {start} → {facing} → {end}"
        );
        assert_eq!(driven, (d / dt).round() as u32);
    }
}
