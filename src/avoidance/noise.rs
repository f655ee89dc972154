//! `noise:D`: move toward a uniformly random direction for D s.

use super::{Active, Sense};
use glam::DVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub fn start(action: u16, duration: f64, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Active {
    let angle = rng.random_range(0.0..std::f64::consts::TAU);
    Active::cruise(action, s.t, duration, DVec2::from_angle(angle))
}
