//! broth's tables are polars [`DataFrame`]s: building them from the
//! simulator's rows and columns, reading cells back as [`Value`]s, and
//! comparing two tables bit for bit.
//!
//! Tables hold five column types only (f64, i64, u64, bool, string) and no
//! nulls; [`check_columns`] enforces that on every file read, so a written
//! table reads back equal to itself. Equality for determinism tests is
//! [`first_difference`]: bitwise for floats, so NaN equals an identical NaN
//! and 0.0 differs from -0.0 (polars' own `==` treats both pairs as equal).

use polars::prelude::{AnyValue, Column, DataFrame, DataType, IntoColumn, NamedFrom, Series};
use serde_json::{Map, Value as JsonValue};

use super::error::OutputError;
use crate::metrics::Value;

/// A column of `values`, which must all have one type (the first value's).
pub fn column(name: &str, values: &[Value]) -> Result<Column, OutputError> {
    let clash = |v: &Value, want: &Value| {
        OutputError::Table(format!(
            "column `{name}`: value of type {} in a column of type {}",
            v.type_name(),
            want.type_name()
        ))
    };
    let Some(first) = values.first() else {
        return Err(OutputError::Table(format!(
            "column `{name}` has no values to tell its type"
        )));
    };
    macro_rules! collect {
        ($variant:ident) => {
            values
                .iter()
                .map(|v| match v {
                    Value::$variant(x) => Ok(x.clone()),
                    other => Err(clash(other, first)),
                })
                .collect::<Result<Vec<_>, _>>()?
        };
    }
    let series = match first {
        Value::F64(_) => Series::new(name.into(), collect!(F64)),
        Value::I64(_) => Series::new(name.into(), collect!(I64)),
        Value::U64(_) => Series::new(name.into(), collect!(U64)),
        Value::Bool(_) => Series::new(name.into(), collect!(Bool)),
        Value::Str(_) => Series::new(name.into(), collect!(Str)),
    };
    Ok(series.into_column())
}

/// A table of `columns`, which must be equally long and distinctly named.
pub fn frame(columns: Vec<Column>) -> Result<DataFrame, OutputError> {
    let height = columns.first().map_or(0, Column::len);
    for (i, c) in columns.iter().enumerate() {
        if columns[..i].iter().any(|d| d.name() == c.name()) {
            return Err(OutputError::Table(format!(
                "duplicate column `{}`",
                c.name()
            )));
        }
        if c.len() != height {
            return Err(OutputError::Table(format!(
                "column `{}` has {} rows but column `{}` has {height}",
                c.name(),
                c.len(),
                columns[0].name()
            )));
        }
    }
    DataFrame::new(height, columns).map_err(|e| OutputError::Table(e.to_string()))
}

/// Builds a table from rows of `(name, value)` pairs.
///
/// Every row must have the same names with the same types in the same
/// order. An empty slice gives a table without columns.
pub fn from_rows(rows: &[Vec<(String, Value)>]) -> Result<DataFrame, OutputError> {
    let Some(first) = rows.first() else {
        return Ok(DataFrame::empty());
    };
    for (r, row) in rows.iter().enumerate() {
        if row.len() != first.len() {
            return Err(OutputError::Table(format!(
                "row {r} has {} values but row 0 has {}",
                row.len(),
                first.len()
            )));
        }
        if let Some(((name, _), (want, _))) = row.iter().zip(first).find(|(a, b)| a.0 != b.0) {
            return Err(OutputError::Table(format!(
                "row {r} has column `{name}` where row 0 has `{want}`"
            )));
        }
    }
    let columns = (0..first.len())
        .map(|k| {
            let values: Vec<Value> = rows.iter().map(|row| row[k].1.clone()).collect();
            column(&first[k].0, &values)
        })
        .collect::<Result<Vec<_>, _>>()?;
    frame(columns)
}

