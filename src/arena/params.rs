//! The arena's parameters: the `[foraging]` table of a scenario.
//!
//! Each field is the scenario key `foraging.<field>`; its unit, description
//! and allowed values are in `scenario::FORAGING_PARAMS`. The struct lives
//! here, below `scenario`, so that the arena's layout and the engine read it without
//! depending on the scenario loader.

use serde::{Deserialize, Serialize};

/// The foraging arena (see `crate::foraging` and docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForagingParams {
    /// Number of robots (default 4).
    pub robots: u32,
    /// Table width (x), cm (default 150).
    pub width: f64,
    /// Table depth (y), cm (default 80).
    pub height: f64,
    /// Item stations (default 11).
    pub stations: u32,
    /// Station radius, cm (default 4).
    pub station_radius: f64,
    /// Robot radius, cm (default 3.25).
    pub robot_radius: f64,
    /// Top linear speed, cm/s (default 25).
    pub max_velocity: f64,
    /// Linear acceleration, cm/s² (default 100).
    pub max_acceleration: f64,
    /// Time of a 180° turn in place at full angular speed, s (default 0.48).
    pub turn_time: f64,
    /// Radius of the lit home area round the bottom-left corner, cm (default 20).
    pub home_radius: f64,
    /// Height of the lamp above the home corner, cm (default 60).
    pub lamp_height: f64,
    /// Range of the proximity ring beyond the body, cm (default 6).
    pub sensor_range: f64,
    /// Mean time between random heading changes while wandering, s (default 2).
    pub wander_interval: f64,
    /// Largest random heading change while wandering, rad (default 1.2).
    pub wander_angle: f64,
    /// Time driven straight after turning away from a wall or station, s (default 0.6).
    pub escape_time: f64,
    /// Time a robot stands still after bumping into another robot, s (default 0.2).
    pub collision_penalty: f64,
    /// When a running method's time starts counting (default `start`).
    pub method_clock: MethodClock,
}

/// When a method's duration starts counting in the arena
/// (`foraging.method_clock`): the robot turns in place to the method's
/// direction before it drives off, and the paper does not say whether its
/// "BestEvade for 500 ms" counts that turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodClock {
    /// From the conflict: the turn in place is part of the method's time.
    #[default]
    Start,
    /// From when the robot faces the method's direction: a decision in
    /// which the robot only turns in place toward it does not count.
    Facing,
}

impl MethodClock {
    /// Every clock, in the order of `NAMES`.
    pub const ALL: [MethodClock; 2] = [MethodClock::Start, MethodClock::Facing];
    /// The names `foraging.method_clock` accepts, in the order of `ALL`
    /// (the names serde reads and writes).
    pub const NAMES: [&'static str; 2] = ["start", "facing"];

    /// The clock's scenario name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl Default for ForagingParams {
    fn default() -> Self {
        ForagingParams {
            robots: 4,
            width: 150.0,
            height: 80.0,
            stations: 11,
            station_radius: 4.0,
            robot_radius: 3.25,
            max_velocity: 25.0,
            max_acceleration: 100.0,
            turn_time: 0.48,
            home_radius: 20.0,
            lamp_height: 60.0,
            sensor_range: 6.0,
            wander_interval: 2.0,
            wander_angle: 1.2,
            escape_time: 0.6,
            collision_penalty: 0.2,
            method_clock: MethodClock::Start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `NAMES` are the names serde reads and writes.
    #[test]
    fn method_clock_names_are_serde_names() {
        for c in MethodClock::ALL {
            let text = toml::Value::try_from(c).unwrap();
            assert_eq!(text.as_str(), Some(c.name()));
            let back: MethodClock = text.try_into().unwrap();
            assert_eq!(back, c);
        }
    }
}
