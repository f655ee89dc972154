//! Validation: every leaf of the raw file checked against its spec in `spec::PARAMS` and assembled into a typed `Scenario`.
//!
//! Each typed key is parsed exactly once here: the action set into
//! `Vec<Method>`, the reward and A0 estimator by their enums' name tables.
//! The rules between keys (and the selectors, which need the action set)
//! follow in `relations`.

use super::error::{Location, ScenarioError, describe_type, describe_value, group_key, suggest};
use super::params::{PlanningParams, Scenario, Seeds, Setting, WorldParams};
use super::raw::Leaf;
use super::relations::Pending;
use super::spec::{self, Kind, MAX_SEED, MAX_SEED_COUNT, ParamSpec};
use crate::avoidance::CollisionRule;
use crate::avoidance::Method;
use crate::learning::{A0Estimator, RewardKind};
use crate::scenario::params::Clock;
use std::collections::{BTreeMap, BTreeSet};
use toml::Value;

/// Checks one leaf against its spec and returns the canonical value (floats for float keys).
pub(super) fn check_leaf(spec: &ParamSpec, leaf: &Leaf) -> Result<Value, Vec<ScenarioError>> {
    let key = spec.key.to_string();
    let wrong_type = |expected: String| {
        vec![ScenarioError::WrongType {
            at: leaf.at.clone(),
            key: key.clone(),
            expected,
            got: describe_type(&leaf.value),
        }]
    };
    let out_of_range = |expected: String, got: &Value, at: &Location| ScenarioError::OutOfRange {
        at: at.clone(),
        key: key.clone(),
        expected,
        got: describe_value(got),
    };
    match spec.kind {
        Kind::Int { min, max } => match leaf.value {
            Value::Integer(n) if (min..=max).contains(&n) => Ok(Value::Integer(n)),
            Value::Integer(_) => Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)]),
            _ => Err(wrong_type(spec.allowed())),
        },
        Kind::Float { lo, hi } => {
            let x = match leaf.value {
                Value::Float(x) => x,
                Value::Integer(n) => n as f64,
                _ => return Err(wrong_type(spec.allowed())),
            };
            if spec::in_bounds(x, lo, hi) {
                Ok(Value::Float(x))
            } else {
                Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)])
            }
        }
        Kind::Text => match &leaf.value {
            Value::String(_) => Ok(leaf.value.clone()),
            _ => Err(wrong_type(spec.allowed())),
        },
        // Surrounding blanks do not change the selector, so they do not change the run id either.
        Kind::Selector => match &leaf.value {
            Value::String(s) => Ok(Value::String(s.trim().to_string())),
            _ => Err(wrong_type(spec.allowed())),
        },
        Kind::Choice(list) => match &leaf.value {
            Value::String(s) if list.contains(&s.as_str()) => Ok(leaf.value.clone()),
            Value::String(_) => Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)]),
            _ => Err(wrong_type(format!("a string, {}", spec.allowed()))),
        },
        Kind::Methods => check_methods(spec, leaf).map(|methods| {
            Value::Array(
                methods
                    .iter()
                    .map(|m| Value::String(m.canonical()))
                    .collect(),
            )
        }),
        Kind::Seeds => match &leaf.value {
            Value::Integer(n) if (1..=MAX_SEED_COUNT).contains(n) => Ok(leaf.value.clone()),
            Value::Integer(_) => Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)]),
            Value::Array(items) if items.is_empty() => {
                Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)])
            }
            Value::Array(items) => {
                let mut errors = Vec::new();
                let mut seen = BTreeSet::new();
                for (i, item) in items.iter().enumerate() {
                    let at = leaf.item(i);
                    match item {
                        Value::Integer(n) if (0..=MAX_SEED).contains(n) => {
                            if !seen.insert(*n) {
                                errors.push(ScenarioError::Invalid {
                                    at: at.clone(),
                                    key: key.clone(),
                                    message: format!(
                                        "seed {n} is listed twice; seeds must be distinct"
                                    ),
                                });
                            }
                        }
                        Value::Integer(_) => {
                            errors.push(out_of_range(format!("seeds in 0..={MAX_SEED}"), item, at))
                        }
                        _ => errors.push(ScenarioError::WrongType {
                            at: at.clone(),
                            key: key.clone(),
                            expected: format!("a seed (an integer in 0..={MAX_SEED})"),
                            got: describe_type(item),
                        }),
                    }
                }
                if errors.is_empty() {
                    Ok(leaf.value.clone())
                } else {
                    Err(errors)
                }
            }
            _ => Err(wrong_type(spec.allowed())),
        },
        Kind::Groups => {
            let Value::Array(items) = &leaf.value else {
                let hint = if leaf.value.is_table() {
                    " (write each group as its own [[avoidance.groups]] table, with two brackets)"
                } else {
                    ""
                };
                return Err(wrong_type(format!("{}{hint}", spec.allowed())));
            };
            let errors: Vec<ScenarioError> = items
                .iter()
                .enumerate()
                .flat_map(|(i, item)| check_group(&key, leaf, i, item))
                .collect();
            if errors.is_empty() {
                Ok(leaf.value.clone())
            } else {
                Err(errors)
            }
        }
    }
}

