//! Scenario errors: where a problem is (file, line, column, key) and what is allowed.

use super::spec;
use super::value::to_value;
use std::fmt;
use toml::Value;
use toml::de::DeValue;

/// Where a problem is: a file (a path, "<built-in>" or "--set") and, when known, a 1-based line and column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file label: a path, "<built-in>" or "--set".
    pub file: String,
    /// 1-based line and column, when known.
    pub line_col: Option<(usize, usize)>,
}

impl Location {
    /// A location with a known line and column.
    pub fn at(file: &str, line: usize, column: usize) -> Self {
        Location {
            file: file.to_string(),
            line_col: Some((line, column)),
        }
    }

    /// A location naming only the file.
    pub fn file(file: &str) -> Self {
        Location {
            file: file.to_string(),
            line_col: None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line_col {
            Some((line, col)) => write!(f, "{}:{line}:{col}", self.file),
            None => write!(f, "{}", self.file),
        }
    }
}

/// One problem with a scenario. Displays as `FILE:LINE:COL: KEY: MESSAGE`
/// (the line and column are left out when unknown, the key when there is none).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{at}: cannot read the file: {message}")]
    Io { at: Location, message: String },
    /// The text is not valid TOML; the message is toml's own.
    #[error("{at}: invalid TOML: {message}")]
    Syntax { at: Location, message: String },
    /// A key or table the schema does not have.
    #[error("{at}: {key}: {message}")]
    UnknownKey {
        at: Location,
        key: String,
        message: String,
        allowed: Vec<String>,
    },
    /// A value of the wrong TOML type.
    #[error("{at}: {key}: expected {expected}, got {got}")]
    WrongType {
        at: Location,
        key: String,
        expected: String,
        got: String,
    },
    /// A value of the right type outside the allowed range or set.
    #[error("{at}: {key}: expected {expected}, got {got}")]
    OutOfRange {
        at: Location,
        key: String,
        expected: String,
        got: String,
    },
    /// Any other rule: cross-field constraints, the world fit, methods and selectors.
    #[error("{at}: {key}: {message}")]
    Invalid {
        at: Location,
        key: String,
        message: String,
    },
}

impl ScenarioError {
    /// Where the problem is.
    pub fn location(&self) -> &Location {
        match self {
            ScenarioError::Io { at, .. }
            | ScenarioError::Syntax { at, .. }
            | ScenarioError::UnknownKey { at, .. }
            | ScenarioError::WrongType { at, .. }
            | ScenarioError::OutOfRange { at, .. }
            | ScenarioError::Invalid { at, .. } => at,
        }
    }

    /// The file label.
    pub fn file(&self) -> &str {
        &self.location().file
    }

    /// The 1-based line, when known.
    pub fn line(&self) -> Option<usize> {
        self.location().line_col.map(|(l, _)| l)
    }

    /// The 1-based column, when known.
    pub fn column(&self) -> Option<usize> {
        self.location().line_col.map(|(_, c)| c)
    }

    /// The dotted key, or "" for file-level problems (unreadable file, invalid TOML).
    pub fn key(&self) -> &str {
        match self {
            ScenarioError::Io { .. } | ScenarioError::Syntax { .. } => "",
            ScenarioError::UnknownKey { key, .. }
            | ScenarioError::WrongType { key, .. }
            | ScenarioError::OutOfRange { key, .. }
            | ScenarioError::Invalid { key, .. } => key,
        }
    }

    /// The message: everything after `FILE:LINE:COL: KEY: `.
    pub fn message(&self) -> String {
        match self {
            ScenarioError::Io { message, .. } => format!("cannot read the file: {message}"),
            ScenarioError::Syntax { message, .. } => format!("invalid TOML: {message}"),
            ScenarioError::UnknownKey { message, .. } | ScenarioError::Invalid { message, .. } => {
                message.clone()
            }
            ScenarioError::WrongType { expected, got, .. }
            | ScenarioError::OutOfRange { expected, got, .. } => {
                format!("expected {expected}, got {got}")
            }
        }
    }
}

/// All problems found in one scenario, in file order; displays one per line.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioErrors(pub Vec<ScenarioError>);

impl ScenarioErrors {
    /// The individual problems.
    pub fn errors(&self) -> &[ScenarioError] {
        &self.0
    }
}

/// The most errors a report spells out; the rest are counted.
pub const MAX_SHOWN_ERRORS: usize = 20;

