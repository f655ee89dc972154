//! The polars-free in-memory table that the simulator fills and the writers serialise.
//!
//! A [`Table`] is a list of named, equally long, typed columns. Equality is
//! bitwise for floats, so two tables holding NaN in the same cells compare
//! equal; this is what determinism tests want.

use serde_json::{Map, Number, Value as JsonValue};

use super::error::OutputError;

/// One typed column of a [`Table`].
#[derive(Debug, Clone)]
pub enum ColumnData {
    /// 64-bit floats; NaN is allowed and round-trips through Parquet.
    F64(Vec<f64>),
    /// Signed 64-bit integers.
    I64(Vec<i64>),
    /// Unsigned 64-bit integers (seeds, counters).
    U64(Vec<u64>),
    /// Booleans.
    Bool(Vec<bool>),
    /// UTF-8 strings; empty strings are allowed.
    Str(Vec<String>),
}

impl ColumnData {
    /// Returns the number of values in the column.
    pub fn len(&self) -> usize {
        match self {
            ColumnData::F64(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::U64(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
            ColumnData::Str(v) => v.len(),
        }
    }

    /// Returns true when the column holds no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Returns the name of the column's type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            ColumnData::F64(_) => "f64",
            ColumnData::I64(_) => "i64",
            ColumnData::U64(_) => "u64",
            ColumnData::Bool(_) => "bool",
            ColumnData::Str(_) => "str",
        }
    }

    /// Returns the value in row `i`, or `None` when `i` is out of range.
    pub fn value(&self, i: usize) -> Option<Value> {
        Some(match self {
            ColumnData::F64(v) => Value::F64(*v.get(i)?),
            ColumnData::I64(v) => Value::I64(*v.get(i)?),
            ColumnData::U64(v) => Value::U64(*v.get(i)?),
            ColumnData::Bool(v) => Value::Bool(*v.get(i)?),
            ColumnData::Str(v) => Value::Str(v.get(i)?.clone()),
        })
    }

    /// Creates an empty column of the same type as `value`.
    fn empty_like(value: &Value, capacity: usize) -> Self {
        match value {
            Value::F64(_) => ColumnData::F64(Vec::with_capacity(capacity)),
            Value::I64(_) => ColumnData::I64(Vec::with_capacity(capacity)),
            Value::U64(_) => ColumnData::U64(Vec::with_capacity(capacity)),
            Value::Bool(_) => ColumnData::Bool(Vec::with_capacity(capacity)),
            Value::Str(_) => ColumnData::Str(Vec::with_capacity(capacity)),
        }
    }

    /// Appends `value`, or gives it back when its type differs from the column's.
    fn push(&mut self, value: Value) -> Result<(), Value> {
        match (self, value) {
            (ColumnData::F64(v), Value::F64(x)) => v.push(x),
            (ColumnData::I64(v), Value::I64(x)) => v.push(x),
            (ColumnData::U64(v), Value::U64(x)) => v.push(x),
            (ColumnData::Bool(v), Value::Bool(x)) => v.push(x),
            (ColumnData::Str(v), Value::Str(x)) => v.push(x),
            (_, other) => return Err(other),
        }
        Ok(())
    }
}

/// Compares two float slices bit for bit, so that NaN equals an identical NaN.
fn f64_bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl PartialEq for ColumnData {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (ColumnData::F64(a), ColumnData::F64(b)) => f64_bits_eq(a, b),
            (ColumnData::I64(a), ColumnData::I64(b)) => a == b,
            (ColumnData::U64(a), ColumnData::U64(b)) => a == b,
            (ColumnData::Bool(a), ColumnData::Bool(b)) => a == b,
            (ColumnData::Str(a), ColumnData::Str(b)) => a == b,
            _ => false,
        }
    }
}

impl Eq for ColumnData {}

/// One typed cell, used to build tables row by row.
#[derive(Debug, Clone)]
pub enum Value {
    /// A 64-bit float.
    F64(f64),
    /// A signed 64-bit integer.
    I64(i64),
    /// An unsigned 64-bit integer.
    U64(u64),
    /// A boolean.
    Bool(bool),
    /// A string.
    Str(String),
}

impl Value {
    /// Returns the name of the value's type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::F64(_) => "f64",
            Value::I64(_) => "i64",
            Value::U64(_) => "u64",
            Value::Bool(_) => "bool",
            Value::Str(_) => "str",
        }
    }

    /// Converts the value to JSON; NaN and infinities become `null`.
    pub fn to_json(&self) -> JsonValue {
        match self {
            Value::F64(x) => Number::from_f64(*x).map_or(JsonValue::Null, JsonValue::Number),
            Value::I64(x) => JsonValue::from(*x),
            Value::U64(x) => JsonValue::from(*x),
            Value::Bool(x) => JsonValue::Bool(*x),
            Value::Str(s) => JsonValue::String(s.clone()),
        }
    }
}

impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Value::F64(a), Value::F64(b)) => a.to_bits() == b.to_bits(),
            (Value::I64(a), Value::I64(b)) => a == b,
            (Value::U64(a), Value::U64(b)) => a == b,
            (Value::Bool(a), Value::Bool(b)) => a == b,
            (Value::Str(a), Value::Str(b)) => a == b,
            _ => false,
        }
    }
}

impl Eq for Value {}

impl From<f64> for Value {
    fn from(x: f64) -> Self {
        Value::F64(x)
    }
}

impl From<i64> for Value {
    fn from(x: i64) -> Self {
        Value::I64(x)
    }
}

impl From<u64> for Value {
    fn from(x: u64) -> Self {
        Value::U64(x)
    }
}

impl From<bool> for Value {
    fn from(x: bool) -> Self {
        Value::Bool(x)
    }
}

impl From<String> for Value {
    fn from(s: String) -> Self {
        Value::Str(s)
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Self {
        Value::Str(s.to_owned())
    }
}

/// A column-oriented table: named columns of equal length, in a fixed order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Table {
    /// The columns, in output order; all have the same length and distinct names.
    pub columns: Vec<(String, ColumnData)>,
}

impl Table {
    /// Creates a table with no columns and no rows.
    pub fn new() -> Self {
        Table {
            columns: Vec::new(),
        }
    }

    /// Appends a column.
    ///
    /// # Panics
    ///
    /// Panics when the name is already taken or the length differs from the
    /// existing columns; use [`Table::try_push_col`] to get an error instead.
    pub fn push_col(&mut self, name: impl Into<String>, data: ColumnData) {
        if let Err(e) = self.try_push_col(name, data) {
            panic!("{e}");
        }
    }

    /// Appends a column, refusing duplicate names and mismatched lengths.
    pub fn try_push_col(
        &mut self,
        name: impl Into<String>,
        data: ColumnData,
    ) -> Result<(), OutputError> {
        let name = name.into();
        if self.get(&name).is_some() {
            return Err(OutputError::Table(format!("duplicate column `{name}`")));
        }
        if let Some((first, col)) = self.columns.first()
            && col.len() != data.len()
        {
            return Err(OutputError::Table(format!(
                "column `{name}` has {} rows but column `{first}` has {}",
                data.len(),
                col.len()
            )));
        }
        self.columns.push((name, data));
        Ok(())
    }

    /// Returns the number of rows (0 for a table without columns).
    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// Returns the number of columns.
    pub fn n_cols(&self) -> usize {
        self.columns.len()
    }

