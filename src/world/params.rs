//! The warehouse's parameters: the `[world]` table of a scenario.
//!
//! Each field is the scenario key `world.<field>`; its unit, description and
//! allowed values are in the parameter table `scenario::PARAMS`, and
//! validation there guarantees them before a `WorldParams` reaches the world.
//! The struct lives here, below `scenario`, so that the world, its layout and
//! the allocator read it without depending on the scenario loader.

use serde::{Deserialize, Serialize};

/// The warehouse (see `world::layout` for how it is laid out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// `world.width` in `PARAMS`.
    pub width: f64,
    /// `world.length` in `PARAMS`.
    pub length: f64,
    /// `world.scale` in `PARAMS`.
    pub scale: f64,
    /// `world.robots` in `PARAMS`.
    pub robots: u32,
    /// `world.robot_radius` in `PARAMS`.
    pub robot_radius: f64,
    /// `world.bucket_radius` in `PARAMS`.
    pub bucket_radius: f64,
    /// `world.station_radius` in `PARAMS`.
    pub station_radius: f64,
    /// `world.tolerance` in `PARAMS`.
    pub tolerance: f64,
    /// `world.max_velocity` in `PARAMS`.
    pub max_velocity: f64,
    /// `world.max_acceleration` in `PARAMS`.
    pub max_acceleration: f64,
    /// `world.buckets` in `PARAMS`.
    pub buckets: u32,
    /// `world.bucket_capacity` in `PARAMS`.
    pub bucket_capacity: u32,
    /// `world.word_stations` in `PARAMS`.
    pub word_stations: u32,
    /// `world.word_station_capacity` in `PARAMS`.
    pub word_station_capacity: u32,
    /// `world.letter_stations` in `PARAMS`.
    pub letter_stations: u32,
    /// `world.letter_station_capacity` in `PARAMS`.
    pub letter_station_capacity: u32,
    /// `world.station_robots` in `PARAMS`.
    pub station_robots: u32,
    /// `world.letters_per_delivery` in `PARAMS`.
    pub letters_per_delivery: u32,
    /// `world.bundle_size` in `PARAMS`.
    pub bundle_size: u32,
    /// `world.pickup_time` in `PARAMS`.
    pub pickup_time: f64,
    /// `world.letter_time` in `PARAMS`.
    pub letter_time: f64,
    /// `world.word_completion_time` in `PARAMS`.
    pub word_completion_time: f64,
    /// `world.bundle_time` in `PARAMS`.
    pub bundle_time: f64,
    /// `world.collision_penalty` in `PARAMS`.
    pub collision_penalty: f64,
    /// `world.initial_inventory` in `PARAMS`.
    pub initial_inventory: f64,
    /// `world.colors` in `PARAMS`.
    pub colors: u32,
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            width: 200.0,
            length: 300.0,
            scale: 1.0,
            robots: 20,
            robot_radius: 4.0,
            bucket_radius: 4.0,
            station_radius: 5.0,
            tolerance: 2.5,
            max_velocity: 50.0,
            max_acceleration: 100.0,
            buckets: 68,
            bucket_capacity: 52,
            word_stations: 7,
            word_station_capacity: 7,
            letter_stations: 3,
            letter_station_capacity: 7,
            station_robots: 0,
            letters_per_delivery: 1,
            bundle_size: 4,
            pickup_time: 0.5,
            letter_time: 2.0,
            word_completion_time: 5.0,
            bundle_time: 3.0,
            collision_penalty: 0.5,
            initial_inventory: 0.8,
            colors: 16,
        }
    }
}