/// A polars cell as a [`Value`]; `None` for a null or a type tables do not hold.
fn to_value(v: AnyValue<'_>) -> Option<Value> {
    Some(match v {
        AnyValue::Float64(x) => Value::F64(x),
        AnyValue::Int64(x) => Value::I64(x),
        AnyValue::UInt64(x) => Value::U64(x),
        AnyValue::Boolean(x) => Value::Bool(x),
        AnyValue::String(s) => Value::Str(s.to_string()),
        AnyValue::StringOwned(s) => Value::Str(s.to_string()),
        _ => return None,
    })
}

/// The cell of column `name` in row `row`, if both exist.
pub fn value(df: &DataFrame, name: &str, row: usize) -> Option<Value> {
    let c = df.column(name).ok()?;
    (row < c.len()).then(|| c.get(row).ok().and_then(to_value))?
}

/// Every cell of column `name`, in row order.
pub fn values(df: &DataFrame, name: &str) -> Result<Vec<Value>, OutputError> {
    let c = df
        .column(name)
        .map_err(|_| OutputError::Table(format!("no column `{name}`")))?;
    (0..c.len())
        .map(|i| {
            c.get(i).ok().and_then(to_value).ok_or_else(|| {
                OutputError::Table(format!("column `{name}`, row {i}: null or unsupported"))
            })
        })
        .collect()
}

/// Column `name` as numbers (integers and booleans converted); an error for text.
pub fn numbers(df: &DataFrame, name: &str) -> Result<Vec<f64>, OutputError> {
    values(df, name)?
        .iter()
        .map(|v| {
            v.as_f64()
                .ok_or_else(|| OutputError::Table(format!("column `{name}` is text, not numbers")))
        })
        .collect()
}

/// Checks that every column has one of the five table types and no nulls.
pub fn check_columns(df: &DataFrame, path: &std::path::Path) -> Result<(), OutputError> {
    for c in df.columns() {
        match c.dtype() {
            DataType::Float64
            | DataType::Int64
            | DataType::UInt64
            | DataType::Boolean
            | DataType::String => {}
            other => {
                return Err(OutputError::UnsupportedColumn {
                    path: path.to_path_buf(),
                    column: c.name().to_string(),
                    dtype: other.to_string(),
                });
            }
        }
        if c.null_count() > 0 {
            return Err(OutputError::NullValues {
                path: path.to_path_buf(),
                column: c.name().to_string(),
            });
        }
    }
    Ok(())
}

/// Where two tables first differ (names, types, lengths or a cell), or
/// `None` when they are identical; floats are compared bit for bit.
pub fn first_difference(a: &DataFrame, b: &DataFrame) -> Option<String> {
    let (na, nb) = (a.get_column_names(), b.get_column_names());
    if na != nb {
        return Some(format!("columns {na:?} vs {nb:?}"));
    }
    if a.height() != b.height() {
        return Some(format!("{} rows vs {}", a.height(), b.height()));
    }
    for (x, y) in a.columns().iter().zip(b.columns()) {
        if x.dtype() != y.dtype() {
            return Some(format!(
                "column `{}`: type {} vs {}",
                x.name(),
                x.dtype(),
                y.dtype()
            ));
        }
        for i in 0..x.len() {
            let (u, v) = (
                x.get(i).ok().and_then(to_value),
                y.get(i).ok().and_then(to_value),
            );
            if u != v || u.is_none() {
                return Some(format!("column `{}`, row {i}: {u:?} vs {v:?}", x.name()));
            }
        }
    }
    None
}

/// Whether two tables are identical, floats bit for bit (see [`first_difference`]).
pub fn identical(a: &DataFrame, b: &DataFrame) -> bool {
    first_difference(a, b).is_none()
}

