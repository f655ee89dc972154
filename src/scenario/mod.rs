//! Scenario files: the TOML schema, validation into a typed `Scenario`, overrides, errors, and the scenario's names.
//!
//! A file goes `raw` (text with spans, flattened to dotted leaves) →
//! `overrides` (`--set`) → `validate` (each leaf against the table in
//! `spec`, assembled into a typed `Scenario`) → `relations` (rules between
//! keys, selectors against the action set, the world fit) → `sweep` (every
//! sweep value checked as an override). `load` drives it; `hash` names the
//! result (`scenario_hash`, `run_id`, the flat parameter columns).
mod defaults;
mod environment;
mod error;
pub mod foraging;
mod hash;
mod load;
mod overrides;
mod params;
mod raw;
mod relations;
mod spec;
mod sweep;
#[cfg(test)]
mod tests;
mod validate;
mod value;

pub use crate::arena::{ForagingParams, MethodClock};
pub use defaults::defaults_toml;
pub use error::{Location, ScenarioError, ScenarioErrors};
#[cfg(test)]
use hash::canonical_text;
#[cfg(test)]
use hash::flat_all;
pub use hash::{flat_params, run_id, scenario_hash};
pub use load::{builtin, load, load_str, with_value};
pub use params::*;
pub use raw::{BUILTIN, OVERRIDE};
pub use spec::{
    Bound, FORAGING_PARAMS, Kind, MAX_ARENA_ROBOTS, MAX_AXIS_VALUES, MAX_DURATION, MAX_EVADE_RADII,
    MAX_MAP_SIDE, MAX_PLAN_RUNS, MAX_RADIUS, MAX_STOCK_LETTERS, MAX_VICINITY, MAX_WAYPOINTS,
    MIN_DT, PARAMS, ParamSpec,
};