    /// Returns the column called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&ColumnData> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    /// Returns the column names in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.columns.iter().map(|(n, _)| n.as_str())
    }

    /// Checks that all columns have the same length and distinct names.
    ///
    /// The fields are public, so a table built by hand may break the rules that
    /// [`Table::push_col`] enforces; the writers call this first.
    pub fn validate(&self) -> Result<(), OutputError> {
        let n = self.n_rows();
        for (i, (name, col)) in self.columns.iter().enumerate() {
            if col.len() != n {
                return Err(OutputError::Table(format!(
                    "column `{name}` has {} rows but column `{}` has {n}",
                    col.len(),
                    self.columns[0].0
                )));
            }
            if self.columns[..i].iter().any(|(m, _)| m == name) {
                return Err(OutputError::Table(format!("duplicate column `{name}`")));
            }
        }
        Ok(())
    }

    /// Builds a table from rows of `(name, value)` pairs.
    ///
    /// Every row must have the same names with the same types in the same
    /// order. An empty slice gives a table without columns.
    pub fn from_rows(rows: &[Vec<(String, Value)>]) -> Result<Table, OutputError> {
        let Some(first) = rows.first() else {
            return Ok(Table::new());
        };
        let mut table = Table::new();
        for (name, value) in first {
            if table.get(name).is_some() {
                return Err(OutputError::Table(format!("duplicate column `{name}`")));
            }
            table
                .columns
                .push((name.clone(), ColumnData::empty_like(value, rows.len())));
        }
        for (r, row) in rows.iter().enumerate() {
            if row.len() != table.columns.len() {
                return Err(OutputError::Table(format!(
                    "row {r} has {} values but row 0 has {}",
                    row.len(),
                    table.columns.len()
                )));
            }
            for ((name, value), (col_name, col)) in row.iter().zip(table.columns.iter_mut()) {
                if name != col_name {
                    return Err(OutputError::Table(format!(
                        "row {r} has column `{name}` where row 0 has `{col_name}`"
                    )));
                }
                if let Err(v) = col.push(value.clone()) {
                    return Err(OutputError::Table(format!(
                        "row {r}, column `{name}`: value of type {} in a column of type {}",
                        v.type_name(),
                        col.type_name()
                    )));
                }
            }
        }
        Ok(table)
    }

    /// Returns row `i` as a JSON object keyed by column name.
    ///
    /// Keys come out sorted by name, because the crate does not enable
    /// serde_json's `preserve_order` feature; with it they would keep column order.
    ///
    /// Non-finite floats (NaN, infinities) become `null`, as JSON cannot
    /// represent them. An out-of-range `i` gives an empty object.
    pub fn to_json_object_row(&self, i: usize) -> Map<String, JsonValue> {
        let mut map = Map::new();
        if i >= self.n_rows() {
            return map;
        }
        for (name, col) in &self.columns {
            if let Some(v) = col.value(i) {
                map.insert(name.clone(), v.to_json());
            }
        }
        map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(values: &[(&str, Value)]) -> Vec<(String, Value)> {
        values
            .iter()
            .map(|(n, v)| ((*n).to_owned(), v.clone()))
            .collect()
    }

    #[test]
    fn from_rows_builds_columns_in_order() {
        let rows = vec![
            row(&[("a", 1.5.into()), ("b", 2u64.into()), ("c", "x".into())]),
            row(&[("a", f64::NAN.into()), ("b", 3u64.into()), ("c", "".into())]),
        ];
        let t = Table::from_rows(&rows).unwrap();
        assert_eq!(t.n_rows(), 2);
        assert_eq!(t.names().collect::<Vec<_>>(), ["a", "b", "c"]);
        assert_eq!(t.get("b"), Some(&ColumnData::U64(vec![2, 3])));
        assert!(t.get("z").is_none());
    }

    #[test]
    fn from_rows_rejects_disagreeing_rows() {
        let type_clash = vec![row(&[("a", 1.0.into())]), row(&[("a", 1i64.into())])];
        assert!(Table::from_rows(&type_clash).is_err());
        let name_clash = vec![row(&[("a", 1.0.into())]), row(&[("b", 1.0.into())])];
        assert!(Table::from_rows(&name_clash).is_err());
        let width_clash = vec![
            row(&[("a", 1.0.into())]),
            row(&[("a", 1.0.into()), ("b", 1.0.into())]),
        ];
        assert!(Table::from_rows(&width_clash).is_err());
        let duplicate = vec![row(&[("a", 1.0.into()), ("a", 2.0.into())])];
        assert!(Table::from_rows(&duplicate).is_err());
        assert_eq!(Table::from_rows(&[]).unwrap(), Table::new());
    }

    #[test]
    fn push_col_checks_lengths_and_names() {
        let mut t = Table::new();
        t.push_col("a", ColumnData::I64(vec![1, 2]));
        assert!(t.try_push_col("b", ColumnData::Bool(vec![true])).is_err());
        assert!(
            t.try_push_col("a", ColumnData::Bool(vec![true, false]))
                .is_err()
        );
        t.push_col("b", ColumnData::Bool(vec![true, false]));
        assert_eq!(t.n_rows(), 2);
        assert_eq!(t.n_cols(), 2);
        t.validate().unwrap();
        t.columns.push(("c".into(), ColumnData::F64(vec![1.0])));
        assert!(t.validate().is_err());
    }

    #[test]
    #[should_panic(expected = "column `b` has 1 rows")]
    fn push_col_panics_on_ragged_column() {
        let mut t = Table::new();
        t.push_col("a", ColumnData::I64(vec![1, 2]));
        t.push_col("b", ColumnData::I64(vec![1]));
    }

    #[test]
    fn equality_is_bitwise_for_nan() {
        let a = Table {
            columns: vec![("x".into(), ColumnData::F64(vec![f64::NAN, 1.0]))],
        };
        let b = a.clone();
        assert_eq!(a, b);
        let c = Table {
            columns: vec![("x".into(), ColumnData::F64(vec![f64::NAN, 2.0]))],
        };
        assert_ne!(a, c);
        // Zero and negative zero differ bitwise, so determinism tests see them apart.
        assert_ne!(ColumnData::F64(vec![0.0]), ColumnData::F64(vec![-0.0]));
        assert_ne!(ColumnData::F64(vec![]), ColumnData::I64(vec![]));
        assert_eq!(Value::F64(f64::NAN), Value::F64(f64::NAN));
    }

    #[test]
    fn json_row_maps_nan_to_null() {
        let rows = vec![row(&[
            ("f", f64::NAN.into()),
            ("g", f64::INFINITY.into()),
            ("h", 0.25.into()),
            ("i", (-3i64).into()),
            ("u", u64::MAX.into()),
            ("b", true.into()),
            ("s", "hi".into()),
        ])];
        let t = Table::from_rows(&rows).unwrap();
        let obj = t.to_json_object_row(0);
        assert_eq!(obj["f"], JsonValue::Null);
        assert_eq!(obj["g"], JsonValue::Null);
        assert_eq!(obj["h"], serde_json::json!(0.25));
        assert_eq!(obj["i"], serde_json::json!(-3));
        assert_eq!(obj["u"], serde_json::json!(u64::MAX));
        assert_eq!(obj["b"], serde_json::json!(true));
        assert_eq!(obj["s"], serde_json::json!("hi"));
        assert!(t.to_json_object_row(1).is_empty());
    }
}