/// Row `i` as a JSON object keyed by column name, in column order.
///
/// Non-finite floats (NaN, infinities) become `null`, as JSON cannot
/// represent them. An out-of-range `i` gives an empty object.
pub fn json_row(df: &DataFrame, i: usize) -> Map<String, JsonValue> {
    let mut map = Map::new();
    for c in df.columns() {
        if let Some(v) = value(df, c.name(), i) {
            map.insert(c.name().to_string(), v.to_json());
        }
    }
    map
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
    fn from_rows_builds_typed_columns_in_order() {
        let rows = vec![
            row(&[("a", 1.5.into()), ("b", 2u64.into()), ("c", "x".into())]),
            row(&[("a", f64::NAN.into()), ("b", 3u64.into()), ("c", "".into())]),
        ];
        let t = from_rows(&rows).unwrap();
        assert_eq!(t.height(), 2);
        assert_eq!(t.get_column_names(), ["a", "b", "c"]);
        assert_eq!(t.column("b").unwrap().dtype(), &DataType::UInt64);
        assert_eq!(values(&t, "b").unwrap(), [Value::U64(2), Value::U64(3)]);
        assert_eq!(value(&t, "c", 0), Some(Value::from("x")));
        assert_eq!(value(&t, "c", 2), None);
        assert!(value(&t, "z", 0).is_none());
    }

    #[test]
    fn from_rows_rejects_disagreeing_rows() {
        let type_clash = vec![row(&[("a", 1.0.into())]), row(&[("a", 1i64.into())])];
        assert!(from_rows(&type_clash).is_err());
        let name_clash = vec![row(&[("a", 1.0.into())]), row(&[("b", 1.0.into())])];
        assert!(from_rows(&name_clash).is_err());
        let width_clash = vec![
            row(&[("a", 1.0.into())]),
            row(&[("a", 1.0.into()), ("b", 1.0.into())]),
        ];
        assert!(from_rows(&width_clash).is_err());
        let duplicate = vec![row(&[("a", 1.0.into()), ("a", 2.0.into())])];
        let err = from_rows(&duplicate).unwrap_err();
        assert!(err.to_string().contains("duplicate column `a`"), "{err}");
        assert_eq!(from_rows(&[]).unwrap().width(), 0);
    }

    #[test]
    fn frame_checks_lengths() {
        let a = Column::new("a".into(), [1i64, 2]);
        let b = Column::new("b".into(), [true]);
        let err = frame(vec![a, b]).unwrap_err();
        assert!(err.to_string().contains("column `b` has 1 rows"), "{err}");
    }

    #[test]
    fn equality_is_bitwise_for_nan_and_signed_zero() {
        let f = |v: &[f64]| frame(vec![Column::new("x".into(), v)]).unwrap();
        assert!(identical(&f(&[f64::NAN, 1.0]), &f(&[f64::NAN, 1.0])));
        assert!(!identical(&f(&[f64::NAN, 1.0]), &f(&[f64::NAN, 2.0])));
        // Zero and negative zero differ bitwise, so determinism tests see them apart.
        let d = first_difference(&f(&[0.0]), &f(&[-0.0])).unwrap();
        assert!(d.contains("row 0"), "{d}");
        let i = frame(vec![Column::new("x".into(), [0i64])]).unwrap();
        assert!(first_difference(&f(&[0.0]), &i).unwrap().contains("type"));
    }

    #[test]
    fn json_row_keeps_column_order_and_maps_nan_to_null() {
        let rows = vec![row(&[
            ("f", f64::NAN.into()),
            ("h", 0.25.into()),
            ("i", (-3i64).into()),
            ("b", true.into()),
            ("s", "hi".into()),
        ])];
        let t = from_rows(&rows).unwrap();
        let obj = json_row(&t, 0);
        assert_eq!(obj.keys().collect::<Vec<_>>(), ["f", "h", "i", "b", "s"]);
        assert_eq!(obj["f"], JsonValue::Null);
        assert_eq!(obj["h"], serde_json::json!(0.25));
        assert_eq!(obj["s"], serde_json::json!("hi"));
        assert!(json_row(&t, 1).is_empty());
    }
}