/// Checks an action set and parses each of its methods (the only place a method string is parsed).
fn check_methods(spec: &ParamSpec, leaf: &Leaf) -> Result<Vec<Method>, Vec<ScenarioError>> {
    let key = spec.key.to_string();
    let Value::Array(items) = &leaf.value else {
        return Err(vec![ScenarioError::WrongType {
            at: leaf.at.clone(),
            key,
            expected: spec.allowed(),
            got: describe_type(&leaf.value),
        }]);
    };
    if items.is_empty() {
        return Err(vec![ScenarioError::OutOfRange {
            at: leaf.at.clone(),
            key,
            expected: spec.allowed(),
            got: describe_value(&leaf.value),
        }]);
    }
    let mut errors = Vec::new();
    let mut methods = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let at = leaf.item(i).clone();
        match item.as_str() {
            Some(s) => match Method::parse(s) {
                Ok(m) => methods.push(m),
                Err(e) => errors.push(ScenarioError::Invalid {
                    at,
                    key: key.clone(),
                    message: format!("entry {}: {e}", i + 1),
                }),
            },
            None => errors.push(ScenarioError::WrongType {
                at,
                key: key.clone(),
                expected: format!("entry {} to be an avoidance method string", i + 1),
                got: describe_type(item),
            }),
        }
    }
    if errors.is_empty() {
        Ok(methods)
    } else {
        Err(errors)
    }
}

