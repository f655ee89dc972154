//! The validated scenario: every parameter of a run, typed, with its default.
//!
//! `Scenario` is the only way into the simulation. It is produced from a TOML
//! file (plus `--set` overrides) by `scenario::load`, or from `Default` for the
//! built-in world. Every field is the scenario key of the same dotted name
//! (`world.robot_radius`, `learning.a0`): its unit, description and allowed
//! values are in the parameter table `scenario::PARAMS`, the one source that
//! validation, `broth defaults` and these docs use; the defaults are in the
//! `Default` impls below. Closed sets are enums, parsed once by validation:
//! the action set is `Vec<Method>`, the selectors are `SelectorSpec`s
//! resolved against it, the reward and A0 estimator are `RewardKind` and
//! `A0Estimator`. Fields are public for reading; a changed scenario goes
//! through `scenario::with_value`, which validates it again.

use crate::avoidance::Method;
use crate::learning::{A0Estimator, LearningDefaults, RewardKind, SelectorSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One complete, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// `name` in `PARAMS`.
    pub name: String,
    /// `duration` in `PARAMS`.
    pub duration: f64,
    /// `warmup` in `PARAMS`.
    pub warmup: f64,
    /// `dt` in `PARAMS`.
    pub dt: f64,
    /// `seed` in `PARAMS`.
    pub seed: u64,
    /// `seeds` in `PARAMS`.
    pub seeds: Seeds,
    /// The `[world]` table.
    pub world: WorldParams,
    /// The `[planning]` table.
    pub planning: PlanningParams,
    /// The `[avoidance]` table.
    pub avoidance: AvoidanceParams,
    /// The `[learning]` table.
    pub learning: LearningParams,
    /// The `[foraging]` table (default none: the warehouse). Present when
    /// the file has one; then `world` and `planning` are unused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub foraging: Option<super::foraging::ForagingParams>,
    /// The `[sweep]` table: dotted scalar key -> its checked values to cross (default empty).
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

/// Path planning (docs/model.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanningParams {
    /// `planning.crowding_cost` in `PARAMS`.
    pub crowding_cost: f64,
}

/// Conflicts and the avoidance action set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AvoidanceParams {
    /// `avoidance.evade_distance` in `PARAMS`.
    pub evade_distance: f64,
    /// `avoidance.cone_half_angle` in `PARAMS`.
    pub cone_half_angle: f64,
    /// `avoidance.vicinity` in `PARAMS`.
    pub vicinity: f64,
    /// `avoidance.stuck_decisions` in `PARAMS`.
    pub stuck_decisions: u32,
    /// `avoidance.actions` in `PARAMS`.
    pub actions: Vec<Method>,
    /// `avoidance.selector` in `PARAMS`.
    pub selector: SelectorSpec,
    /// `avoidance.groups` in `PARAMS`.
    pub groups: Vec<GroupParams>,
}

/// One `[[avoidance.groups]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupParams {
    /// Robots in the group.
    pub robots: u32,
    /// The group's selector, resolved like `avoidance.selector`.
    pub selector: SelectorSpec,
}

/// Learners and rewards (docs/model.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearningParams {
    /// `learning.reward` in `PARAMS`.
    pub reward: RewardKind,
    /// `learning.a0` in `PARAMS`.
    pub a0: A0Estimator,
    /// `learning.alpha` in `PARAMS`.
    pub alpha: f64,
    /// `learning.epsilon` in `PARAMS`.
    pub epsilon: f64,
    /// `learning.tau` in `PARAMS`.
    pub tau: f64,
    /// `learning.gamma` in `PARAMS`.
    pub gamma: f64,
    /// `learning.window` in `PARAMS`.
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

impl LearningParams {
    /// The parameters the `q_learning` and `ctql` selectors take from `[learning]`.
    pub fn selector_params(&self) -> LearningDefaults {
        LearningDefaults {
            alpha: self.alpha,
            epsilon: self.epsilon,
            tau: self.tau,
            gamma: self.gamma,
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
            actions: vec![Method::Original],
            selector: SelectorSpec::default(),
            groups: Vec::new(),
        }
    }
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            reward: RewardKind::Ei,
            a0: A0Estimator::Zero,
            alpha: 0.05,
            epsilon: 0.02,
            tau: 10.0,
            gamma: 0.0,
            window: 0,
        }
    }
}
