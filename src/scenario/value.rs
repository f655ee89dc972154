//! Plain TOML values from the parser's spanned ones.

use toml::Value;
use toml::de::DeValue;

/// Converts a spanned parser value into a plain `toml::Value`; the error describes an integer that does not fit.
pub(super) fn to_value(v: &DeValue<'_>) -> Result<Value, String> {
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