/// Checks one group table (element `i` of the `avoidance.groups` leaf) on its
/// own; its selector is checked against the action set in `build`.
fn check_group(key: &str, leaf: &Leaf, i: usize, item: &Value) -> Vec<ScenarioError> {
    let group = group_key(key, i);
    let Value::Table(t) = item else {
        return vec![ScenarioError::WrongType {
            at: leaf.item(i).clone(),
            key: group,
            expected: format!("a table with the keys {}", spec::GROUP_KEYS.join(" and ")),
            got: describe_type(item),
        }];
    };
    let mut errors = Vec::new();
    // Required keys an unknown key looks like a typo of; they are not reported missing too.
    let mut suggested = Vec::new();
    for (name, v) in t {
        let at = leaf.field(i, name).clone();
        let field = format!("{group}.{name}");
        let robots = format!("an integer in 1..={}", spec::MAX_GROUP_ROBOTS);
        match (name.as_str(), v) {
            ("robots", Value::Integer(n)) if (1..=spec::MAX_GROUP_ROBOTS).contains(n) => {}
            ("robots", Value::Integer(_)) => errors.push(ScenarioError::OutOfRange {
                at,
                key: field,
                expected: robots,
                got: describe_value(v),
            }),
            ("robots", _) => errors.push(ScenarioError::WrongType {
                at,
                key: field,
                expected: robots,
                got: describe_type(v),
            }),
            ("selector", Value::String(_)) => {}
            ("selector", _) => errors.push(ScenarioError::WrongType {
                at,
                key: field,
                expected: "a selector string".into(),
                got: describe_type(v),
            }),
            _ => {
                let hint = match suggest(name, spec::GROUP_KEYS) {
                    Some(s) => {
                        suggested.push(s);
                        format!(" (did you mean `{s}`?)")
                    }
                    None => String::new(),
                };
                errors.push(ScenarioError::UnknownKey {
                    at,
                    key: field,
                    message: format!(
                        "unknown key{hint}; allowed keys in [[{key}]]: {}",
                        spec::GROUP_KEYS.join(", ")
                    ),
                    allowed: spec::GROUP_KEYS.iter().map(|s| s.to_string()).collect(),
                });
            }
        }
    }
    for name in spec::GROUP_KEYS {
        if !t.contains_key(*name) && !suggested.contains(name) {
            errors.push(ScenarioError::Invalid {
                at: leaf.item(i).clone(),
                key: group.clone(),
                message: format!(
                    "missing key `{name}`; every group needs {}",
                    spec::GROUP_KEYS.join(" and ")
                ),
            });
        }
    }
    errors
}

/// Checks every leaf and the rules between keys and builds the scenario.
/// Returns the scenario only when there were no errors.
pub(super) fn build(
    leaves: &BTreeMap<&'static str, Leaf>,
    world_header: Option<&Location>,
    fallback: &Location,
) -> (Option<Scenario>, Vec<ScenarioError>) {
    let mut errors = Vec::new();
    let mut bad: BTreeSet<&'static str> = BTreeSet::new();
    let mut s = Scenario::default();
    let mut pending = Pending {
        selector: s.avoidance.selector.text().to_string(),
        groups: Vec::new(),
    };
    let mut world = toml::Table::new();
    let mut planning = toml::Table::new();
    let mut foraging = toml::Table::new();
    for (key, leaf) in leaves {
        let Some(spec) = spec::find(key) else {
            continue;
        };
        let checked = match spec.table() {
            "world" => check_leaf(spec, leaf).map(|v| {
                world.insert(spec.leaf().to_string(), v);
            }),
            "planning" => check_leaf(spec, leaf).map(|v| {
                planning.insert(spec.leaf().to_string(), v);
            }),
            "foraging" => check_leaf(spec, leaf).map(|v| {
                foraging.insert(spec.leaf().to_string(), v);
            }),
            _ => assign(&mut s, &mut pending, spec, leaf),
        };
        if let Err(mut e) = checked {
            bad.insert(spec.key);
            errors.append(&mut e);
        }
    }
    // The [world] and [planning] keys are plain numbers, checked above: serde
    // fills them in over the defaults.
    let world: Result<WorldParams, _> = Value::Table(world).try_into();
    let planning: Result<PlanningParams, _> = Value::Table(planning).try_into();
    let internal = |key: &str, e: toml::de::Error| ScenarioError::Invalid {
        at: fallback.clone(),
        key: key.into(),
        message: format!(
            "internal error: checked values do not deserialise: {}",
            e.message()
        ),
    };
    if leaves.keys().any(|k| k.starts_with("foraging.")) {
        match Value::Table(foraging).try_into() {
            Ok(foraging) => s.setting = Setting::Arena { foraging },
            Err(e) => {
                errors.push(internal("foraging", e));
                return (None, errors);
            }
        }
    } else {
        match (world, planning) {
            (Ok(world), Ok(planning)) => s.setting = Setting::Warehouse { world, planning },
            (Err(e), _) | (_, Err(e)) => {
                errors.push(internal("", e));
                return (None, errors);
            }
        }
    }
    if !leaves.contains_key("seeds") {
        s.seeds = Seeds::List(vec![s.seed]);
    }
    let context = super::relations::Context {
        leaves,
        bad: &bad,
        world_header,
        fallback,
    };
    super::relations::check(&mut s, pending, &context, &mut errors);
    if !bad
        .iter()
        .any(|k| k.starts_with("foraging.") || k.starts_with("avoidance."))
    {
        let at = |key: &str| {
            leaves
                .get(key)
                .map_or_else(|| fallback.clone(), |l| l.at.clone())
        };
        let written: Vec<&str> = leaves.keys().copied().collect();
        errors.extend(super::foraging::check(&s, &written, None, &at));
    }
    if errors.is_empty() {
        (Some(s), errors)
    } else {
        (None, errors)
    }
}

