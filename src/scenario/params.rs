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

use crate::avoidance::{CollisionRule, Method};
pub use crate::learning::LearningParams;
use crate::learning::SelectorSpec;
pub use crate::world::WorldParams;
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
    /// `clock` in `PARAMS`.
    pub clock: Clock,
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
    pub foraging: Option<crate::arena::ForagingParams>,
    /// The `[sweep]` table: dotted scalar key -> its checked values to cross (default empty).
    pub sweep: BTreeMap<String, Vec<toml::Value>>,
}

/// How the warehouse's time advances (`clock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// The original simulator's: a variable step from one update to the
    /// next, to the earliest pending event of any robot or station, never
    /// shorter than (tolerance / 3) / v_max nor longer than 1.8 robot radii
    /// at top speed.
    Events,
    /// A fixed step of `dt` s.
    Fixed,
}

impl Clock {
    /// Every clock, in the order of `NAMES`.
    pub const ALL: [Clock; 2] = [Clock::Events, Clock::Fixed];
    /// The names `clock` accepts, in the order of `ALL`.
    pub const NAMES: [&'static str; 2] = ["events", "fixed"];

    /// The clock's scenario name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The clock with this scenario name, if there is one.
    pub fn from_name(s: &str) -> Option<Clock> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
    }
}

impl Serialize for Clock {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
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
    /// `avoidance.collision_rule` in `PARAMS`.
    pub collision_rule: CollisionRule,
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

impl Scenario {
    /// Number of robots of the run, in whichever environment it runs.
    pub fn robots(&self) -> u32 {
        match &self.foraging {
            Some(f) => f.robots,
            None => self.world.robots,
        }
    }

    /// The key of the first selector whose actions come from outside the
    /// engine (`external`): `avoidance.selector` or
    /// `avoidance.groups[i].selector`; None when every robot's selector is
    /// built in.
    pub fn external_selector(&self) -> Option<String> {
        let external = |s: &SelectorSpec| *s.selector() == crate::learning::Selector::External;
        if let Some(i) = self
            .avoidance
            .groups
            .iter()
            .position(|g| external(&g.selector))
        {
            return Some(format!("avoidance.groups[{i}].selector"));
        }
        external(&self.avoidance.selector).then(|| "avoidance.selector".to_string())
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "default".to_string(),
            duration: 600.0,
            warmup: 0.0,
            dt: 0.01,
            clock: Clock::Events,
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
            collision_rule: CollisionRule::Freeze,
            actions: vec![Method::Original],
            selector: SelectorSpec::default(),
            groups: Vec::new(),
        }
    }
}
