//! Plain TOML values from the parser's spanned ones.

use toml::Value;
use toml::de::DeValue;

/// A TOML number that has no plain value; the message describes it as the
/// `got` of a scenario error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(super) enum ValueError {
    /// An integer beyond 64 bits, as written.
    #[error("{0}, which does not fit in a 64-bit integer")]
    IntegerTooLarge(String),
    /// A float that does not parse as an `f64`, as written.
    #[error("{0}, which is not a representable number")]
    FloatNotRepresentable(String),
}

/// Converts a spanned parser value into a plain `toml::Value`.
pub(super) fn to_value(v: &DeValue<'_>) -> Result<Value, ValueError> {
    Ok(match v {
        DeValue::String(s) => Value::String(s.to_string()),
        DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
            Ok(n) => Value::Integer(n),
            Err(_) => return Err(ValueError::IntegerTooLarge(i.to_string())),
        },
        DeValue::Float(f) => match f.as_str().parse::<f64>() {
            Ok(x) => Value::Float(x),
            Err(_) => return Err(ValueError::FloatNotRepresentable(f.to_string())),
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
