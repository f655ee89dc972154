//! The output folder guard (`--force`), the checks of an `--out` path, and the atomic-write primitive that every writer uses.
//!
//! An atomic write goes to a hidden temporary file in the target's folder
//! (`.<name>.tmp-<host>-<pid>-<n>`), is flushed and fsynced, and is then renamed over
//! the target, so a reader sees either the old file or the complete new one
//! and a crash never leaves a truncated result behind. On any error the
//! temporary file is removed and the target is left untouched.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::OutputError;
use super::table::Table;

/// The run manifest's file name in an output folder.
pub const MANIFEST_FILE: &str = "manifest.json";

/// Checks what `dir` is before anything is written there: a folder, or
/// nothing yet. A symbolic link whose target is missing is named as such
/// (creating the folder through it would fail with a puzzling "File exists").
pub fn check_out_path(dir: &Path) -> Result<(), OutputError> {
    match fs::symlink_metadata(dir) {
        Ok(meta) if meta.file_type().is_symlink() => match fs::metadata(dir) {
            Ok(m) if m.is_dir() => Ok(()),
            Ok(_) => Err(OutputError::NotADirectory(dir.to_path_buf())),
            Err(_) => {
                let target = fs::read_link(dir).unwrap_or_default();
                Err(OutputError::DanglingLink {
                    path: dir.to_path_buf(),
                    target,
                })
            }
        },
        Ok(meta) if !meta.is_dir() => Err(OutputError::NotADirectory(dir.to_path_buf())),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(OutputError::io(dir, "inspect output folder", e)),
    }
}

/// Checks what `path` is before a file is written there: nothing yet, or a
/// regular file. Anything else — a folder, a symbolic link, a device, a
/// FIFO, a socket — is refused ([`OutputError::NotAFile`]): an atomic write
/// renames over it, which would replace the link itself or the device node
/// with a plain file.
pub fn check_out_file(path: &Path) -> Result<(), OutputError> {
    let meta = match fs::symlink_metadata(path) {
        Ok(m) => m,
        // Nothing there; a parent that is not a folder is reported by the write itself.
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(());
        }
        Err(e) => return Err(OutputError::io(path, "inspect output file", e)),
    };
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let what = if t.is_dir() {
        "a folder".to_string()
    } else if t.is_symlink() {
        let target = fs::read_link(path).unwrap_or_default();
        format!("a symbolic link (to {})", target.display())
    } else {
        special_kind(&t).to_string()
    };
    Err(OutputError::NotAFile {
        path: path.to_path_buf(),
        what,
    })
}

/// Names a file type that is neither a regular file, a folder nor a link.
#[cfg(unix)]
fn special_kind(t: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_block_device() {
        "a block device"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn special_kind(_t: &fs::FileType) -> &'static str {
    "a special file"
}

/// Creates `dir` (with its parents) when missing, after [`check_out_path`].
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    check_out_path(dir)?;
    fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, "create output folder", e))
}

/// Removes every result file and folder in `dir` (what [`existing_results`]
/// lists), for a sweep started again with `--force`.
pub fn remove_results(dir: &Path) -> Result<(), OutputError> {
    for name in existing_results(dir) {
        let p = dir.join(name.trim_end_matches('/'));
        let gone = if p.is_dir() {
            fs::remove_dir_all(&p)
        } else {
            fs::remove_file(&p)
        };
        gone.map_err(|e| OutputError::io(&p, "remove", e))?;
    }
    Ok(())
}

/// Creates the folder that will hold `file` (with its parents) when missing.
pub fn create_parent(file: &Path) -> Result<(), OutputError> {
    match file.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, "create folder", e))
        }
        _ => Ok(()),
    }
}

/// Makes sure `dir` exists and may receive results.
///
/// The folder is created (with its parents) when missing. When it already
/// holds results (see [`existing_results`]) and `force` is false this
/// fails with [`OutputError::ResultsExist`].
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), OutputError> {
    ensure_dir(dir)?;
    if force {
        return Ok(());
    }
    let found = existing_results(dir);
    if found.is_empty() {
        Ok(())
    } else {
        Err(OutputError::ResultsExist {
            dir: dir.to_path_buf(),
            found: found.join(", "),
        })
    }
}

