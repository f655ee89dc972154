//! The two environments' key sets: the warehouse's (`[world]`, `[planning]`)
//! and the foraging arena's (`[foraging]`), each refused in a scenario of the
//! other, with the key that does the job there.

use super::error::ScenarioError;
use super::params::Scenario;
use super::raw::Doc;
use super::spec;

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
