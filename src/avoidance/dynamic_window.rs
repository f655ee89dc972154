//! `dynamic_window:D`: for D s, at each decision, sample the velocities
//! reachable within one step's acceleration and take the one that best
//! combines progress toward the next waypoint with clearance from sensed
//! robots (and stored buckets when loaded) over a short horizon.

use super::{Active, Command, Sense, timed_cruise, unit_or};
use glam::DVec2;
use std::sync::LazyLock;

/// Directions of acceleration sampled (plus "keep the velocity").
const SAMPLES: usize = 16;
/// Look-ahead for clearance, s.
const HORIZON: f64 = 0.5;
/// Weight of clearance against progress.
const CLEARANCE_WEIGHT: f64 = 2.0;

/// The sampled directions, `SAMPLES` evenly spaced angles from 0, computed
/// once.
fn directions() -> &'static [DVec2; SAMPLES] {
    static DIRS: LazyLock<[DVec2; SAMPLES]> = LazyLock::new(|| {
        std::array::from_fn(|k| {
            DVec2::from_angle(std::f64::consts::TAU * k as f64 / SAMPLES as f64)
        })
    });
    &DIRS
}

pub fn start(action: u16, duration: f64, s: &Sense<'_>) -> Active {
    Active::cruise(action, s.t, duration, s.heading)
}

/// One decision: the best admissible velocity, or Done when D has passed.
pub fn step(a: &mut Active, s: &Sense<'_>, speed: f64, dt: f64) -> Command {
    if timed_cruise(a, s) == Command::Done {
        return Command::Done;
    }
    let v_now = s.heading * speed;
    let goal_dir = s
        .target
        .map_or(s.heading, |t| unit_or(t - s.pos, s.heading));
    let dv = s.frame.a_max * dt;
    // Gap to the nearest sensed obstacle if the robot kept velocity `v` for `h` s, u
    // (one square root for the nearest: the root and the subtraction keep
    // order, so this is the least gap, bit for bit).
    let gap = |v: DVec2, h: f64| {
        let p = s.pos + v * h;
        s.robots()
            .iter()
            .chain(if s.loaded { s.buckets() } else { &[] })
            .map(|&q| q.distance_squared(p))
            .fold(f64::INFINITY, f64::min)
            .sqrt()
            - 2.0 * s.frame.robot_radius
    };
    // Admissible: no overlap after the next step; score: clearance over the horizon.
    let clearance = |v: DVec2| {
        if gap(v, dt) <= 0.0 {
            f64::NEG_INFINITY
        } else {
            (gap(v, HORIZON) / s.frame.evade_distance).clamp(-1.0, 1.0)
        }
    };
    let mut best = (f64::NEG_INFINITY, v_now);
    for k in 0..=SAMPLES {
        let mut v = if k == SAMPLES {
            v_now
        } else {
            v_now + directions()[k] * dv
        };
        if v.length() > s.frame.v_max {
            v = v.normalize() * s.frame.v_max;
        }
        let score = v.dot(goal_dir) / s.frame.v_max + CLEARANCE_WEIGHT * clearance(v);
        if score > best.0 {
            best = (score, v);
        }
    }
    a.dir = unit_or(best.1, s.heading);
    Command::Steer(best.1)
}