impl fmt::Display for ScenarioErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().take(MAX_SHOWN_ERRORS).enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        if let Some(next) = self.0.get(MAX_SHOWN_ERRORS) {
            write!(
                f,
                "\n{}: … and {} more errors ({} in all)",
                next.file(),
                self.0.len() - MAX_SHOWN_ERRORS,
                self.0.len()
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioErrors {}

impl From<ScenarioError> for ScenarioErrors {
    fn from(e: ScenarioError) -> Self {
        ScenarioErrors(vec![e])
    }
}

/// The key naming group `i` (0-based) in errors: groups are numbered from 1, e.g. `avoidance.groups[1]`.
pub(super) fn group_key(key: &str, i: usize) -> String {
    format!("{key}[{}]", i + 1)
}

/// The key naming a sweep axis in errors, e.g. `sweep."world.robots"`.
pub(super) fn sweep_key(axis: &str) -> String {
    format!("sweep.\"{axis}\"")
}

/// The unknown-key error for a dotted key given by an override or a sweep.
pub(super) fn unknown_key_error(key: &str, at: Location) -> ScenarioError {
    let is_table = spec::TABLES.contains(&key) || key == "sweep";
    if is_table && !key.is_empty() {
        return ScenarioError::UnknownKey {
            at,
            key: key.to_string(),
            message: format!("is a table, not a value; set one of its keys, e.g. {key}.KEY=VALUE"),
            allowed: spec::keys_in(key)
                .iter()
                .map(|k| format!("{key}.{k}"))
                .collect(),
        };
    }
    // A key below a value (`world.robots.x`): the value has no keys.
    if let Some(parent) = spec::all().find(|s| {
        key.strip_prefix(s.key)
            .is_some_and(|rest| rest.starts_with('.'))
    }) {
        let rest = &key[parent.key.len() + 1..];
        return ScenarioError::Invalid {
            at,
            key: key.to_string(),
            message: format!(
                "`{}` is a value ({}), not a table, so it has no key `{rest}`",
                parent.key,
                parent.allowed()
            ),
        };
    }
    let table = match key.split_once('.') {
        Some((t, _)) if spec::TABLES.contains(&t) => t,
        _ => "",
    };
    unknown_key_or_table(table, key, false, at)
}

/// The error for a key (or table) of `table` that the schema does not have, listing what the table allows.
pub(super) fn unknown_key_or_table(
    table: &str,
    key: &str,
    is_table: bool,
    at: Location,
) -> ScenarioError {
    let leaf = if table.is_empty() {
        key
    } else {
        key.strip_prefix(table)
            .and_then(|k| k.strip_prefix('.'))
            .unwrap_or(key)
    };
    let allowed = spec::keys_in(table);
    let place = if table.is_empty() {
        "at the top level".to_string()
    } else {
        format!("in [{table}]")
    };
    let what = if is_table {
        format!("unknown table [{key}]")
    } else {
        "unknown key".to_string()
    };
    let hint = match suggest(leaf, &allowed) {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    };
    ScenarioError::UnknownKey {
        at,
        key: key.to_string(),
        message: format!("{what}{hint}; allowed keys {place}: {}", allowed.join(", ")),
        allowed: allowed.iter().map(|s| s.to_string()).collect(),
    }
}

/// The allowed key closest to `word`, if it is close enough to be a likely typo.
pub(super) fn suggest(word: &str, allowed: &[&'static str]) -> Option<&'static str> {
    let limit = (word.chars().count() / 3).max(1);
    allowed
        .iter()
        .map(|a| (edit_distance(word, a), *a))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, a)| a)
}

/// Edit distance between two strings, in characters, counting a swap of
/// neighbours as one edit (optimal string alignment).
fn edit_distance(a: &str, b: &str) -> usize {
    strsim::osa_distance(a, b)
}

/// Describes a parser value by type, for wrong-type errors.
pub(super) fn describe_de(v: &DeValue<'_>) -> String {
    match to_value(v) {
        Ok(value) => describe_type(&value),
        Err(got) => got.to_string(),
    }
}

/// Describes a value with its type, e.g. `a string "abc"`, for wrong-type errors.
pub(super) fn describe_type(v: &Value) -> String {
    match v {
        Value::String(_) => format!("a string {v}"),
        Value::Integer(_) => format!("an integer {v}"),
        Value::Float(_) => format!("a float {v}"),
        Value::Boolean(_) => format!("a boolean {v}"),
        Value::Datetime(_) => format!("a date-time {v}"),
        Value::Array(a) => format!("an array of {} value(s)", a.len()),
        Value::Table(_) => "a table".to_string(),
    }
}

/// Describes a value of the right type, e.g. `-3`, for out-of-range errors.
pub(super) fn describe_value(v: &Value) -> String {
    match v {
        Value::Array(_) | Value::Table(_) => describe_type(v),
        Value::Float(x) if x.is_finite() && (x.abs() >= 1e16 || (*x != 0.0 && x.abs() < 1e-6)) => {
            format!("{x:e}")
        }
        _ => v.to_string(),
    }
}
