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
//! `A0Estimator`. Where the run happens is a [`Setting`]: the warehouse
//! with its `[world]` and `[planning]` tables, or the foraging arena with
//! its `[foraging]` table, never both. Fields are read through accessors; a
//! changed scenario goes through `scenario::with_value`, which validates it
//! again, so a `Scenario` is always one that validation accepted.

use crate::avoidance::{CollisionRule, Method};
pub use crate::learning::LearningParams;
use crate::learning::SelectorSpec;
pub use crate::world::WorldParams;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One complete, validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    pub(super) name: String,
    pub(super) duration: f64,
    pub(super) warmup: f64,
    pub(super) dt: f64,
    pub(super) clock: Clock,
    pub(super) seed: u64,
    pub(super) seeds: Seeds,
    /// The environment and its own tables (`[world]` and `[planning]`, or
    /// `[foraging]`), written at the top level of the scenario's table.
    #[serde(flatten)]
    pub(super) setting: Setting,
    pub(super) avoidance: AvoidanceParams,
    pub(super) learning: LearningParams,
    /// Dotted scalar key -> its checked values to cross.
    pub(super) sweep: BTreeMap<String, Vec<toml::Value>>,
}

/// Where a scenario runs, with the tables only that environment reads.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Setting {
    /// The warehouse (a scenario without a `[foraging]` table).
    Warehouse {
        /// The `[world]` table.
        world: WorldParams,
        /// The `[planning]` table.
        planning: PlanningParams,
    },
    /// The foraging arena (a scenario with a `[foraging]` table, even an
    /// empty one).
    Arena {
        /// The `[foraging]` table.
        foraging: crate::arena::ForagingParams,
    },
}

impl Scenario {
    /// `name` in `PARAMS`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `duration` in `PARAMS`: simulated seconds of the run.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// `warmup` in `PARAMS`.
    pub fn warmup(&self) -> f64 {
        self.warmup
    }

    /// `dt` in `PARAMS`.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// `clock` in `PARAMS`.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// `seed` in `PARAMS`: the seed of this run.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// `seeds` in `PARAMS`: the seeds a sweep runs.
    pub fn seeds(&self) -> &Seeds {
        &self.seeds
    }

    /// Where the scenario runs, with that environment's tables.
    pub fn setting(&self) -> &Setting {
        &self.setting
    }

    /// The `[world]` table, when the scenario runs in the warehouse.
    pub fn world(&self) -> Option<&WorldParams> {
        match &self.setting {
            Setting::Warehouse { world, .. } => Some(world),
            Setting::Arena { .. } => None,
        }
    }

    /// The `[planning]` table, when the scenario runs in the warehouse.
    pub fn planning(&self) -> Option<&PlanningParams> {
        match &self.setting {
            Setting::Warehouse { planning, .. } => Some(planning),
            Setting::Arena { .. } => None,
        }
    }

    /// The `[foraging]` table, when the scenario runs in the arena.
    pub fn foraging(&self) -> Option<&crate::arena::ForagingParams> {
        match &self.setting {
            Setting::Arena { foraging } => Some(foraging),
            Setting::Warehouse { .. } => None,
        }
    }

    /// The `[avoidance]` table.
    pub fn avoidance(&self) -> &AvoidanceParams {
        &self.avoidance
    }

    /// The `[learning]` table.
    pub fn learning(&self) -> &LearningParams {
        &self.learning
    }

    /// The `[sweep]` table: dotted scalar key -> its checked values to
    /// cross (empty for a single run).
    pub fn sweep(&self) -> &BTreeMap<String, Vec<toml::Value>> {
        &self.sweep
    }

    /// This scenario as the base of another plan: the same run, with other
    /// seeds and sweep axes (each value of which validation checked).
    pub(crate) fn with_plan(
        &self,
        seeds: Seeds,
        sweep: BTreeMap<String, Vec<toml::Value>>,
    ) -> Scenario {
        Scenario {
            seeds,
            sweep,
            ..self.clone()
        }
    }

    /// This scenario for another seed (`seeds` becomes that one seed, as a
    /// scenario file without `seeds` has it). Any `u64` runs: a file's seeds
    /// stop at `i64::MAX` only because TOML integers are signed, and the
    /// scenario's canonical text keeps the bits of larger ones.
    pub fn with_seed(&self, seed: u64) -> Scenario {
        Scenario {
            seed,
            seeds: Seeds::List(vec![seed]),
            ..self.clone()
        }
    }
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
        match &self.setting {
            Setting::Arena { foraging } => foraging.robots,
            Setting::Warehouse { world, .. } => world.robots,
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
            setting: Setting::Warehouse {
                world: WorldParams::default(),
                planning: PlanningParams::default(),
            },
            avoidance: AvoidanceParams::default(),
            learning: LearningParams::default(),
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
