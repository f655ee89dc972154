//! `aggression`: with probability ½ back off as `repel` (for 0.02 s);
//! otherwise stay put until the blocking robot has left the heading cone, for
//! at most the method's wait bound (default 5 s).

use super::{Active, Command, Phase, Sense, timed_cruise, unit_or};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Duration of the back-off, s (as `repel`'s default).
const BACK_OFF: f64 = 0.02;

pub fn start(action: u16, wait: f64, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Active {
    if rng.random_bool(0.5) {
        let away = unit_or(s.pos - s.conflict, -s.heading);
        Active::cruise(action, s.t, BACK_OFF, away)
    } else {
        Active {
            action,
            started: s.t,
            phase: Phase::Hold,
            until: s.t + wait,
            dir: s.heading,
            frozen: false,
        }
    }
}

pub fn step(a: &mut Active, s: &Sense<'_>) -> Command {
    match a.phase {
        Phase::Hold => {
            let still_blocking = s.blocker.is_some_and(|b| {
                let d = b - s.pos;
                let l = d.length();
                l <= s.frame.evade_distance && d.dot(s.heading) >= s.frame.cone_cos * l
            });
            if still_blocking && s.t + 1e-9 < a.until {
                Command::Stop
            } else {
                Command::Done
            }
        }
        _ => timed_cruise(a, s),
    }
}
