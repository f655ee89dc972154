//! Sweep axes: each a scalar key whose every value must give a valid scenario, and the size of the plan.

use super::error::{Location, ScenarioError, describe_value, sweep_key};
use super::params::{Scenario, Seeds};
use super::raw::{Axis, Leaf};
use super::spec::{self, quoted_list};
use super::validate::{build, check_leaf};
use std::collections::BTreeMap;
use toml::Value;

/// The error for a sweep plan (the axes crossed with the seeds) of more than
/// `MAX_PLAN_RUNS` runs, placed at `at` (where `seeds` is written).
pub(super) fn check_plan(
    s: &Scenario,
    sweep: &BTreeMap<String, Vec<Value>>,
    at: Location,
) -> Option<ScenarioError> {
    let seeds = match &s.seeds {
        Seeds::Count(n) => u128::from(*n),
        Seeds::List(v) => v.len() as u128,
    };
    let runs = sweep
        .values()
        .fold(seeds, |n, v: &Vec<Value>| n.saturating_mul(v.len() as u128));
    if runs > spec::MAX_PLAN_RUNS {
        let axes: Vec<String> = sweep
            .iter()
            .map(|(k, v)| format!("{k}: {}", v.len()))
            .collect();
        return Some(ScenarioError::Invalid {
            at,
            key: "seeds".into(),
            message: format!(
                "the sweep plan has {runs} runs ({seeds} seeds × {}); at most {} are allowed: \
                     split it into several sweeps",
                if axes.is_empty() {
                    "no axes".to_string()
                } else {
                    axes.join(" × ")
                },
                spec::MAX_PLAN_RUNS
            ),
        });
    }
    None
}

/// Checks one sweep axis: the key must be a scalar key, and every value must
/// give a valid scenario when applied to the base. Returns the canonical axis.
pub(super) fn check_axis(
    axis: &Axis,
    base: Option<&Scenario>,
    errors: &mut Vec<ScenarioError>,
) -> Option<(String, Vec<Value>)> {
    let name = sweep_key(&axis.key);
    let spec = match spec::find(&axis.key) {
        Some(spec) if spec.is_scalar() && spec.key != "seed" => spec,
        _ => {
            let allowed: Vec<&str> = spec::PARAMS
                .iter()
                .filter(|s| s.is_scalar() && s.key != "seed")
                .map(|s| s.key)
                .collect();
            let hint = if axis.key == "seed" || axis.key == "seeds" {
                " (cross seeds with the top-level `seeds` key)"
            } else if axis.key == "avoidance.groups" {
                " (avoidance.groups is a list of tables and cannot be swept; \
                 write one scenario file per grouping)"
            } else {
                ""
            };
            errors.push(ScenarioError::UnknownKey {
                at: axis.at.clone(),
                key: name,
                message: format!(
                    "not a scalar scenario key{hint}; allowed sweep keys: {}",
                    quoted_list(&allowed)
                ),
                allowed: allowed.iter().map(|s| s.to_string()).collect(),
            });
            return None;
        }
    };
    if axis.values.is_empty() {
        errors.push(ScenarioError::Invalid {
            at: axis.at.clone(),
            key: name,
            message: "expected a non-empty array of values to cross".into(),
        });
        return None;
    }
    if axis.values.len() > spec::MAX_AXIS_VALUES {
        errors.push(ScenarioError::Invalid {
            at: axis.at.clone(),
            key: name,
            message: format!(
                "{} values; an axis may list at most {}",
                axis.values.len(),
                spec::MAX_AXIS_VALUES
            ),
        });
        return None;
    }
    let before = errors.len();
    let mut values: Vec<Value> = Vec::new();
    let mut written_at: Vec<usize> = Vec::new();
    for (i, (value, at)) in axis.values.iter().enumerate() {
        let leaf = Leaf::new(value.clone(), at.clone());
        let canonical = match check_leaf(spec, &leaf) {
            Ok(v) => v,
            Err(es) => {
                errors.extend(es.into_iter().map(|e| rekey(e, spec.key, &name)));
                continue;
            }
        };
        if let Some(first) = values.iter().position(|v| *v == canonical) {
            let first = written_at[first];
            errors.push(ScenarioError::Invalid {
                at: at.clone(),
                key: name.clone(),
                message: format!(
                    "{} is listed twice (as value {} and {}); each value of an axis must be distinct",
                    describe_value(&canonical),
                    first + 1,
                    i + 1
                ),
            });
            continue;
        }
        if let Some(base) = base {
            let mut leaves = leaves_of(base, at);
            leaves.insert(spec.key, Leaf::new(canonical.clone(), at.clone()));
            let (_, es) = build(&leaves, None, at);
            errors.extend(es.into_iter().map(|e| rekey(e, spec.key, &name)));
        }
        values.push(canonical);
        written_at.push(i);
    }
    (errors.len() == before).then(|| (spec.key.to_string(), values))
}

/// Renames an error about a swept key to the sweep axis; errors about other keys
/// that the value caused keep their key in the message.
fn rekey(e: ScenarioError, swept: &str, axis: &str) -> ScenarioError {
    if e.key() != swept {
        return ScenarioError::Invalid {
            at: e.location().clone(),
            key: axis.to_string(),
            message: format!("with this value, {}: {}", e.key(), e.message()),
        };
    }
    let axis = axis.to_string();
    match e {
        ScenarioError::UnknownKey {
            at,
            message,
            allowed,
            ..
        } => ScenarioError::UnknownKey {
            at,
            key: axis,
            message,
            allowed,
        },
        ScenarioError::WrongType {
            at, expected, got, ..
        } => ScenarioError::WrongType {
            at,
            key: axis,
            expected,
            got,
        },
        ScenarioError::OutOfRange {
            at, expected, got, ..
        } => ScenarioError::OutOfRange {
            at,
            key: axis,
            expected,
            got,
        },
        ScenarioError::Invalid { at, message, .. } => ScenarioError::Invalid {
            at,
            key: axis,
            message,
        },
        other => other,
    }
}

/// The leaves of a checked scenario (without the sweep), all placed at `at`.
pub(super) fn leaves_of(s: &Scenario, at: &Location) -> BTreeMap<&'static str, Leaf> {
    super::hash::flat_all(s)
        .into_iter()
        .filter_map(|(k, v)| spec::find(&k).map(|spec| (spec.key, Leaf::new(v, at.clone()))))
        .collect()
}