/// Lists the result files and folders present in `dir`: the files of one
/// run (each table's `<name>.parquet`, then [`MANIFEST_FILE`]), then the
/// folders of a sweep (`<name>/`), tables in [`Table::ALL`] order.
pub fn existing_results(dir: &Path) -> Vec<String> {
    let files = Table::ALL
        .iter()
        .map(|t| t.file_name())
        .chain([MANIFEST_FILE])
        .filter(|name| dir.join(name).is_file())
        .map(str::to_owned);
    let dirs = Table::ALL
        .iter()
        .filter(|t| dir.join(t.name()).is_dir())
        .map(|t| format!("{t}/"));
    files.chain(dirs).collect()
}

/// This machine's name as it appears in temporary names (letters, digits, `.`, `_`).
pub(crate) fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let raw = fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_default();
        let clean: String = raw
            .trim()
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || *c == '.' || *c == '_')
            .collect();
        if clean.is_empty() {
            "host".to_string()
        } else {
            clean
        }
    })
}

/// The `<host>-<pid>-<n>` tag that makes a temporary name unique across
/// machines sharing a folder, processes and threads.
pub(crate) fn unique_tag() -> String {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{}-{}-{n}", host(), std::process::id())
}

/// The prefix of a staging folder's name.
pub(crate) const STAGING_PREFIX: &str = ".broth-staging-";

/// Whether the hidden entry `name` is what an interrupted writer left
/// behind: a temporary file (`.<name>.tmp-<host>-<pid>-<n>`) or staging
/// folder (`.broth-staging-<host>-<pid>-<n>`) of a process of this machine
/// that no longer runs. Entries of other machines (a folder shared over a
/// cluster) and of live processes are never leftovers.
pub fn is_leftover(name: &str) -> bool {
    if !name.starts_with('.') {
        return false;
    }
    let tag = if let Some(t) = name.strip_prefix(STAGING_PREFIX) {
        t
    } else if let Some((_, t)) = name.rsplit_once(".tmp-") {
        t
    } else {
        return false;
    };
    // <host>-<pid>-<n>, or <pid>-<n> as older versions wrote.
    let mut parts = tag.rsplitn(3, '-');
    let (Some(n), Some(pid)) = (parts.next(), parts.next()) else {
        return false;
    };
    let same_host = parts.next().is_none_or(|h| h == host());
    let (Ok(_), Ok(pid)) = (n.parse::<u64>(), pid.parse::<u32>()) else {
        return false;
    };
    same_host && pid != std::process::id() && !process_alive(pid)
}

/// Whether process `pid` runs on this machine (unknown counts as running).
fn process_alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return true;
    }
    proc.join(pid.to_string()).exists()
}

/// Removes the leftovers of interrupted writes (see [`is_leftover`]) in
/// `dir`, and in its sub-folders when `recursive`; returns how many were
/// removed. Walking keeps only the folders still to visit in memory.
pub fn clean_leftovers(dir: &Path, recursive: bool) -> usize {
    let mut removed = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_leftover(&name) {
                let gone = if is_dir {
                    fs::remove_dir_all(e.path())
                } else {
                    fs::remove_file(e.path())
                };
                removed += usize::from(gone.is_ok());
            } else if recursive && is_dir && !name.starts_with('.') {
                stack.push(e.path());
            }
        }
    }
    removed
}

/// Writes `bytes` to `path` atomically.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    atomic_write_with(path, |w| {
        w.write_all(bytes)
            .map_err(|e| OutputError::io(path, "write temporary file for", e))
    })
}

