//! Loading scenarios: TOML text plus `--set` overrides, checked against the parameter table, into a `Scenario`.
//!
//! The pipeline is: parse the text with spans (`toml::de::DeTable`), flatten it
//! into dotted leaf keys remembering where each key was written, replace leaves
//! named by overrides, check every leaf against its spec in `spec::PARAMS`,
//! deserialise the checked values into a `Scenario`, then apply the rules that
//! span several keys (warmup < duration, bundle_size <= bucket_capacity,
//! the selector against the action count, the world fit) and check every sweep
//! value as if it were an override. Every problem found is collected.

use super::error::{Location, ScenarioError, ScenarioErrors};
use super::params::{Scenario, Seeds};
use super::spec::{self, Kind, MAX_SEED, MAX_SEED_COUNT, ParamSpec, quoted_list};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use toml::Value;
use toml::de::{DeTable, DeValue};

/// The file label of the built-in default world.
pub const BUILTIN: &str = "<built-in>";
/// The file label of `--set` overrides.
pub const OVERRIDE: &str = "--set";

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
    let fallback = src.fallback();
    let header = doc.tables.get("world").cloned();
    let (scenario, mut errors) = build(&doc.leaves, header.as_ref(), &fallback);
    errors.append(&mut doc.errors);
    let mut sweep = BTreeMap::new();
    for axis in &doc.sweep {
        if let Some((key, values)) = check_axis(axis, scenario.as_ref(), &mut errors) {
            sweep.insert(key, values);
        }
    }
    if let Some(s) = &scenario {
        let seeds = match &s.seeds {
            Seeds::Count(n) => u128::from(*n),
            Seeds::List(v) => v.len() as u128,
        };
        let runs = sweep
            .values()
            .fold(seeds, |n, v: &Vec<Value>| n.saturating_mul(v.len() as u128));
        if runs > spec::MAX_PLAN_RUNS {
            let at = doc
                .leaves
                .get("seeds")
                .map_or_else(|| fallback.clone(), |l| l.at.clone());
            let axes: Vec<String> = sweep
                .iter()
                .map(|(k, v)| format!("{k}: {}", v.len()))
                .collect();
            errors.push(ScenarioError::Invalid {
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

/// The text being loaded, for turning byte offsets into lines and columns.
struct Source<'a> {
    text: &'a str,
    label: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> Source<'a> {
    fn new(text: &'a str, label: &'a str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Source {
            text,
            label,
            line_starts,
        }
    }

    /// The 1-based line and column (in characters) of a byte offset.
    fn loc(&self, offset: usize) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count())
            + 1;
        Location::at(self.label, line, col)
    }

    /// The location of a table key: the `[` of its header when the key is
    /// written in one (`[world]`, `[[avoidance.groups]]`).
    fn table_loc(&self, key_offset: usize) -> Location {
        let loc = self.loc(key_offset);
        if let Some((line, _)) = loc.line_col {
            let start = self.line_starts[line - 1];
            if let Some(before) = self.text.get(start..key_offset) {
                let trimmed = before.trim();
                // Only a header puts a `[` before a key on its line with no `=`, `{` or `,`
                // (`[[avoidance.` before `groups`); an inline value always has one of them.
                let in_header = trimmed.starts_with('[')
                    && !trimmed.contains(['=', '{', ',', '#'])
                    && (trimmed.trim_start_matches('[').trim().is_empty()
                        || trimmed.ends_with('.'));
                if in_header {
                    let bracket = start + before.len() - before.trim_start().len();
                    return self.loc(bracket);
                }
            }
        }
        loc
    }

    /// Where problems without a position of their own are reported: 1:1 of a file, or just the label.
    fn fallback(&self) -> Location {
        if self.label == BUILTIN || self.label == OVERRIDE {
            Location::file(self.label)
        } else {
            Location::at(self.label, 1, 1)
        }
    }
}

/// One leaf value and where it was written.
#[derive(Debug, Clone)]
struct Leaf {
    value: Value,
    /// Where the key was written (scalar errors point here).
    at: Location,
    /// Where each array element was written, when known.
    items: Vec<Location>,
    /// Where each key of each table element of an array was written, when known.
    fields: Vec<BTreeMap<String, Location>>,
}

impl Leaf {
    fn new(value: Value, at: Location) -> Self {
        Leaf {
            value,
            at,
            items: Vec::new(),
            fields: Vec::new(),
        }
    }

    /// The location of array element `i`, or of the key when unknown.
    fn item(&self, i: usize) -> &Location {
        self.items.get(i).unwrap_or(&self.at)
    }

    /// The location of key `name` of table element `i`, or of the element when unknown.
    fn field(&self, i: usize, name: &str) -> &Location {
        self.fields
            .get(i)
            .and_then(|f| f.get(name))
            .unwrap_or_else(|| self.item(i))
    }
}

/// One sweep axis as written.
#[derive(Debug, Clone)]
struct Axis {
    key: String,
    at: Location,
    values: Vec<(Value, Location)>,
}

/// The flattened document: leaves by dotted key, table positions, sweep axes, structural errors.
#[derive(Default)]
struct Doc {
    leaves: BTreeMap<&'static str, Leaf>,
    tables: BTreeMap<&'static str, Location>,
    sweep: Vec<Axis>,
    errors: Vec<ScenarioError>,
}

impl Doc {
    fn walk_top(&mut self, root: &DeTable<'_>, src: &Source<'_>) {
        for (k, v) in root.iter() {
            let name: &str = k.get_ref();
            let at = src.table_loc(k.span().start);
            if name == "sweep" {
                match v.get_ref() {
                    DeValue::Table(t) => self.walk_sweep(t, "", src),
                    other => self.errors.push(ScenarioError::WrongType {
                        at,
                        key: "sweep".into(),
                        expected: "a table of sweep axes".into(),
                        got: describe_de(other),
                    }),
                }
            } else if let Some(table) = spec::TABLES.iter().find(|t| !t.is_empty() && **t == name) {
                match v.get_ref() {
                    DeValue::Table(t) => {
                        self.tables.insert(table, src.table_loc(k.span().start));
                        self.walk_table(table, t, src);
                    }
                    other => self.errors.push(ScenarioError::WrongType {
                        at,
                        key: name.to_string(),
                        expected: format!("a table [{name}]"),
                        got: describe_de(other),
                    }),
                }
            } else {
                self.leaf("", name.to_string(), v, at, src);
            }
        }
    }

    fn walk_table(&mut self, table: &str, t: &DeTable<'_>, src: &Source<'_>) {
        for (k, v) in t.iter() {
            let key = format!("{table}.{}", k.get_ref());
            self.leaf(table, key, v, src.table_loc(k.span().start), src);
        }
    }

    /// Records one leaf of `table`, or an unknown-key error when the table has no such key.
    fn leaf(
        &mut self,
        table: &str,
        key: String,
        v: &toml::Spanned<DeValue<'_>>,
        at: Location,
        src: &Source<'_>,
    ) {
        let Some(spec) = spec::find(&key).filter(|s| s.table() == table) else {
            let is_table = matches!(v.get_ref(), DeValue::Table(_));
            self.errors
                .push(unknown_key_or_table(table, &key, is_table, at));
            return;
        };
        match to_value(v.get_ref()) {
            Ok(value) => {
                let (items, fields) = match v.get_ref() {
                    DeValue::Array(a) => (
                        a.iter().map(|e| src.loc(e.span().start)).collect(),
                        a.iter().map(|e| field_locs(e.get_ref(), src)).collect(),
                    ),
                    _ => (Vec::new(), Vec::new()),
                };
                self.leaves.insert(
                    spec.key,
                    Leaf {
                        value,
                        at,
                        items,
                        fields,
                    },
                );
            }
            Err(got) => self.errors.push(ScenarioError::OutOfRange {
                at,
                key,
                expected: spec.allowed(),
                got,
            }),
        }
    }

    fn walk_sweep(&mut self, t: &DeTable<'_>, prefix: &str, src: &Source<'_>) {
        for (k, v) in t.iter() {
            let key = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            let at = src.loc(k.span().start);
            match v.get_ref() {
                DeValue::Table(inner) => self.walk_sweep(inner, &key, src),
                DeValue::Array(a) => {
                    let mut values = Vec::new();
                    for e in a.iter() {
                        let loc = src.loc(e.span().start);
                        match to_value(e.get_ref()) {
                            Ok(value) => values.push((value, loc)),
                            Err(got) => self.errors.push(ScenarioError::OutOfRange {
                                at: loc,
                                key: sweep_key(&key),
                                expected: "a value that fits in 64 bits".into(),
                                got,
                            }),
                        }
                    }
                    self.sweep.push(Axis { key, at, values });
                }
                other => self.errors.push(ScenarioError::WrongType {
                    at,
                    key: sweep_key(&key),
                    expected: "an array of values to cross".into(),
                    got: describe_de(other),
                }),
            }
        }
    }

    /// Replaces leaves (or sweep axes) named by `KEY=VALUE` overrides.
    fn apply_overrides(&mut self, overrides: &[String]) {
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

/// Where each key of a table value was written (empty for other values).
fn field_locs(v: &DeValue<'_>, src: &Source<'_>) -> BTreeMap<String, Location> {
    match v {
        DeValue::Table(t) => t
            .iter()
            .map(|(k, _)| (k.get_ref().to_string(), src.table_loc(k.span().start)))
            .collect(),
        _ => BTreeMap::new(),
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

/// The key naming a sweep axis in errors, e.g. `sweep."world.robots"`.
fn sweep_key(axis: &str) -> String {
    format!("sweep.\"{axis}\"")
}

/// The unknown-key error for a dotted key given by an override or a sweep.
fn unknown_key_error(key: &str, at: Location) -> ScenarioError {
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
    let table = match key.rsplit_once('.') {
        Some((t, _)) if spec::TABLES.contains(&t) => t,
        _ => "",
    };
    unknown_key_or_table(table, key, false, at)
}

/// The error for a key (or table) of `table` that the schema does not have, listing what the table allows.
fn unknown_key_or_table(table: &str, key: &str, is_table: bool, at: Location) -> ScenarioError {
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
fn suggest(word: &str, allowed: &[&'static str]) -> Option<&'static str> {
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

/// Converts a spanned parser value into a plain `toml::Value`; the error describes an integer that does not fit.
fn to_value(v: &DeValue<'_>) -> Result<Value, String> {
    Ok(match v {
        DeValue::String(s) => Value::String(s.to_string()),
        DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
            Ok(n) => Value::Integer(n),
            Err(_) => return Err(format!("{i}, which does not fit in a 64-bit integer")),
        },
        DeValue::Float(f) => match f.as_str().parse::<f64>() {
            Ok(x) => Value::Float(x),
            Err(_) => return Err(format!("{f}, which is not a representable number")),
        },
        DeValue::Boolean(b) => Value::Boolean(*b),
        DeValue::Datetime(d) => Value::Datetime(*d),
        DeValue::Array(a) => Value::Array(
            a.iter()
                .map(|e| to_value(e.get_ref()))
                .collect::<Result<_, _>>()?,
        ),
        DeValue::Table(t) => {
            let mut out = toml::Table::new();
            for (k, e) in t.iter() {
                out.insert(k.get_ref().to_string(), to_value(e.get_ref())?);
            }
            Value::Table(out)
        }
    })
}

/// Describes a parser value by type, for wrong-type errors.
fn describe_de(v: &DeValue<'_>) -> String {
    match to_value(v) {
        Ok(value) => describe_type(&value),
        Err(got) => got,
    }
}

/// Describes a value with its type, e.g. `a string "abc"`, for wrong-type errors.
fn describe_type(v: &Value) -> String {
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
fn describe_value(v: &Value) -> String {
    match v {
        Value::Array(_) | Value::Table(_) => describe_type(v),
        Value::Float(x) if x.is_finite() && (x.abs() >= 1e16 || (*x != 0.0 && x.abs() < 1e-6)) => {
            format!("{x:e}")
        }
        _ => v.to_string(),
    }
}

/// The canonical text of a parsed method: its own text (`best_evade:2`) with
/// the parameter written as the shortest float that reads back the same, with
/// a decimal point (`best_evade:2.0`, `best_evade:0.02`), so that every
/// spelling of one model (`best_evade:2`, ` best_evade:2.0`, `best_evade:2e0`)
/// gives the same tables and run ids.
fn canonical_method(display: &str) -> String {
    match display.split_once(':') {
        Some((name, arg)) => match arg.parse::<f64>() {
            Ok(x) => format!("{name}:{x:?}"),
            Err(_) => display.to_string(),
        },
        None => display.to_string(),
    }
}

/// Checks one leaf against its spec and returns the canonical value (floats for float keys).
fn check_leaf(spec: &ParamSpec, leaf: &Leaf) -> Result<Value, Vec<ScenarioError>> {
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
        Kind::Methods => {
            let Value::Array(items) = &leaf.value else {
                return Err(wrong_type(spec.allowed()));
            };
            if items.is_empty() {
                return Err(vec![out_of_range(spec.allowed(), &leaf.value, &leaf.at)]);
            }
            let mut errors = Vec::new();
            let mut canonical = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                let at = leaf.item(i).clone();
                match item.as_str() {
                    Some(s) => match crate::avoidance::parse_method(s) {
                        Ok(m) => canonical.push(Value::String(canonical_method(&m.to_string()))),
                        Err(message) => errors.push(ScenarioError::Invalid {
                            at,
                            key: key.clone(),
                            message: format!("entry {}: {message}", i + 1),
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
                Ok(Value::Array(canonical))
            } else {
                Err(errors)
            }
        }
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

/// The key naming group `i` (0-based) in errors: groups are numbered from 1, e.g. `avoidance.groups[1]`.
fn group_key(key: &str, i: usize) -> String {
    format!("{key}[{}]", i + 1)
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

/// Checks every leaf and the cross-key rules and builds the scenario.
/// Returns the scenario only when there were no errors.
fn build(
    leaves: &BTreeMap<&'static str, Leaf>,
    world_header: Option<&Location>,
    fallback: &Location,
) -> (Option<Scenario>, Vec<ScenarioError>) {
    let mut errors = Vec::new();
    let mut bad: BTreeSet<&'static str> = BTreeSet::new();
    let mut root = toml::Table::new();
    for (key, leaf) in leaves {
        let Some(spec) = spec::find(key) else {
            continue;
        };
        match check_leaf(spec, leaf) {
            Ok(value) => match spec.key.split_once('.') {
                Some((table, name)) => {
                    let entry = root
                        .entry(table.to_string())
                        .or_insert_with(|| Value::Table(toml::Table::new()));
                    if let Value::Table(t) = entry {
                        t.insert(name.to_string(), value);
                    }
                }
                None => {
                    root.insert(spec.key.to_string(), value);
                }
            },
            Err(mut e) => {
                bad.insert(spec.key);
                errors.append(&mut e);
            }
        }
    }
    let mut s: Scenario = match Value::Table(root).try_into() {
        Ok(s) => s,
        Err(e) => {
            errors.push(ScenarioError::Invalid {
                at: fallback.clone(),
                key: String::new(),
                message: format!(
                    "internal error: checked values do not deserialise: {}",
                    e.message()
                ),
            });
            return (None, errors);
        }
    };
    if !leaves.contains_key("seeds") {
        s.seeds = Seeds::List(vec![s.seed]);
    }
    let at = |key: &str| {
        leaves
            .get(key)
            .map_or_else(|| fallback.clone(), |l| l.at.clone())
    };

    // A rule between two keys, checked when neither is already wrong: the
    // error names `key` and points at it, or at `other` when only that one
    // is written in the file.
    let relation = |key: &str, other: &str, broken: bool, expected: String, got: String| {
        (broken && !bad.contains(key) && !bad.contains(other)).then(|| {
            let place = if leaves.contains_key(key) { key } else { other };
            ScenarioError::OutOfRange {
                at: at(place),
                key: key.into(),
                expected,
                got,
            }
        })
    };
    errors.extend(relation(
        "warmup",
        "duration",
        s.warmup >= s.duration,
        format!("a number in [0, duration) = [0, {})", s.duration),
        Value::Float(s.warmup).to_string(),
    ));
    errors.extend(relation(
        "world.bundle_size",
        "world.bucket_capacity",
        s.world.bundle_size > s.world.bucket_capacity,
        format!(
            "an integer in 1..=bucket_capacity = 1..={}",
            s.world.bucket_capacity
        ),
        s.world.bundle_size.to_string(),
    ));
    // The selector is checked against the action set, so only when both are otherwise valid.
    if !bad.contains("avoidance.selector") && !bad.contains("avoidance.actions") {
        let n_actions = s.avoidance.actions.len();
        if let Some(message) =
            crate::learning::parse_selector(&s.avoidance.selector, n_actions).err()
        {
            errors.push(ScenarioError::Invalid {
                at: at("avoidance.selector"),
                key: "avoidance.selector".into(),
                message,
            });
        }
    }
    // Group selectors, like the main one, are checked against the action set.
    if !bad.contains("avoidance.groups") && !bad.contains("avoidance.actions") {
        let n_actions = s.avoidance.actions.len();
        for (i, g) in s.avoidance.groups.iter().enumerate() {
            if let Some(message) = crate::learning::parse_selector(&g.selector, n_actions).err() {
                let at = leaves
                    .get("avoidance.groups")
                    .map_or_else(|| fallback.clone(), |l| l.field(i, "selector").clone());
                errors.push(ScenarioError::Invalid {
                    at,
                    key: format!("{}.selector", group_key("avoidance.groups", i)),
                    message,
                });
            }
        }
    }
    let grouped: u64 = s.avoidance.groups.iter().map(|g| u64::from(g.robots)).sum();
    if !bad.contains("avoidance.groups")
        && !bad.contains("world.robots")
        && grouped > u64::from(s.world.robots)
    {
        let sizes: Vec<String> = s
            .avoidance
            .groups
            .iter()
            .map(|g| g.robots.to_string())
            .collect();
        errors.push(ScenarioError::Invalid {
            at: at("avoidance.groups"),
            key: "avoidance.groups".into(),
            message: format!(
                "the groups hold {grouped} robots ({}), more than world.robots = {}; \
                 the group sizes must sum to at most the number of robots",
                sizes.join(" + "),
                s.world.robots
            ),
        });
    }
    errors.extend(relation(
        "duration",
        "dt",
        s.duration < s.dt,
        format!("at least one time step, dt = {} s", s.dt),
        Value::Float(s.duration).to_string(),
    ));
    let world_ok = !bad.iter().any(|k| k.starts_with("world."));
    let size_error = if world_ok {
        world_size_error(&s.world)
    } else {
        None
    };
    if let Some(message) = &size_error {
        errors.push(ScenarioError::Invalid {
            at: world_header.cloned().unwrap_or_else(|| fallback.clone()),
            key: "world".into(),
            message: message.clone(),
        });
    }
    if world_ok
        && size_error.is_none()
        && let Some(message) = crate::world::layout::check_fits(&s.world).err()
    {
        errors.push(ScenarioError::Invalid {
            at: world_header.cloned().unwrap_or_else(|| fallback.clone()),
            key: "world".into(),
            message,
        });
    }
    if !bad
        .iter()
        .any(|k| k.starts_with("foraging.") || k.starts_with("avoidance."))
    {
        let written: Vec<&str> = leaves.keys().copied().collect();
        errors.extend(super::foraging::check(&s, &written, None, &at));
    }
    if errors.is_empty() {
        (Some(s), errors)
    } else {
        (None, errors)
    }
}

/// Whether the world is small enough to build: the waypoint grid (which the
/// layout, the planner and the pictures allocate) and the initial stock are
/// bounded, so that no accepted scenario exhausts memory or time before the
/// first step. Each key is bounded on its own; this bounds their products.
fn world_size_error(w: &super::params::WorldParams) -> Option<String> {
    let s = 2.0 * w.bucket_radius + 2.0 * w.tolerance;
    let m = w.robot_radius.max(w.station_radius);
    let along = |side: f64| ((side - 2.0 * m) / s).floor().max(0.0) + 1.0;
    let (cols, rows) = (along(w.width), along(w.length * w.scale));
    let waypoints = cols * rows;
    if waypoints > spec::MAX_WAYPOINTS {
        return Some(format!(
            "the map would hold about {waypoints:.0} waypoints ({cols:.0} columns × {rows:.0} rows of spacing \
             2·bucket_radius + 2·tolerance = {s} u over width {} u × length·scale {} u); at most {} are \
             allowed: reduce width, length or scale, or increase bucket_radius or tolerance",
            w.width,
            w.length * w.scale,
            spec::MAX_WAYPOINTS
        ));
    }
    let buckets = (f64::from(w.buckets) * w.scale).round().max(1.0);
    let letters = buckets * f64::from(w.bucket_capacity);
    if letters > spec::MAX_STOCK_LETTERS {
        return Some(format!(
            "the buckets would hold {letters:.0} letters (buckets·scale = {buckets:.0} × bucket_capacity {}); \
             at most {} are allowed: reduce buckets, scale or bucket_capacity",
            w.bucket_capacity,
            spec::MAX_STOCK_LETTERS
        ));
    }
    None
}

/// The leaves of a checked scenario (without the sweep), all placed at `at`.
fn leaves_of(s: &Scenario, at: &Location) -> BTreeMap<&'static str, Leaf> {
    super::flat_all(s)
        .into_iter()
        .filter_map(|(k, v)| spec::find(&k).map(|spec| (spec.key, Leaf::new(v, at.clone()))))
        .collect()
}

/// Checks one sweep axis: the key must be a scalar key, and every value must
/// give a valid scenario when applied to the base. Returns the canonical axis.
fn check_axis(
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
