//! The `manifest.json` of an output folder and the RFC 3339 timestamps it carries.
//!
//! Timestamps are formatted from [`SystemTime`] with `chrono`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use super::dir::atomic_write;
use super::error::OutputError;

/// The file name of the manifest inside an output folder.
pub use super::dir::MANIFEST_FILE;

/// What produced an output folder: program version, scenario, seeds and timing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The broth version that wrote the folder (`CARGO_PKG_VERSION`).
    pub broth_version: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario's content hash, as recorded in the `runs` table.
    pub scenario_hash: String,
    /// The scenario file's full text, so the folder is self-describing.
    pub scenario_toml: String,
    /// Every seed run into this folder (a sweep of more than 1000 counted
    /// seeds leaves this empty; its `extra.plan.seeds` holds the count).
    pub seeds: Vec<u64>,
    /// When the run or sweep started, RFC 3339 in UTC.
    pub started: String,
    /// When the run or sweep finished, RFC 3339 in UTC.
    pub finished: String,
    /// The result files written, relative to the folder.
    pub files: Vec<String>,
    /// The hex SHA-256 of each file of a run's set but the manifest
    /// (`output::digest`); empty for a sweep, whose parts have theirs beside them.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub digests: BTreeMap<String, String>,
    /// Anything else worth recording (sweep axes, command line, ...).
    #[serde(default)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// What an output folder holds, as its manifest records it (in `extra`,
/// under [`KIND_KEY`]: `"run"` or `"sweep"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FolderKind {
    /// The result set of one `broth run --out`.
    Run,
    /// The hive datasets of a sweep.
    Sweep,
}

/// The key of [`Manifest::extra`] that records the [`FolderKind`].
pub const KIND_KEY: &str = "kind";

impl From<FolderKind> for serde_json::Value {
    fn from(kind: FolderKind) -> serde_json::Value {
        match kind {
            FolderKind::Run => "run".into(),
            FolderKind::Sweep => "sweep".into(),
        }
    }
}

impl Manifest {
    /// The kind of folder the manifest records, when it records one broth
    /// knows (the raw value is `extra[KIND_KEY]`).
    pub fn kind(&self) -> Option<FolderKind> {
        self.extra
            .get(KIND_KEY)
            .and_then(|v| FolderKind::deserialize(v).ok())
    }
}

/// Returns the manifest path inside `dir`.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join(MANIFEST_FILE)
}

/// Writes `manifest` as pretty JSON to `dir/manifest.json`, atomically.
pub fn write_manifest(dir: &Path, manifest: &Manifest) -> Result<(), OutputError> {
    write_manifest_at(&manifest_path(dir), manifest)
}

/// Writes `manifest` as pretty JSON to the file `path`, atomically.
pub fn write_manifest_at(path: &Path, manifest: &Manifest) -> Result<(), OutputError> {
    let path = path.to_path_buf();
    let mut bytes = serde_json::to_vec_pretty(manifest).map_err(|source| OutputError::Json {
        path: path.clone(),
        action: "encode",
        cause: source,
    })?;
    bytes.push(b'\n');
    atomic_write(&path, &bytes)
}

/// Reads `dir/manifest.json`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, OutputError> {
    let path = manifest_path(dir);
    let bytes = std::fs::read(&path).map_err(|e| OutputError::io(&path, "read manifest", e))?;
    serde_json::from_slice(&bytes).map_err(|source| OutputError::Json {
        path,
        action: "decode",
        cause: source,
    })
}

/// Returns the current time as RFC 3339 in UTC, to the second (`2024-03-01T12:00:00Z`).
pub fn now_rfc3339() -> String {
    rfc3339_from_system_time(SystemTime::now())
}

/// Formats `t` as RFC 3339 in UTC, truncated to the second (floored before the epoch).
pub fn rfc3339_from_system_time(t: SystemTime) -> String {
    let secs = match t.duration_since(UNIX_EPOCH) {
        Ok(d) => d.as_secs() as i64,
        Err(e) => {
            let d = e.duration();
            -(d.as_secs() as i64) - i64::from(d.subsec_nanos() > 0)
        }
    };
    rfc3339_from_unix(secs)
}