/// A counter that keeps temporary names distinct between threads of one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Returns the temporary name used while writing `path`.
fn temp_path(path: &Path) -> Result<PathBuf, OutputError> {
    let name = path.file_name().ok_or_else(|| {
        OutputError::io(
            path,
            "choose temporary name for",
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let temp = format!(".{}.tmp-{}", name.to_string_lossy(), unique_tag());
    Ok(path.with_file_name(temp))
}

/// Writes `path` atomically, letting `write` fill the temporary file.
///
/// The closure gets a buffered writer on the temporary file; it is flushed,
/// fsynced and renamed over `path` once the closure succeeds. If anything
/// fails the temporary file is removed and `path` is left as it was.
pub fn atomic_write_with<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
{
    check_out_file(path)?;
    let temp = temp_path(path)?;
    let file =
        File::create_new(&temp).map_err(|e| OutputError::io(&temp, "create temporary file", e))?;
    let result = fill_and_rename(file, &temp, path, write);
    if result.is_err() {
        // The write already failed; a failure to clean up adds nothing useful.
        let _ = fs::remove_file(&temp);
    }
    result
}

/// Runs the body of [`atomic_write_with`] once the temporary file exists.
fn fill_and_rename<F>(file: File, temp: &Path, path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
{
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    let file = writer
        .into_inner()
        .map_err(|e| OutputError::io(temp, "flush temporary file", e.into_error()))?;
    file.sync_all()
        .map_err(|e| OutputError::io(temp, "fsync temporary file", e))?;
    drop(file);
    fs::rename(temp, path).map_err(|e| OutputError::io(path, "rename temporary file onto", e))?;
    sync_parent(path);
    Ok(())
}

/// Fsyncs the folder holding `path` so that the rename itself is durable.
///
/// This is best effort: some platforms and file systems refuse to open or sync
/// a folder, and the data is already safe in the renamed file by then.
pub(crate) fn sync_parent(path: &Path) {
    #[cfg(unix)]
    {
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if let Ok(d) = File::open(parent) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A scratch folder under the system temp dir, removed on drop.
    pub(crate) struct Scratch(pub PathBuf);

    impl Scratch {
        pub(crate) fn new(tag: &str) -> Self {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir =
                std::env::temp_dir().join(format!("broth-output-{tag}-{}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }

        pub(crate) fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            make_writable(&self.0);
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    #[cfg(unix)]
    fn make_writable(dir: &Path) {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(meta) = fs::metadata(dir) {
            let mut p = meta.permissions();
            p.set_mode(0o755);
            let _ = fs::set_permissions(dir, p);
        }
    }

    #[cfg(not(unix))]
    fn make_writable(_dir: &Path) {}

    /// Returns the names of all entries in `dir`, sorted.
    pub(crate) fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let s = Scratch::new("aw");
        let p = s.path().join("a.txt");
        atomic_write(&p, b"one").unwrap();
        atomic_write(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(entries(s.path()), ["a.txt"]);
    }

    #[test]
    fn failed_write_keeps_old_file_and_removes_temp() {
        let s = Scratch::new("awfail");
        let p = s.path().join("a.txt");
        atomic_write(&p, b"old").unwrap();
        let err = atomic_write_with(&p, |w| {
            w.write_all(b"partial").unwrap();
            Err(OutputError::Table("boom".into()))
        })
        .unwrap_err();
        assert!(matches!(err, OutputError::Table(_)));
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(s.path()), ["a.txt"]);
    }

    #[test]
    fn parent_is_a_file() {
        let s = Scratch::new("awparent");
        let f = s.path().join("plain");
        fs::write(&f, b"keep").unwrap();
        let err = atomic_write(&f.join("x.txt"), b"data").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("create temporary file"), "{text}");
        assert!(text.contains("plain"), "{text}");
        assert_eq!(fs::read(&f).unwrap(), b"keep");
        assert_eq!(entries(s.path()), ["plain"]);
    }

    #[test]
    fn rename_onto_folder_fails_cleanly() {
        let s = Scratch::new("awdir");
        let target = s.path().join("taken");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("inner"), b"keep").unwrap();
        let err = atomic_write(&target, b"data").unwrap_err();
        assert!(err.to_string().contains("is a folder"), "{err}");
        assert_eq!(fs::read(target.join("inner")).unwrap(), b"keep");
        assert_eq!(entries(s.path()), ["taken"]);
    }

    #[cfg(unix)]
    #[test]
    fn read_only_folder_keeps_existing_file() {
        use std::os::unix::fs::PermissionsExt;
        let s = Scratch::new("awro");
        let p = s.path().join("a.txt");
        atomic_write(&p, b"old").unwrap();
        let mut perm = fs::metadata(s.path()).unwrap().permissions();
        perm.set_mode(0o555);
        fs::set_permissions(s.path(), perm).unwrap();
        // Root ignores folder permissions, so the check only means something when a probe fails.
        let probe = s.path().join("probe");
        if fs::write(&probe, b"").is_ok() {
            let _ = fs::remove_file(&probe);
            return;
        }
        assert!(atomic_write(&p, b"new").is_err());
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(s.path()), ["a.txt"]);
    }

    #[test]
    fn leftovers_are_only_dead_processes_of_this_machine() {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let me = std::process::id();
        let h = host();
        if !Path::new("/proc/self").exists() {
            assert!(!is_leftover(&format!(".a.parquet.tmp-{h}-{dead}-0")));
            return;
        }
        assert!(is_leftover(&format!(".a.parquet.tmp-{h}-{dead}-0")));
        assert!(is_leftover(&format!(".broth-staging-{h}-{dead}-12")));
        assert!(
            is_leftover(&format!(".part-x.parquet.tmp-{dead}-3")),
            "older names"
        );
        assert!(
            !is_leftover(&format!(".a.parquet.tmp-{h}-{me}-0")),
            "this process"
        );
        assert!(!is_leftover(&format!(".a.parquet.tmp-otherhost-{dead}-0")));
        assert!(
            !is_leftover(&format!("a.parquet.tmp-{h}-{dead}-0")),
            "not hidden"
        );
        assert!(!is_leftover(".hidden-notes"));
        assert!(!is_leftover(&format!(".a.parquet.tmp-{h}-x-0")));
        // Temporary names made here carry this host and process.
        let t = temp_path(Path::new("/x/runs.parquet")).unwrap();
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(&format!(".runs.parquet.tmp-{h}-{me}-")),
            "{name}"
        );
    }

    #[test]
    fn prepare_creates_missing_folder() {
        let s = Scratch::new("prep");
        let d = s.path().join("a/b");
        prepare_out_dir(&d, false).unwrap();
        assert!(d.is_dir());
        // An empty folder, or one holding unrelated files, is fine without --force.
        fs::write(d.join("notes.txt"), b"").unwrap();
        prepare_out_dir(&d, false).unwrap();
    }

    #[test]
    fn force_guard() {
        let s = Scratch::new("force");
        let d = s.path();
        fs::write(d.join("runs.parquet"), b"x").unwrap();
        let err = prepare_out_dir(d, false).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, OutputError::ResultsExist { .. }));
        assert!(text.contains("--force"), "{text}");
        assert!(text.contains("runs.parquet"), "{text}");
        prepare_out_dir(d, true).unwrap();
        assert_eq!(fs::read(d.join("runs.parquet")).unwrap(), b"x");

        let d2 = s.path().join("sweep");
        fs::create_dir_all(d2.join("runs/robots=20")).unwrap();
        let err = prepare_out_dir(&d2, false).unwrap_err();
        assert!(err.to_string().contains("runs/"), "{err}");
        prepare_out_dir(&d2, true).unwrap();
        assert!(d2.join("runs/robots=20").is_dir());

        for name in ["robots.parquet", "manifest.json", "cycles.parquet"] {
            let d3 = s.path().join(format!("only-{name}"));
            fs::create_dir_all(&d3).unwrap();
            fs::write(d3.join(name), b"").unwrap();
            assert!(prepare_out_dir(&d3, false).is_err(), "{name}");
        }
    }

    #[test]
    fn prepare_rejects_a_file() {
        let s = Scratch::new("prepfile");
        let f = s.path().join("f");
        fs::write(&f, b"").unwrap();
        assert!(matches!(
            prepare_out_dir(&f, true),
            Err(OutputError::NotADirectory(_))
        ));
    }
}
