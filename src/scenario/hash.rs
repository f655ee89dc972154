//! The scenario's names: its canonical text, `scenario_hash`, `run_id`, and the flat parameter list of result tables.

use super::params::{Scenario, Seeds};
use sha2::{Digest, Sha256};

/// The scenario as a TOML table, with seeds that do not fit a TOML integer wrapped to negative numbers.
fn to_table(s: &Scenario) -> toml::Table {
    let mut copy = s.clone();
    copy.seed = 0;
    copy.seeds = Seeds::List(Vec::new());
    let mut table = match toml::Value::try_from(&copy) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    // TOML integers are signed; a seed above i64::MAX keeps its bits as a negative number.
    let seed = |n: u64| toml::Value::Integer(n as i64);
    table.insert("seed".into(), seed(s.seed));
    let seeds = match &s.seeds {
        Seeds::Count(n) => seed(*n),
        Seeds::List(v) => toml::Value::Array(v.iter().map(|n| seed(*n)).collect()),
    };
    table.insert("seeds".into(), seeds);
    if s.foraging().is_some() {
        // The arena reads neither (it steps at a fixed dt and keeps its own
        // collision rule): they would only be noise in its columns.
        table.remove("clock");
        if let Some(toml::Value::Table(avoidance)) = table.get_mut("avoidance") {
            avoidance.remove("collision_rule");
        }
    }
    table
}

/// Every leaf key in dotted form with its value, sorted by key, including `seeds` but not `sweep`.
pub(crate) fn flat_all(s: &Scenario) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in to_table(s) {
        match v {
            _ if k == "sweep" => {}
            toml::Value::Table(t) => {
                out.extend(t.into_iter().map(|(leaf, v)| (format!("{k}.{leaf}"), v)));
            }
            v => out.push((k, v)),
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Every leaf key in dotted form with its value, sorted by key, without
/// `seeds` and `sweep`: the per-run parameter columns. Lists of scalars are
/// kept as lists; `avoidance.groups` (a list of tables) becomes one string,
/// its inline TOML text, e.g. `[{ robots = 6, selector = "fixed:0" }]`, or
/// `[]` when there are no groups.
pub fn flat_params(s: &Scenario) -> Vec<(String, toml::Value)> {
    flat_all(s)
        .into_iter()
        .filter(|(k, _)| k != "seeds")
        .map(|(k, v)| match v {
            toml::Value::Array(_) if k == "avoidance.groups" => {
                let text = v.to_string();
                (k, toml::Value::String(text))
            }
            v => (k, v),
        })
        .collect()
}

/// The canonical text of a scenario: its TOML serialisation (keys sorted)
/// without `seeds` and `sweep`, and without `seed` unless `with_seed`.
/// An empty `avoidance.groups` is left out too, so scenarios without groups
/// keep the hashes they had before groups existed, and so is
/// `foraging.method_clock` at its default.
pub(super) fn canonical_text(s: &Scenario, with_seed: bool) -> String {
    let mut table = to_table(s);
    table.remove("seeds");
    table.remove("sweep");
    if !with_seed {
        table.remove("seed");
    }
    if s.avoidance.groups.is_empty()
        && let Some(toml::Value::Table(avoidance)) = table.get_mut("avoidance")
    {
        avoidance.remove("groups");
    }
    // Likewise the arena's method clock at its default, so arena scenarios
    // keep the hashes they had before the key existed.
    if s.foraging()
        .is_some_and(|f| f.method_clock == crate::arena::MethodClock::default())
        && let Some(toml::Value::Table(foraging)) = table.get_mut("foraging")
    {
        foraging.remove("method_clock");
    }
    toml::to_string(&table).unwrap_or_else(|e| format!("unserialisable scenario: {e}"))
}

/// Hex SHA-256 of the canonical text without `seed`, `seeds` and `sweep`: it names the configuration.
pub fn scenario_hash(s: &Scenario) -> String {
    hex(&Sha256::digest(canonical_text(s, false).as_bytes()))
}

/// The first 16 hex digits of the SHA-256 of the canonical text including `seed`: it names one run.
pub fn run_id(s: &Scenario) -> String {
    let mut h = hex(&Sha256::digest(canonical_text(s, true).as_bytes()));
    h.truncate(16);
    h
}

/// Lower-case hex of some bytes.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
