//! The validated scenario: every parameter of a run, with units and defaults.
//!
//! `Scenario` is the only way into the simulation. It is produced from a TOML
//! file (plus `--set` overrides) by `scenario::load`, or from `Default` for the
//! built-in world. Field docs give the unit and the default; the allowed ranges
//! live in the parameter table in `scenario::spec`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One complete, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Free-form name of the scenario (default "default").
    pub name: String,
    /// Simulated length of a run, s (default 600.0).
    pub duration: f64,
    /// Start of the measurement window, s (default 0.0); the window is [warmup, duration].
    pub warmup: f64,
    /// Fixed time step, s (default 0.01).
    pub dt: f64,
    /// Seed of the run's RNG tree (default 0).
    pub seed: u64,
    /// Seeds a sweep crosses with its `[sweep]` keys (default: just `seed`).
    /// In a file either a count `seeds = 60` (seeds 0..59) or a list.
    pub seeds: Seeds,
    pub world: WorldParams,
    pub planning: PlanningParams,
    pub avoidance: AvoidanceParams,
    pub learning: LearningParams,
    /// The foraging arena (default none: the warehouse). Present when the
    /// file has a `[foraging]` table; then `world` and `planning` are unused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub foraging: Option<super::foraging::ForagingParams>,
    /// Sweep axes: dotted scenario key -> values to cross (default empty).
    pub sweep: BTreeMap<String, Vec<toml::Value>>,
}

/// Seeds of a sweep: a count (0..n) or an explicit list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Seeds {
    Count(u64),
    List(Vec<u64>),
}

impl Seeds {
    /// The seeds, in order.
    pub fn to_vec(&self) -> Vec<u64> {
        match self {
            Seeds::Count(n) => (0..*n).collect(),
            Seeds::List(v) => v.clone(),
        }
    }
}

/// The warehouse (see `world::layout` for how it is laid out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// Map width (x, across), u (default 200.0).
    pub width: f64,
    /// Map length (y, along), u (default 300.0). Multiplied by `scale`.
    pub length: f64,
    /// Layout scale (default 1.0): multiplies the map length, the buckets and
    /// the stations (stations stay on the two long edges at the same spacing),
    /// so `scale = robots / 20` keeps the default density.
    pub scale: f64,
    /// Number of robots (default 20).
    pub robots: u32,
    /// Robot radius, u (default 4.0).
    pub robot_radius: f64,
    /// Bucket radius, u (default 4.0).
    pub bucket_radius: f64,
    /// Station radius, u (default 5.0).
    pub station_radius: f64,
    /// Reach tolerance for pickup, arrival, etc., u (default 2.5).
    pub tolerance: f64,
    /// Maximum speed, u/s (default 50.0).
    pub max_velocity: f64,
    /// Maximum acceleration, u/s² (default 100.0).
    pub max_acceleration: f64,
    /// Number of buckets before scaling (default 68).
    pub buckets: u32,
    /// Letters a bucket holds (default 52).
    pub bucket_capacity: u32,
    /// Word stations before scaling (default 7).
    pub word_stations: u32,
    /// Open words per word station (default 7).
    pub word_station_capacity: u32,
    /// Letter stations before scaling (default 3).
    pub letter_stations: u32,
    /// Bundles a letter station holds (default 7).
    pub letter_station_capacity: u32,
    /// Robots the allocator sends to one station at a time, 0 = no limit (default 0).
    pub station_robots: u32,
    /// Letters one delivery places, 0 = all the bucket can serve (default 1).
    pub letters_per_delivery: u32,
    /// Identical letters per bundle (default 4).
    pub bundle_size: u32,
    /// Bucket pickup / set-down time, s (default 0.5).
    pub pickup_time: f64,
    /// Time to put one letter from a bucket into a word, s (default 2.0).
    pub letter_time: f64,
    /// Time a word station is busy after a word completes, s (default 5.0).
    pub word_completion_time: f64,
    /// Time to move one bundle from a letter station into a bucket, s (default 3.0).
    pub bundle_time: f64,
    /// Time a robot is blocked after a physical collision, s (default 0.5).
    pub collision_penalty: f64,
    /// Fraction of the total bucket capacity filled at the start (default 0.8).
    pub initial_inventory: f64,
    /// Number of letter colours (default 16), drawn with weights ∝ 1/k.
    pub colors: u32,
}

/// Path planning (docs/model.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanningParams {
    /// Extra A* distance for entering a waypoint another robot stands on or heads to, u (default 40).
    pub crowding_cost: f64,
}

/// Conflicts and the avoidance action set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AvoidanceParams {
    /// Conflict distance, in robot radii (default 2.3).
    pub evade_distance: f64,
    /// Half-angle of the heading cone in which a robot is a conflict, rad (default π/4 + 0.5).
    pub cone_half_angle: f64,
    /// Radius counting n_a at a conflict, in evade distances (default 3.0).
    pub vicinity: f64,
    /// Consecutive refused decisions after which a robot is stuck (default 3).
    pub stuck_decisions: u32,
    /// The action set: avoidance method strings (default ["original"]).
    pub actions: Vec<String>,
    /// The selector string (default "fixed:0").
    pub selector: String,
    /// Per-group selectors (default none): the first group's `robots` robots
    /// (lowest ids) use its selector, the next group the following ones, and
    /// so on; robots in no group use `selector`.
    pub groups: Vec<GroupParams>,
}

/// One `[[avoidance.groups]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupParams {
    /// Robots in the group.
    pub robots: u32,
    /// The group's selector string.
    pub selector: String,
}

/// Learners and rewards (docs/model.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearningParams {
    /// Reward: "ei" or "aei" (default "ei").
    pub reward: String,
    /// A0 estimator for AEI (default "zero").
    pub a0: String,
    /// Q-learning rate (default 0.05).
    pub alpha: f64,
    /// Exploration rate (default 0.02).
    pub epsilon: f64,
    /// CTQL time constant, s (default 10.0).
    pub tau: f64,
    /// CTQL discount (default 0.0).
    pub gamma: f64,
    /// Cycles averaged into the reward, 0 = no averaging (default 0).
    pub window: u32,
}

impl Scenario {
    /// Number of robots of the run, in whichever environment it runs.
    pub fn robots(&self) -> u32 {
        match &self.foraging {
            Some(f) => f.robots,
            None => self.world.robots,
        }
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "default".to_string(),
            duration: 600.0,
            warmup: 0.0,
            dt: 0.01,
            seed: 0,
            seeds: Seeds::List(vec![0]),
            world: WorldParams::default(),
            planning: PlanningParams::default(),
            avoidance: AvoidanceParams::default(),
            learning: LearningParams::default(),
            foraging: None,
            sweep: BTreeMap::new(),
        }
    }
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

impl Default for PlanningParams {
    fn default() -> Self {
        PlanningParams {
            crowding_cost: 40.0,
        }
    }
}

impl Default for AvoidanceParams {
    fn default() -> Self {
        AvoidanceParams {
            evade_distance: 2.3,
            cone_half_angle: std::f64::consts::FRAC_PI_4 + 0.5,
            vicinity: 3.0,
            stuck_decisions: 3,
            actions: vec!["original".to_string()],
            selector: "fixed:0".to_string(),
            groups: Vec::new(),
        }
    }
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            reward: "ei".to_string(),
            a0: "zero".to_string(),
            alpha: 0.05,
            epsilon: 0.02,
            tau: 10.0,
            gamma: 0.0,
            window: 0,
        }
    }
}
