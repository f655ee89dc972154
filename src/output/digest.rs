//! SHA-256 digests of result files: recorded when a file is written, checked before it is trusted.
//!
//! A run folder's `manifest.json` lists the digest of every file of its set
//! (`digests`); a sweep part `part-<run_id>.parquet` has its digest beside
//! it in `.part-<run_id>.parquet.sha256`, in `sha256sum`'s format (so
//! `sha256sum -c` checks it too). A digest catches what reading a Parquet
//! footer cannot: bytes changed inside the data pages.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::dir::atomic_write;
use super::error::{OutputError, VerifyError};

/// The hex SHA-256 of the file at `path`, read in pieces.
pub fn file_digest(path: &Path) -> Result<String, OutputError> {
    let mut file = File::open(path).map_err(|e| OutputError::io(path, "open for its digest", e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file
            .read(&mut buf)
            .map_err(|e| OutputError::io(path, "read for its digest", e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

/// Lower-case hex of `bytes`.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The digest file beside the part `part`: `.<name>.sha256`.
pub fn sidecar_path(part: &Path) -> PathBuf {
    let name = part
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    part.with_file_name(format!(".{name}.sha256"))
}

/// Records the digest of the part `part` beside it (atomically), and returns it.
pub fn write_sidecar(part: &Path) -> Result<String, OutputError> {
    let digest = file_digest(part)?;
    let name = part
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    atomic_write(
        &sidecar_path(part),
        format!("{digest}  {name}\n").as_bytes(),
    )?;
    Ok(digest)
}

/// Checks the part `part` against the digest recorded beside it; says why not.
pub fn check_sidecar(part: &Path) -> Result<(), VerifyError> {
    let side = sidecar_path(part);
    let text = match std::fs::read_to_string(&side) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(VerifyError::NoDigest { sidecar: side });
        }
        Err(cause) => {
            return Err(VerifyError::DigestUnreadable {
                sidecar: side,
                cause,
            });
        }
    };
    let recorded = text.split_whitespace().next().unwrap_or_default();
    check_digest(part, recorded)
}

/// Checks the file `path` against the hex digest `recorded`; says why not.
pub fn check_digest(path: &Path, recorded: &str) -> Result<(), VerifyError> {
    let actual = file_digest(path).map_err(VerifyError::Digest)?;
    if actual == recorded {
        Ok(())
    } else {
        Err(VerifyError::Changed {
            actual,
            recorded: recorded.to_string(),
        })
    }
}

/// Checks a run folder's set against its manifest `m`: every file it names
/// is there and matches its recorded digest. Returns what is wrong, one
/// line per file (empty when the set is whole).
pub fn check_set(dir: &Path, m: &super::Manifest) -> Vec<String> {
    let mut wrong = Vec::new();
    for name in m.files.iter().filter(|f| *f != super::MANIFEST_FILE) {
        let path = dir.join(name);
        if !path.is_file() {
            wrong.push(format!("{} is missing", path.display()));
            continue;
        }
        match m.digests.get(name) {
            Some(d) => {
                if let Err(why) = check_digest(&path, d) {
                    wrong.push(format!("{} {why}", path.display()));
                }
            }
            None => wrong.push(format!(
                "{} has no digest in {}",
                path.display(),
                super::MANIFEST_FILE
            )),
        }
    }
    wrong
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dir::tests::Scratch;

    #[test]
    fn a_changed_byte_is_caught() {
        let s = Scratch::new("digest");
        let p = s.path().join("part-x.parquet");
        std::fs::write(&p, b"hello world").unwrap();
        assert_eq!(
            file_digest(&p).unwrap(),
            "b94d27b9934d3e08a52e52d7da7dabfac484efe37a5380ee9088f7ace2efcde9"
        );
        assert!(matches!(
            check_sidecar(&p),
            Err(VerifyError::NoDigest { .. })
        ));
        write_sidecar(&p).unwrap();
        let side = std::fs::read_to_string(sidecar_path(&p)).unwrap();
        assert!(side.ends_with("  part-x.parquet\n"), "{side}");
        check_sidecar(&p).unwrap();
        std::fs::write(&p, b"hello World").unwrap();
        let e = check_sidecar(&p).unwrap_err();
        assert!(e.to_string().contains("bytes changed"), "{e}");
    }
}
