//! The raw file: TOML text parsed with spans and flattened into dotted leaf keys, each remembering where it was written.
//!
//! This is what the file holds, checked only for its shape (known keys and
//! tables, values that fit in 64 bits); `validate` checks the values.

use super::error::{Location, ScenarioError, describe_de, sweep_key, unknown_key_or_table};
use super::spec;
use super::value::to_value;
use std::collections::BTreeMap;
use toml::Value;
use toml::de::{DeTable, DeValue};

/// The file label of the built-in default world.
pub const BUILTIN: &str = "<built-in>";
/// The file label of `--set` overrides.
pub const OVERRIDE: &str = "--set";

/// The text being loaded, for turning byte offsets into lines and columns.
pub(super) struct Source<'a> {
    text: &'a str,
    label: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> Source<'a> {
    pub(super) fn new(text: &'a str, label: &'a str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Source {
            text,
            label,
            line_starts,
        }
    }

    /// The 1-based line and column (in characters) of a byte offset.
    pub(super) fn loc(&self, offset: usize) -> Location {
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
    pub(super) fn fallback(&self) -> Location {
        if self.label == BUILTIN || self.label == OVERRIDE {
            Location::file(self.label)
        } else {
            Location::at(self.label, 1, 1)
        }
    }
}

/// One leaf value and where it was written.
#[derive(Debug, Clone)]
pub(super) struct Leaf {
    pub(super) value: Value,
    /// Where the key was written (scalar errors point here).
    pub(super) at: Location,
    /// Where each array element was written, when known.
    pub(super) items: Vec<Location>,
    /// Where each key of each table element of an array was written, when known.
    pub(super) fields: Vec<BTreeMap<String, Location>>,
}

impl Leaf {
    pub(super) fn new(value: Value, at: Location) -> Self {
        Leaf {
            value,
            at,
            items: Vec::new(),
            fields: Vec::new(),
        }
    }

    /// The location of array element `i`, or of the key when unknown.
    pub(super) fn item(&self, i: usize) -> &Location {
        self.items.get(i).unwrap_or(&self.at)
    }

    /// The location of key `name` of table element `i`, or of the element when unknown.
    pub(super) fn field(&self, i: usize, name: &str) -> &Location {
        self.fields
            .get(i)
            .and_then(|f| f.get(name))
            .unwrap_or_else(|| self.item(i))
    }
}

/// One sweep axis as written.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) key: String,
    pub(super) at: Location,
    pub(super) values: Vec<(Value, Location)>,
}

/// The flattened document: leaves by dotted key, table positions, sweep axes, structural errors.
#[derive(Default)]
pub(super) struct Doc {
    pub(super) leaves: BTreeMap<&'static str, Leaf>,
    pub(super) tables: BTreeMap<&'static str, Location>,
    pub(super) sweep: Vec<Axis>,
    pub(super) errors: Vec<ScenarioError>,
}

impl Doc {
    pub(super) fn walk_top(&mut self, root: &DeTable<'_>, src: &Source<'_>) {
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
                got: got.to_string(),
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
                                got: got.to_string(),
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
