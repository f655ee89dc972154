//! `original`: the original simulator's default method.
//!
//! A best-evade cruise at full speed for the time it takes to clear one
//! radius, `(√(2·a_max·r + v_max²) − v_max)/(2·a_max)` (≈ 0.037 s by default).
//! When a cruise ends: if the next waypoint is occupied, with probability
//! 0.9 the robot *keeps its motion* (it goes on driving in its evade
//! direction; it does not brake, only a physical collision stops it) and
//! looks again at its next decision, the next update: a wait sets no timer
//! of its own. While the waypoint stays occupied the waits are geometric,
//! 9 further looks on average, one update each. Otherwise it re-aims at the
//! waypoint and, with probability 0.75, leaves avoidance; else it cruises
//! again in the most vacant direction.

use super::best_evade::most_vacant_direction;
use super::{Active, Command, Phase, Sense, unit_or};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Probability of waiting while the next waypoint is occupied.
pub const P_WAIT: f64 = 0.9;
/// Probability of leaving avoidance after re-aiming.
pub const P_LEAVE: f64 = 0.75;

/// Cruise time that clears one robot radius from standstill at full acceleration, s.
pub fn cruise_time(s: &Sense<'_>) -> f64 {
    let (a, v, r) = (s.frame.a_max, s.frame.v_max, s.frame.robot_radius);
    ((2.0 * a * r + v * v).sqrt() - v) / (2.0 * a)
}

pub fn start(action: u16, s: &Sense<'_>) -> Active {
    Active::cruise(action, s.t, cruise_time(s), most_vacant_direction(s))
}

pub fn step(a: &mut Active, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Command {
    if s.t + 1e-9 < a.until {
        return Command::Move(a.dir);
    }
    if s.target_occupied && rng.random_bool(P_WAIT) {
        // The target is still occupied: keep the motion (the evade
        // direction at full speed) and look again at the next decision,
        // the next update (a wait has no duration of its own).
        a.phase = Phase::Wait;
        a.until = s.t;
        return Command::Move(a.dir);
    }
    // Re-aim at the next waypoint, then leave or cruise again.
    if let Some(t) = s.target {
        a.dir = unit_or(t - s.pos, s.heading);
    }
    if rng.random_bool(P_LEAVE) {
        Command::Done
    } else {
        let started = a.started;
        *a = Active::cruise(a.action, s.t, cruise_time(s), most_vacant_direction(s));
        a.started = started;
        Command::Move(a.dir)
    }
}
