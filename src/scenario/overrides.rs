//! `--set KEY=VALUE` overrides: each replaces a leaf (or a sweep axis) of the raw file.

use super::error::{Location, ScenarioError, describe_type, sweep_key, unknown_key_error};
use super::raw::OVERRIDE;
use super::raw::{Axis, Doc, Leaf};
use super::spec::{self, Kind, ParamSpec};
use toml::Value;

impl Doc {
    /// Replaces leaves (or sweep axes) named by `KEY=VALUE` overrides.
    pub(super) fn apply_overrides(&mut self, overrides: &[String]) {
        let at = Location::file(OVERRIDE);
        for o in overrides {
            let Some((key, raw)) = o.split_once('=') else {
                self.errors.push(ScenarioError::Invalid {
                    at: at.clone(),
                    key: o.trim().to_string(),
                    message: format!("expected KEY=VALUE, got `{o}`"),
                });
                continue;
            };
            let (key, raw) = (key.trim(), raw.trim());
            if let Some(axis) = key.strip_prefix("sweep.") {
                let axis = axis.trim_matches('"').to_string();
                match parse_override(None, raw) {
                    Value::Array(values) => {
                        self.sweep.retain(|a| a.key != axis);
                        let values = values.into_iter().map(|v| (v, at.clone())).collect();
                        self.sweep.push(Axis {
                            key: axis,
                            at: at.clone(),
                            values,
                        });
                    }
                    other => self.errors.push(ScenarioError::WrongType {
                        at: at.clone(),
                        key: sweep_key(&axis),
                        expected: "an array of values to cross".into(),
                        got: describe_type(&other),
                    }),
                }
                continue;
            }
            match spec::find(key) {
                // A list of tables has no bare-string reading, so say why the TOML does not parse.
                Some(spec) if spec.kind == Kind::Groups && raw.parse::<Value>().is_err() => {
                    let reason = raw
                        .parse::<Value>()
                        .err()
                        .map_or_else(String::new, |e| e.message().trim().to_string());
                    self.errors.push(ScenarioError::Invalid {
                        at: at.clone(),
                        key: spec.key.to_string(),
                        message: format!(
                            "expected {} written as inline TOML, e.g. \
                             {key}=[{{robots=6, selector=\"fixed:0\"}}]; `{raw}` is not TOML: {reason}",
                            spec.allowed()
                        ),
                    });
                }
                Some(spec) => {
                    let value = parse_override(Some(spec), raw);
                    self.leaves.insert(spec.key, Leaf::new(value, at.clone()));
                }
                None => self.errors.push(unknown_key_error(key, at.clone())),
            }
        }
    }
}

/// Parses an override value as TOML, falling back to the bare string.
/// String-valued keys always take the raw text, and a single method becomes a one-entry action list.
fn parse_override(spec: Option<&ParamSpec>, raw: &str) -> Value {
    let parsed = raw
        .parse::<Value>()
        .unwrap_or_else(|_| Value::String(raw.to_string()));
    match spec.map(|s| s.kind) {
        Some(Kind::Text | Kind::Choice(_) | Kind::Selector) if !parsed.is_str() => {
            Value::String(raw.to_string())
        }
        Some(Kind::Methods) if parsed.is_str() => Value::Array(vec![parsed]),
        _ => parsed,
    }
}
