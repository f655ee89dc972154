//! Hive-partitioned datasets: `DIR/<table>/<key>=<value>/…/part-<run_id>.parquet`.
//!
//! Following the Hive convention, a part file does not repeat its partition
//! columns; readers (polars with `hive_partitioning=True`, DuckDB with
//! `hive_partitioning = true`, pandas/pyarrow) take them from the path.
//! Values are written as their plain text (`20`, `0.5`, `population_mix:0.3`)
//! with `%XX` escapes for characters other than `A–Z a–z 0–9 . _ - : +`.

use crate::output::frame::column;
use crate::output::{OutputError, Table, Value, VerifyError, read_parquet};
use polars::prelude::DataFrame;
use std::path::{Path, PathBuf};

/// The text of a partition value in a path.
pub fn encode_value(v: &toml::Value) -> String {
    let raw = match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    let mut out = String::with_capacity(raw.len());
    for b in raw.bytes() {
        if b.is_ascii_alphanumeric() || b".-_:+".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Undoes `encode_value`'s escapes.
pub fn decode_value(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && let Ok(b) = u8::from_str_radix(&s[i + 1..i + 3], 16)
        {
            out.push(b);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The part file of one run in `table`.
pub fn part_path(
    root: &Path,
    table: Table,
    partition: &[(String, String)],
    run_id: &str,
) -> PathBuf {
    let mut p = root.join(table.name());
    for (k, v) in partition {
        p.push(format!("{k}={v}"));
    }
    p.push(format!("part-{run_id}.parquet"));
    p
}

/// Every part file under `root/table`, sorted by path.
pub fn part_files(root: &Path, table: Table) -> Result<Vec<PathBuf>, OutputError> {
    let mut out = Vec::new();
    let mut stack = vec![root.join(table.name())];
    while let Some(dir) = stack.pop() {
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(source) => return Err(OutputError::io(dir, "read the dataset folder", source)),
        };
        for e in entries {
            let e = e.map_err(|source| {
                OutputError::io(dir.clone(), "read the dataset folder", source)
            })?;
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else if name.ends_with(".parquet") {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// A partition value read back from a path: integer, float or text.
fn typed(s: &str) -> Value {
    if let Ok(i) = s.parse::<i64>() {
        Value::I64(i)
    } else if let Ok(x) = s.parse::<f64>() {
        Value::F64(x)
    } else {
        Value::Str(s.to_string())
    }
}

/// Reads a whole dataset table as one table: the partition columns first
/// (from the paths, unless a file has the column itself), then the file
/// columns. Files must share their columns.
pub fn read_dataset(root: &Path, table: Table) -> Result<DataFrame, OutputError> {
    read_parts(root, table, part_files(root, table)?)
}

/// The `key=value` pairs of a part file's folders below `root/table`, values typed.
pub fn partition_of(root: &Path, table: Table, file: &Path) -> Vec<(String, Value)> {
    let base = root.join(table.name());
    let Ok(rel) = file.strip_prefix(&base) else {
        return Vec::new();
    };
    rel.parent()
        .into_iter()
        .flat_map(|p| p.components())
        .filter_map(|c| {
            let c = c.as_os_str().to_string_lossy();
            c.split_once('=')
                .map(|(k, v)| (k.to_string(), typed(&decode_value(v))))
        })
        .collect()
}

/// Reads the given part files of `root/table` as one table, like [`read_dataset`].
pub fn read_parts(
    root: &Path,
    table: Table,
    files: impl IntoIterator<Item = PathBuf>,
) -> Result<DataFrame, OutputError> {
    let mut all: Option<DataFrame> = None;
    for file in files {
        let t = read_parquet(&file)?;
        if t.height() == 0 {
            // No rows to add (a run without cycles, say), whatever its columns.
            continue;
        }
        // A file that repeats a partition column (not what sweeps write, but
        // what a hand-assembled folder may hold) keeps its own value.
        let mut columns = Vec::new();
        for (k, v) in partition_of(root, table, &file) {
            if t.column(&k).is_err() {
                columns.push(column(&k, &vec![v; t.height()])?);
            }
        }
        let t = if columns.is_empty() {
            t
        } else {
            columns.extend(t.columns().iter().cloned());
            crate::output::frame::frame(columns)?
        };
        match &mut all {
            None => all = Some(t),
            // Files of one sweep share their columns; a mismatch is an error.
            Some(acc) => {
                if acc.get_column_names() != t.get_column_names() {
                    return Err(OutputError::Table(format!(
                        "{} has columns [{}] where the parts before it have [{}]",
                        file.display(),
                        names(&t),
                        names(acc)
                    )));
                }
                acc.vstack_mut(&t)
                    .map_err(|e| OutputError::Table(format!("{}: {e}", file.display())))?;
            }
        }
    }
    let mut all = all.unwrap_or_else(DataFrame::empty);
    all.rechunk_mut();
    Ok(all)
}

fn names(t: &DataFrame) -> String {
    t.get_column_names()
        .iter()
        .map(|n| n.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What a run's part file must hold to count as written whole.
#[derive(Debug, Clone, Copy)]
pub struct Expect<'a> {
    pub run_id: &'a str,
    pub seed: u64,
    /// The number of rows, when the table's size is known in advance.
    pub rows: Option<usize>,
}

/// Checks that the part file `path` reads back whole: its footer and schema
/// decode, it has the `run_id` and `seed` columns, every row belongs to the
/// expected run, and it has the expected number of rows. Returns why not.
pub fn verify_part(path: &Path, expect: Expect<'_>) -> Result<(), VerifyError> {
    use polars::prelude::{DataType, ParquetReader, SerReader};
    let file = std::fs::File::open(path).map_err(VerifyError::Open)?;
    let mut reader = ParquetReader::new(file);
    let footer_rows = reader.num_rows().map_err(VerifyError::Footer)?;
    let schema = reader.schema().map_err(VerifyError::Schema)?;
    for col in ["run_id", "seed"] {
        if schema.get(col).is_none() {
            return Err(VerifyError::NoColumn(col));
        }
    }
    let df = reader
        .with_columns(Some(vec!["run_id".into(), "seed".into()]))
        .finish()
        .map_err(VerifyError::Decode)?;
    if df.height() != footer_rows {
        return Err(VerifyError::FooterRows {
            rows: df.height(),
            footer: footer_rows,
        });
    }
    if let Some(rows) = expect.rows
        && rows != footer_rows
    {
        return Err(VerifyError::Rows {
            rows: footer_rows,
            expected: rows,
        });
    }
    let ids = df.column("run_id").map_err(VerifyError::Column)?;
    let seeds = df.column("seed").map_err(VerifyError::Column)?;
    if ids.dtype() != &DataType::String || seeds.dtype() != &DataType::UInt64 {
        return Err(VerifyError::ColumnTypes);
    }
    let ids = ids.str().map_err(VerifyError::Column)?;
    let seeds = seeds.u64().map_err(VerifyError::Column)?;
    if ids.null_count() > 0 || seeds.null_count() > 0 {
        return Err(VerifyError::Nulls);
    }
    if let Some(other) = ids.no_null_iter().find(|id| *id != expect.run_id) {
        return Err(VerifyError::OtherRun {
            found: other.to_string(),
            expected: expect.run_id.to_string(),
        });
    }
    if let Some(other) = seeds.no_null_iter().find(|s| *s != expect.seed) {
        return Err(VerifyError::OtherSeed {
            found: other,
            expected: expect.seed,
        });
    }
    Ok(())
}

/// Drops the named columns (e.g. partition columns before writing a part file).
pub fn without_columns(t: &DataFrame, drop: &[&str]) -> DataFrame {
    t.drop_many(drop.iter().copied())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::frame::{frame, values};
    use crate::output::write_parquet;
    use polars::prelude::Column;

    #[test]
    fn values_round_trip_through_paths() {
        for v in [
            "population_mix:0.3",
            "a b/c=d%e",
            "best_evade:2.0",
            "[\"x\"]",
        ] {
            let e = encode_value(&toml::Value::String(v.into()));
            assert!(
                !e.contains('/') && !e.contains('=') && !e.contains(' '),
                "{e}"
            );
            assert_eq!(decode_value(&e), v);
        }
        assert_eq!(encode_value(&toml::Value::Integer(20)), "20");
        assert_eq!(encode_value(&toml::Value::Float(0.5)), "0.5");
    }

    #[test]
    fn partition_columns_come_back_typed_from_the_paths() {
        let root = std::env::temp_dir().join(format!("broth-dataset-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let t = frame(vec![Column::new("letters_placed".into(), [7i64])]).unwrap();
        for (sel, robots, id) in [("fixed:0", 10, "a"), ("population_mix:0.5", 20, "b")] {
            let part = vec![
                (
                    "avoidance.selector".to_string(),
                    encode_value(&toml::Value::String(sel.into())),
                ),
                (
                    "world.robots".to_string(),
                    encode_value(&toml::Value::Integer(robots)),
                ),
            ];
            let path = part_path(&root, Table::Runs, &part, id);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            write_parquet(&t, &path).unwrap();
        }
        let all = read_dataset(&root, Table::Runs).unwrap();
        assert_eq!(
            all.get_column_names(),
            ["avoidance.selector", "world.robots", "letters_placed"]
        );
        assert_eq!(
            values(&all, "avoidance.selector").unwrap(),
            [Value::from("fixed:0"), Value::from("population_mix:0.5")]
        );
        assert_eq!(
            values(&all, "world.robots").unwrap(),
            [Value::I64(10), Value::I64(20)]
        );
        assert_eq!(
            values(&all, "letters_placed").unwrap(),
            [Value::I64(7), Value::I64(7)]
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
