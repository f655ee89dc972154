//! Parquet files of broth's tables: the only place that encodes and decodes them.
//!
//! Files are written atomically through [`atomic_write_with`] with Zstd
//! compression, and read back into a [`DataFrame`] with exactly the column
//! types that were written (f64, i64, u64, bool, string; see
//! [`check_columns`]).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use polars::prelude::{DataFrame, ParquetCompression, ParquetReader, ParquetWriter, SerReader};

use super::dir::atomic_write_with;
use super::error::OutputError;
use super::frame::check_columns;

/// The compression used for every Parquet file broth writes.
pub const COMPRESSION: ParquetCompression = ParquetCompression::Zstd(None);

/// Writes `table` to the Parquet file `path`, atomically.
///
/// The file appears under its final name only once it is complete and
/// fsynced; on failure an existing file at `path` is left untouched.
pub fn write_parquet(table: &DataFrame, path: &Path) -> Result<(), OutputError> {
    check_columns(table, path).map_err(|e| {
        OutputError::Table(match e {
            OutputError::UnsupportedColumn { column, dtype, .. } => {
                format!("column `{column}` has unsupported type {dtype}")
            }
            OutputError::NullValues { column, .. } => format!("column `{column}` contains nulls"),
            other => other.to_string(),
        })
    })?;
    let mut df = table.clone();
    atomic_write_with(path, |w| {
        let mut rec = Recording {
            inner: w,
            error: None,
        };
        let written = ParquetWriter::new(&mut rec)
            .with_compression(COMPRESSION)
            .finish(&mut df)
            .map(|_| ());
        written.map_err(|source| match rec.error.take() {
            // The encoder reports a failed write as a damaged stream
            // ("Invalid thrift: transport error"); the OS's reason is the news.
            Some(io) => OutputError::io(path, "write", io),
            None => OutputError::Parquet {
                path: path.to_path_buf(),
                action: "write",
                cause: source,
            },
        })
    })
}

/// A writer that keeps the first I/O error it passed on, so that a failed
/// write is reported with its OS cause (a full disk, say).
struct Recording<'a, W: Write> {
    inner: &'a mut W,
    error: Option<std::io::Error>,
}

impl<W: Write> Write for Recording<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| self.keep(e))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| self.keep(e))
    }
}

impl<W: Write> Recording<'_, W> {
    fn keep(&mut self, e: &std::io::Error) {
        if self.error.is_none() {
            let raw = e.raw_os_error();
            self.error = Some(match raw {
                Some(code) => std::io::Error::from_raw_os_error(code),
                None => std::io::Error::new(e.kind(), e.to_string()),
            });
        }
    }
}

/// Reads the Parquet file `path` into a table.
///
/// Only the column types that [`write_parquet`] produces are accepted, and
/// nulls are refused, so a written table reads back equal to itself.
pub fn read_parquet(path: &Path) -> Result<DataFrame, OutputError> {
    let file = File::open(path).map_err(|e| OutputError::io(path, "open Parquet file", e))?;
    let df = ParquetReader::new(file)
        .finish()
        .map_err(|source| OutputError::Parquet {
            path: path.to_path_buf(),
            action: "read",
            cause: source,
        })?;
    check_columns(&df, path)?;
    Ok(df)
}

#[cfg(test)]
mod tests {
    use std::fs;

    use polars::prelude::{Column, DataType};

    use super::*;
    use crate::output::dir::tests::{Scratch, entries};
    use crate::output::frame::{frame, identical};

    fn sample() -> DataFrame {
        frame(vec![
            Column::new(
                "f".into(),
                [1.5, f64::NAN, -0.0, f64::INFINITY, f64::MIN_POSITIVE],
            ),
            Column::new("i".into(), [i64::MIN, -1, 0, 1, i64::MAX]),
            Column::new("u".into(), [0, 1, 2, u64::MAX - 1, u64::MAX]),
            Column::new("b".into(), [true, false, true, true, false]),
            Column::new("s".into(), ["", "plain", "ünïcødé ✓", "", "a,b\"c"]),
        ])
        .unwrap()
    }

    #[test]
    fn round_trip_is_exact() {
        let s = Scratch::new("pq");
        let p = s.path().join("runs.parquet");
        let t = sample();
        write_parquet(&t, &p).unwrap();
        let back = read_parquet(&p).unwrap();
        assert!(identical(&back, &t), "{back:?}");
        let nan = back.column("f").unwrap().f64().unwrap().get(1).unwrap();
        assert_eq!(nan.to_bits(), f64::NAN.to_bits());
        assert_eq!(entries(s.path()), ["runs.parquet"]);
    }

    #[test]
    fn zero_row_table_round_trips() {
        let s = Scratch::new("pq0");
        let p = s.path().join("cycles.parquet");
        let t = sample().head(Some(0));
        write_parquet(&t, &p).unwrap();
        let back = read_parquet(&p).unwrap();
        assert_eq!(back.height(), 0);
        assert!(identical(&back, &t));
    }

    #[test]
    fn zero_column_table_round_trips() {
        let s = Scratch::new("pqnocols");
        let p = s.path().join("empty.parquet");
        write_parquet(&DataFrame::empty(), &p).unwrap();
        assert!(identical(&read_parquet(&p).unwrap(), &DataFrame::empty()));
    }

    #[test]
    fn overwrite_replaces_file() {
        let s = Scratch::new("pqover");
        let p = s.path().join("robots.parquet");
        write_parquet(&sample(), &p).unwrap();
        let small = frame(vec![Column::new("x".into(), [7i64])]).unwrap();
        write_parquet(&small, &p).unwrap();
        assert!(identical(&read_parquet(&p).unwrap(), &small));
        assert_eq!(entries(s.path()), ["robots.parquet"]);
    }

    #[test]
    fn unsupported_table_leaves_existing_file() {
        let s = Scratch::new("pqbad");
        let p = s.path().join("runs.parquet");
        write_parquet(&sample(), &p).unwrap();
        let before = fs::read(&p).unwrap();
        let narrow = frame(vec![
            Column::new("a".into(), [1i64, 2])
                .cast(&DataType::Int32)
                .unwrap(),
        ])
        .unwrap();
        let err = write_parquet(&narrow, &p).unwrap_err();
        assert!(
            err.to_string()
                .contains("column `a` has unsupported type i32"),
            "{err}"
        );
        assert_eq!(fs::read(&p).unwrap(), before);
        assert_eq!(entries(s.path()), ["runs.parquet"]);
    }

    #[test]
    fn parent_is_a_file_fails() {
        let s = Scratch::new("pqparent");
        let f = s.path().join("file");
        fs::write(&f, b"keep").unwrap();
        let err = write_parquet(&sample(), &f.join("runs.parquet")).unwrap_err();
        assert!(err.to_string().contains("file"), "{err}");
        assert_eq!(fs::read(&f).unwrap(), b"keep");
    }

    #[test]
    fn reading_garbage_names_the_file() {
        let s = Scratch::new("pqgarbage");
        let p = s.path().join("bad.parquet");
        fs::write(&p, b"not parquet").unwrap();
        let err = read_parquet(&p).unwrap_err();
        assert!(err.to_string().contains("bad.parquet"), "{err}");
        let missing = read_parquet(&s.path().join("missing.parquet")).unwrap_err();
        assert!(missing.to_string().contains("missing.parquet"), "{missing}");
    }
}
