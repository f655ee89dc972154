//! Loading scenarios: TOML text plus `--set` overrides into a validated `Scenario`.
//!
//! The pipeline is: parse the text with spans and flatten it into dotted
//! leaf keys remembering where each was written (`raw`), replace leaves
//! named by overrides (`overrides`), check every leaf against its spec and
//! assemble the typed scenario (`validate`), apply the rules that span
//! several keys: warmup < duration, bundle_size <= bucket_capacity, the
//! selectors against the action set, group sizes against the robots, the
//! world fit (`relations`), then check every sweep value as if it were an
//! override (`sweep`). Every problem found is collected.

use super::error::{Location, ScenarioError, ScenarioErrors, unknown_key_error};
use super::params::Scenario;
use super::raw::{BUILTIN, Doc, Leaf, Source};
use super::spec;
use super::sweep::{check_axis, check_plan, leaves_of};
use super::validate::build;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Value;
use toml::de::DeTable;

/// Loads a scenario file and applies `--set KEY=VALUE` overrides.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioErrors> {
    let label = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => load_str(&text, &label, overrides),
        Err(e) => Err(ScenarioError::Io {
            at: Location::file(&label),
            message: e.to_string(),
        }
        .into()),
    }
}

/// The built-in default world with `--set KEY=VALUE` overrides applied.
pub fn builtin(overrides: &[String]) -> Result<Scenario, ScenarioErrors> {
    load_str("", BUILTIN, overrides)
}

/// Loads a scenario from TOML text; `file_label` names it in errors.
pub fn load_str(
    text: &str,
    file_label: &str,
    overrides: &[String],
) -> Result<Scenario, ScenarioErrors> {
    let src = Source::new(text, file_label);
    let (root, parse_errors) = DeTable::parse_recoverable(text);
    if !parse_errors.is_empty() {
        let errors = parse_errors
            .iter()
            .map(|e| ScenarioError::Syntax {
                at: match e.span() {
                    Some(span) => src.loc(span.start),
                    None => Location::file(file_label),
                },
                message: e.message().trim().to_string(),
            })
            .collect();
        return Err(finish(errors, file_label));
    }
    let mut doc = Doc::default();
    doc.walk_top(root.get_ref(), &src);
    doc.apply_overrides(overrides);
    // An empty `[foraging]` table still selects the arena, with its defaults.
    if let Some(header) = doc.tables.get("foraging")
        && !doc.leaves.keys().any(|k| k.starts_with("foraging."))
        && let Some(spec) = spec::find("foraging.robots")
    {
        let robots = i64::from(super::ForagingParams::default().robots);
        doc.leaves
            .insert(spec.key, Leaf::new(Value::Integer(robots), header.clone()));
    }
    let mut env_errors = Vec::new();
    super::environment::check_environment(&mut doc, &mut env_errors);
    let fallback = src.fallback();
    let header = doc.tables.get("world").cloned();
    let (scenario, mut errors) = build(&doc.leaves, header.as_ref(), &fallback);
    errors.append(&mut doc.errors);
    errors.append(&mut env_errors);
    let mut sweep = BTreeMap::new();
    for axis in &doc.sweep {
        if let Some((key, values)) = check_axis(axis, scenario.as_ref(), &mut errors) {
            sweep.insert(key, values);
        }
    }
    if let Some(s) = &scenario {
        let at = doc
            .leaves
            .get("seeds")
            .map_or_else(|| fallback.clone(), |l| l.at.clone());
        errors.extend(check_plan(s, &sweep, at));
    }
    match scenario {
        Some(mut s) if errors.is_empty() => {
            s.sweep = sweep;
            Ok(s)
        }
        _ => Err(finish(errors, file_label)),
    }
}

/// A copy of `scenario` with one dotted key set to `value`, checked like an override.
/// Sweep runners use this to apply one sweep value; `seeds` and `sweep` are kept.
pub fn with_value(
    scenario: &Scenario,
    key: &str,
    value: &Value,
) -> Result<Scenario, ScenarioErrors> {
    let at = Location::file("<sweep>");
    let Some(spec) = spec::find(key) else {
        return Err(unknown_key_error(key, at).into());
    };
    let mut leaves = leaves_of(scenario, &at);
    leaves.insert(spec.key, Leaf::new(value.clone(), at.clone()));
    let (built, errors) = build(&leaves, None, &at);
    match built {
        Some(mut s) if errors.is_empty() => {
            s.sweep = scenario.sweep.clone();
            Ok(s)
        }
        _ => Err(ScenarioErrors(errors)),
    }
}

/// Sorts the file's own errors by position, keeps `--set` errors last, and wraps them.
fn finish(mut errors: Vec<ScenarioError>, file_label: &str) -> ScenarioErrors {
    errors.sort_by_key(|e| {
        (
            e.file() != file_label,
            e.line().unwrap_or(0),
            e.column().unwrap_or(0),
        )
    });
    ScenarioErrors(errors)
}