/// Checks one leaf outside `[world]` and `[planning]` and sets its field.
fn assign(
    s: &mut Scenario,
    pending: &mut Pending,
    spec: &ParamSpec,
    leaf: &Leaf,
) -> Result<(), Vec<ScenarioError>> {
    if spec.kind == Kind::Methods {
        s.avoidance.actions = check_methods(spec, leaf)?;
        return Ok(());
    }
    let v = check_leaf(spec, leaf)?;
    // `check_leaf` accepted the value for the key's kind, so each conversion
    // below finds what it expects.
    let float = || v.as_float().expect("a checked float key holds a float");
    let int = || {
        v.as_integer()
            .expect("a checked integer key holds an integer")
    };
    let text = || v.as_str().expect("a checked string key holds a string");
    let count = || u32::try_from(int()).expect("a checked count fits in u32");
    match spec.key {
        "name" => s.name = text().to_string(),
        "duration" => s.duration = float(),
        "warmup" => s.warmup = float(),
        "dt" => s.dt = float(),
        "clock" => s.clock = Clock::from_name(text()).expect("checked against Clock::NAMES"),
        "seed" => s.seed = int() as u64,
        "seeds" => {
            s.seeds = match &v {
                Value::Array(items) => Seeds::List(
                    items
                        .iter()
                        .filter_map(Value::as_integer)
                        .map(|n| n as u64)
                        .collect(),
                ),
                _ => Seeds::Count(int() as u64),
            }
        }
        "avoidance.evade_distance" => s.avoidance.evade_distance = float(),
        "avoidance.cone_half_angle" => s.avoidance.cone_half_angle = float(),
        "avoidance.vicinity" => s.avoidance.vicinity = float(),
        "avoidance.stuck_decisions" => s.avoidance.stuck_decisions = count(),
        "avoidance.collision_rule" => {
            s.avoidance.collision_rule =
                CollisionRule::from_name(text()).expect("checked against CollisionRule::NAMES")
        }
        "avoidance.selector" => pending.selector = text().to_string(),
        "avoidance.groups" => {
            pending.groups = v
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(Value::as_table)
                .map(|g| {
                    let robots = g.get("robots").and_then(Value::as_integer).unwrap_or(0);
                    let selector = g.get("selector").and_then(Value::as_str).unwrap_or("");
                    (robots as u32, selector.to_string())
                })
                .collect()
        }
        "learning.reward" => {
            s.learning.reward =
                RewardKind::from_name(text()).expect("checked against RewardKind::NAMES")
        }
        "learning.a0" => {
            s.learning.a0 =
                A0Estimator::from_name(text()).expect("checked against A0Estimator::NAMES")
        }
        "learning.alpha" => s.learning.alpha = float(),
        "learning.epsilon" => s.learning.epsilon = float(),
        "learning.tau" => s.learning.tau = float(),
        "learning.gamma" => s.learning.gamma = float(),
        "learning.window" => s.learning.window = count(),
        other => unreachable!("the key `{other}` of PARAMS has no field in Scenario"),
    }
    Ok(())
}