/// Formats seconds since the Unix epoch as RFC 3339 in UTC.
pub fn rfc3339_from_unix(secs: i64) -> String {
    chrono::DateTime::from_timestamp(secs, 0)
        .map(|t| t.format("%Y-%m-%dT%H:%M:%SZ").to_string())
        .unwrap_or_else(|| format!("@{secs}"))
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::output::dir::tests::{Scratch, entries};

    #[test]
    fn known_epochs() {
        assert_eq!(rfc3339_from_unix(0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339_from_unix(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339_from_unix(951_868_799), "2000-02-29T23:59:59Z");
        assert_eq!(rfc3339_from_unix(1_000_000_000), "2001-09-09T01:46:40Z");
        assert_eq!(rfc3339_from_unix(1_234_567_890), "2009-02-13T23:31:30Z");
        assert_eq!(rfc3339_from_unix(1_709_164_800), "2024-02-29T00:00:00Z");
        assert_eq!(rfc3339_from_unix(2_147_483_647), "2038-01-19T03:14:07Z");
        assert_eq!(rfc3339_from_unix(4_102_444_800), "2100-01-01T00:00:00Z");
        assert_eq!(rfc3339_from_unix(-1), "1969-12-31T23:59:59Z");
        assert_eq!(rfc3339_from_unix(-86_400 * 365), "1969-01-01T00:00:00Z");
    }

    #[test]
    fn system_time_conversion() {
        let t = UNIX_EPOCH + Duration::new(1_234_567_890, 999_999_999);
        assert_eq!(rfc3339_from_system_time(t), "2009-02-13T23:31:30Z");
        let before = UNIX_EPOCH - Duration::from_millis(1);
        assert_eq!(rfc3339_from_system_time(before), "1969-12-31T23:59:59Z");
        let now = now_rfc3339();
        assert_eq!(now.len(), 20, "{now}");
        assert!(now.ends_with('Z') && now.as_bytes()[10] == b'T', "{now}");
    }

    #[test]
    fn manifest_round_trip() {
        let s = Scratch::new("manifest");
        let mut extra = serde_json::Map::new();
        extra.insert("sweep".into(), serde_json::json!({"robots": [10, 20]}));
        let m = Manifest {
            broth_version: env!("CARGO_PKG_VERSION").into(),
            scenario_name: "small".into(),
            scenario_hash: "abc123".into(),
            scenario_toml: "[world]\nrows = 3\n".into(),
            seeds: vec![1, 2, u64::MAX],
            started: rfc3339_from_unix(0),
            finished: rfc3339_from_unix(60),
            files: vec!["runs.parquet".into(), "robots.parquet".into()],
            digests: [("runs.parquet".to_string(), "ab".repeat(32))].into(),
            extra,
        };
        write_manifest(s.path(), &m).unwrap();
        write_manifest(s.path(), &m).unwrap();
        assert_eq!(read_manifest(s.path()).unwrap(), m);
        assert_eq!(entries(s.path()), [MANIFEST_FILE]);
        let text = std::fs::read_to_string(manifest_path(s.path())).unwrap();
        assert!(text.contains("\n  \"scenario_name\": \"small\""), "{text}");
        assert!(text.ends_with("}\n"));
    }

    #[test]
    fn kinds_are_their_lowercase_names() {
        let mut m = Manifest::default();
        assert_eq!(m.kind(), None);
        for (kind, text) in [(FolderKind::Run, "run"), (FolderKind::Sweep, "sweep")] {
            assert_eq!(serde_json::Value::from(kind), text);
            assert_eq!(serde_json::to_value(kind).unwrap(), text);
            m.extra.insert(KIND_KEY.into(), kind.into());
            assert_eq!(m.kind(), Some(kind));
        }
        m.extra.insert(KIND_KEY.into(), "Sweep".into());
        assert_eq!(m.kind(), None);
    }

    #[test]
    fn manifest_into_missing_folder_fails() {
        let s = Scratch::new("manifestmissing");
        let err = write_manifest(&s.path().join("nope"), &Manifest::default()).unwrap_err();
        assert!(err.to_string().contains("nope"), "{err}");
        assert!(read_manifest(s.path()).is_err());
    }
}
