//! `repel:D`: move straight away from the conflicting robot for D s.

use super::{Active, Sense, unit_or};

pub fn start(action: u16, duration: f64, s: &Sense<'_>) -> Active {
    let away = unit_or(s.pos - s.conflict, -s.heading);
    Active::cruise(action, s.t, duration, away)
}
