//! The error type of the output layer: every variant names the path and the step that failed.

use std::path::PathBuf;

/// Everything that can go wrong while building, writing or reading output files.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file-system operation failed.
    ///
    /// The cause is part of the message and deliberately not an error
    /// `source`, so that a report of the whole chain states it once.
    #[error("{action} {path}: {cause}")]
    Io {
        /// The file or folder the operation was about.
        path: PathBuf,
        /// What was being done, as a verb phrase ("create temporary file", ...).
        action: &'static str,
        /// The underlying error.
        cause: std::io::Error,
    },

    /// Polars failed to encode or decode a Parquet file.
    #[error("{action} Parquet file {path}: {cause}")]
    Parquet {
        /// The Parquet file.
        path: PathBuf,
        /// What was being done ("write", "read", "build data frame for").
        action: &'static str,
        /// The underlying error (in the message, not a `source`).
        cause: polars::error::PolarsError,
    },

    /// A JSON document could not be encoded or decoded.
    #[error("{action} JSON file {path}: {cause}")]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// What was being done ("encode", "decode").
        action: &'static str,
        /// The underlying error (in the message, not a `source`).
        cause: serde_json::Error,
    },

    /// A Parquet file holds a column of a type tables do not hold.
    #[error("read Parquet file {path}: column `{column}` has unsupported type {dtype}")]
    UnsupportedColumn {
        /// The Parquet file.
        path: PathBuf,
        /// The offending column.
        column: String,
        /// Its polars data type, as text.
        dtype: String,
    },

    /// A Parquet file holds a null, which tables do not hold.
    #[error("read Parquet file {path}: column `{column}` contains nulls")]
    NullValues {
        /// The Parquet file.
        path: PathBuf,
        /// The offending column.
        column: String,
    },

    /// A table is malformed (ragged columns, duplicate names, rows that disagree).
    #[error("invalid table: {0}")]
    Table(String),

    /// The output folder already holds results and `--force` was not given.
    #[error("output folder {dir} already holds results ({found}); pass --force to replace them")]
    ResultsExist {
        /// The output folder.
        dir: PathBuf,
        /// The result files or folders found in it, comma separated.
        found: String,
    },

    /// The output path is a symbolic link to something that does not exist.
    #[error(
        "output path {path} is a symbolic link to {target}, which does not exist; create {target} or remove the link"
    )]
    DanglingLink {
        /// The link.
        path: PathBuf,
        /// Where it points.
        target: PathBuf,
    },

    /// The output path exists but is not a folder.
    #[error("output path {0} exists and is not a folder")]
    NotADirectory(PathBuf),

    /// A file output's path is something other than a regular file (a
    /// folder, a symbolic link, a device, a FIFO, a socket), which writing
    /// would replace.
    #[error(
        "output path {path} is {what}, not a regular file; broth writes a file by replacing it, so give the path of a new or regular file"
    )]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is ("a FIFO", "a symbolic link to x", ...).
        what: String,
    },

    /// Another broth holds the output folder's lock in a way that excludes this command.
    #[error(
        "output folder {dir} is in use by another broth: {holder}; wait until it has finished, or choose another --out"
    )]
    Busy {
        /// The output folder.
        dir: PathBuf,
        /// Who holds it, as its lock file says.
        holder: String,
    },
}

impl OutputError {
    /// Builds an [`OutputError::Io`] for `path`.
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        OutputError::Io {
            path: path.into(),
            action,
            cause: source,
        }
    }
}

/// Why a result file cannot be trusted: it does not read back whole
/// ([`crate::output::dataset::verify_part`]) or does not match its recorded
/// digest ([`crate::output::digest`]). Displays as a phrase that follows the
/// file's path (`… has no recorded digest (…)`).
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The file cannot be opened.
    #[error("cannot be opened: {0}")]
    Open(std::io::Error),
    /// Its Parquet footer does not decode.
    #[error("has no readable footer ({0})")]
    Footer(polars::error::PolarsError),
    /// Its Parquet schema does not decode.
    #[error("has no readable schema ({0})")]
    Schema(polars::error::PolarsError),
    /// An identifying column is missing.
    #[error("has no `{0}` column")]
    NoColumn(&'static str),
    /// The identifying columns do not decode.
    #[error("does not decode ({0})")]
    Decode(polars::error::PolarsError),
    /// The rows decoded are not the rows its footer counts.
    #[error("holds {rows} rows, its footer says {footer}")]
    FooterRows { rows: usize, footer: usize },
    /// Not the number of rows its table calls for.
    #[error("holds {rows} rows, not {expected}")]
    Rows { rows: usize, expected: usize },
    /// An identifying column cannot be read as its type.
    #[error("{0}")]
    Column(polars::error::PolarsError),
    /// `run_id` is not text or `seed` not an unsigned integer.
    #[error("has `run_id` or `seed` of the wrong type")]
    ColumnTypes,
    /// A null run id or seed.
    #[error("has null run ids or seeds")]
    Nulls,
    /// Rows of another run.
    #[error("holds rows of run {found}, not {expected}")]
    OtherRun { found: String, expected: String },
    /// Rows of another seed.
    #[error("holds rows of seed {found}, not {expected}")]
    OtherSeed { found: u64, expected: u64 },
    /// A part without its digest file beside it.
    #[error("has no recorded digest ({} is missing)", sidecar.display())]
    NoDigest {
        /// The digest file that is missing.
        sidecar: PathBuf,
    },
    /// A digest file that cannot be read.
    #[error("its digest {} cannot be read: {cause}", sidecar.display())]
    DigestUnreadable {
        sidecar: PathBuf,
        cause: std::io::Error,
    },
    /// The file's own digest could not be computed.
    #[error("{0}")]
    Digest(OutputError),
    /// The bytes are not those whose digest was recorded.
    #[error(
        "does not match its recorded digest (SHA-256 {actual}, recorded {recorded}): its bytes changed after it was written"
    )]
    Changed { actual: String, recorded: String },
}
