//! `best_evade:D`: head for the most vacant direction — the bisector of the
//! widest free angular gap among nearby robots, stored buckets when loaded,
//! and walls — at full speed for D s.

use super::{Active, Sense};
use glam::DVec2;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

pub fn start(action: u16, duration: f64, s: &Sense<'_>) -> Active {
    Active::cruise(action, s.t, duration, most_vacant_direction(s))
}

/// The bisector of the widest angular gap between sensed obstacles; the
/// current heading when nothing is sensed.
pub fn most_vacant_direction(s: &Sense<'_>) -> DVec2 {
    let mut angles: Vec<f64> = Vec::with_capacity(s.robots.len() + s.buckets.len() + 4);
    let bearing = |p: DVec2| {
        let d = p - s.pos;
        d.y.atan2(d.x)
    };
    angles.extend(s.robots.iter().map(|&p| bearing(p)));
    if s.loaded {
        angles.extend(s.buckets.iter().map(|&p| bearing(p)));
    }
    let r = s.sense_radius;
    if s.pos.x < r {
        angles.push(PI);
    }
    if s.pos.x > s.width - r {
        angles.push(0.0);
    }
    if s.pos.y < r {
        angles.push(-FRAC_PI_2);
    }
    if s.pos.y > s.length - r {
        angles.push(FRAC_PI_2);
    }
    if angles.is_empty() {
        return s.heading;
    }
    angles.sort_by(f64::total_cmp);
    // The gap after the last angle wraps around to the first.
    let mut best = (
        angles[0] + TAU - angles[angles.len() - 1],
        angles[angles.len() - 1],
    );
    for w in angles.windows(2) {
        let gap = w[1] - w[0];
        if gap > best.0 {
            best = (gap, w[0]);
        }
    }
    DVec2::from_angle(best.1 + best.0 / 2.0)
}
