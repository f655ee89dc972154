//! The `[foraging]` table: the parameters of the Krembot foraging arena, their
//! key specs (unit, doc, allowed values) and the checks between them.
//!
//! A scenario whose file has a `[foraging]` table (even an empty one) runs in
//! the arena instead of the warehouse; it then reads `[avoidance]` and
//! `[learning]` as the warehouse does and has no use for `[world]` and
//! `[planning]`. The two environments' keys are kept apart
//! ([`check_environment`]): a key of the other one is refused, naming the
//! key that does the job here. Lengths are in cm.

use super::error::{Location, ScenarioError};
use super::params::Scenario;

/// The checks between keys of a foraging scenario: the groups within the
/// swarm, and an arena the stations and robots fit in. The scenario has
/// no `[world]` and `[planning]` tables (`Setting::Arena`).
/// `at(key)` locates a key (or its table) in the file.
pub(crate) fn check(
    s: &Scenario,
    written: &[&str],
    header: Option<&Location>,
    at: &dyn Fn(&str) -> Location,
) -> Vec<ScenarioError> {
    let Some(f) = s.foraging() else {
        return Vec::new();
    };
    let mut errors = Vec::new();
    let grouped: u64 = s.avoidance.groups.iter().map(|g| u64::from(g.robots)).sum();
    if grouped > u64::from(f.robots) {
        errors.push(ScenarioError::Invalid {
            at: at("avoidance.groups"),
            key: "avoidance.groups".into(),
            message: format!(
                "the groups hold {grouped} robots, more than foraging.robots = {}; \
                 the group sizes must sum to at most the number of robots",
                f.robots
            ),
        });
    }
    if let Err(e) = crate::arena::layout::check_fits(f) {
        errors.push(ScenarioError::Invalid {
            at: header
                .cloned()
                .or_else(|| {
                    written
                        .iter()
                        .find(|k| k.starts_with("foraging."))
                        .map(|k| at(k))
                })
                .unwrap_or_else(|| at("foraging")),
            key: "foraging".into(),
            message: e.to_string(),
        });
    }
    errors
}
