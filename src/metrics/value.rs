//! [`Value`], the one scalar type of broth's tables: a metric, a parameter
//! or an id, as it goes into a table cell or a `--json` field.

use serde_json::{Number, Value as JsonValue};

/// One typed cell: what a metric, a parameter or an id column holds.
#[derive(Debug, Clone)]
pub enum Value {
    /// A 64-bit float; NaN is allowed (a mean over no cycles, say).
    F64(f64),
    /// A signed 64-bit integer (counts).
    I64(i64),
    /// An unsigned 64-bit integer (seeds).
    U64(u64),
    /// A boolean.
    Bool(bool),
    /// A string (labels, ids).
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

    /// The value as a number: integers and booleans (0 or 1) converted, text `None`.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::F64(x) => Some(*x),
            Value::I64(i) => Some(*i as f64),
            Value::U64(u) => Some(*u as f64),
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            Value::Str(_) => None,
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

/// Equality is bitwise for floats, so that NaN equals an identical NaN and
/// 0.0 differs from -0.0: what determinism tests want.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_maps_non_finite_floats_to_null() {
        assert_eq!(Value::F64(f64::NAN).to_json(), JsonValue::Null);
        assert_eq!(Value::F64(f64::INFINITY).to_json(), JsonValue::Null);
        assert_eq!(Value::F64(0.25).to_json(), serde_json::json!(0.25));
        assert_eq!(Value::I64(-3).to_json(), serde_json::json!(-3));
        assert_eq!(Value::U64(u64::MAX).to_json(), serde_json::json!(u64::MAX));
        assert_eq!(Value::Bool(true).to_json(), serde_json::json!(true));
        assert_eq!(Value::from("hi").to_json(), serde_json::json!("hi"));
    }

    #[test]
    fn equality_is_bitwise() {
        assert_eq!(Value::F64(f64::NAN), Value::F64(f64::NAN));
        assert_ne!(Value::F64(0.0), Value::F64(-0.0));
        assert_ne!(Value::I64(1), Value::U64(1));
        assert_eq!(Value::Bool(true).as_f64(), Some(1.0));
        assert_eq!(Value::from("x").as_f64(), None);
    }
}
