//! The output layer: in-memory tables, Parquet files and the manifest; the only layer that writes files.
//!
//! A run's tables, named by the closed enum [`Table`], are polars
//! [`DataFrame`]s built column-wise from the collector (`tables.rs`,
//! helpers in `frame.rs`); [`write_parquet`] and
//! [`write_manifest`] serialise them atomically into an output folder that
//! [`prepare_out_dir`] has checked first; a run's whole result set is
//! staged and swapped in with [`Staging`].

pub mod dataset;
pub mod digest;
pub mod dir;
pub mod error;
pub mod frame;
pub mod lock;
pub mod manifest;
pub mod parquet;
pub mod staging;
pub mod table;
pub mod tables;

pub use crate::metrics::Value;
pub use dir::{
    atomic_write, atomic_write_with, check_out_file, check_out_path, clean_leftovers,
    create_parent, ensure_dir, existing_results, is_leftover, prepare_out_dir, remove_results,
};
pub use error::{OutputError, VerifyError};
pub use frame::{first_difference, identical};
pub use lock::{FolderLock, GATE_FILE, Gate, Hold, LOCK_FILE, holder_text, settle};
pub use manifest::{
    FolderKind, KIND_KEY, MANIFEST_FILE, Manifest, manifest_path, now_rfc3339, read_manifest,
    rfc3339_from_system_time, rfc3339_from_unix, write_manifest, write_manifest_at,
};
pub use parquet::{COMPRESSION, read_parquet, write_parquet};
pub use polars::prelude::DataFrame;
pub use staging::{COMMIT_DIR, Staging, finish_commit};
pub use table::{Table, UnknownTable};
pub use tables::{RunTables, VERSION, run_row, run_tables};
