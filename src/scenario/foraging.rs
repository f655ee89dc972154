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
use super::raw::Doc;
use super::spec;

/// The checks between keys of a foraging scenario: the groups within the
/// swarm, and an arena the stations and robots fit in. `[world]` and
/// `[planning]` keys are accepted and ignored (a manifest's scenario text
/// holds them all).
/// `at(key)` locates a key (or its table) in the file.
pub(crate) fn check(
    s: &Scenario,
    written: &[&str],
    header: Option<&Location>,
    at: &dyn Fn(&str) -> Location,
) -> Vec<ScenarioError> {
    let Some(f) = &s.foraging else {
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
    if let Err(message) = crate::arena::layout::check_fits(f) {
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
            message,
        });
    }
    errors
}

/// The arena's key for a warehouse key, or the warehouse's for an arena
/// key, when one means the same thing.
fn counterpart(key: &str) -> Option<&'static str> {
    let (table, leaf) = key.split_once('.')?;
    let (other, leaf) = match (table, leaf) {
        ("world", "length") => ("foraging", "height"),
        ("foraging", "height") => ("world", "length"),
        ("world" | "planning", l) => ("foraging", l),
        ("foraging", l) => ("world", l),
        _ => return None,
    };
    let wanted = format!("{other}.{leaf}");
    spec::all().map(|s| s.key).find(|k| *k == wanted)
}

/// Refuses, in a scenario of one environment, the keys of the other: in the
/// arena (a `[foraging]` table), a `[world]` or `[planning]` value other than
/// its default (the arena would ignore it; a manifest's scenario text holds
/// the defaults) and any `[world]` or `[planning]` sweep axis (its runs would
/// all be the same); in the warehouse, a `foraging.*` sweep axis (it would
/// turn the sweep's runs into arena runs). The refused keys are taken out of
/// `doc`, so that no check of the wrong environment reports on them.
pub(super) fn check_environment(doc: &mut Doc, errors: &mut Vec<ScenarioError>) {
    let arena = doc.leaves.keys().any(|k| k.starts_with("foraging."));
    let warehouse_key = |k: &str| k.starts_with("world.") || k.starts_with("planning.");
    let hint = |key: &str| match counterpart(key) {
        Some(other) => format!("the key for that here is `{other}`"),
        None => "there is no such setting here".to_string(),
    };
    if arena {
        let defaults: std::collections::BTreeMap<String, toml::Value> =
            super::hash::flat_all(&Scenario::default())
                .into_iter()
                .collect();
        let refused: Vec<&'static str> = doc
            .leaves
            .iter()
            .filter(|(k, _)| warehouse_key(k))
            .filter(|(k, leaf)| {
                let canonical =
                    spec::find(k).and_then(|sp| super::validate::check_leaf(sp, leaf).ok());
                canonical.is_some_and(|v| defaults.get(**k) != Some(&v))
            })
            .map(|(k, _)| *k)
            .collect();
        for key in refused {
            let leaf = doc.leaves.remove(key).expect("listed above");
            errors.push(ScenarioError::Invalid {
                at: leaf.at,
                key: key.to_string(),
                message: format!(
                    "a key of the warehouse, and this scenario runs in the foraging arena (it has a [foraging] table), which would ignore it: {}",
                    hint(key)
                ),
            });
        }
    }
    let mut kept = Vec::new();
    for axis in std::mem::take(&mut doc.sweep) {
        let wrong = if arena {
            warehouse_key(&axis.key).then_some(
                "a key of the warehouse, and this scenario runs in the foraging arena (it has a [foraging] table): every value would give the same runs",
            )
        } else {
            axis.key.starts_with("foraging.").then_some(
                "a key of the foraging arena, and this scenario runs in the warehouse (it has no [foraging] table): the axis would turn its runs into arena runs",
            )
        };
        match wrong {
            Some(why) => errors.push(ScenarioError::Invalid {
                at: axis.at.clone(),
                key: super::error::sweep_key(&axis.key),
                message: format!("{why}; {}", hint(&axis.key)),
            }),
            None => kept.push(axis),
        }
    }
    doc.sweep = kept;
}
