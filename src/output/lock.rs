//! Advisory locks on an output folder: who may write into it at the same time.
//!
//! Two hidden files in the folder carry `flock(2)` locks (std's
//! [`File::try_lock`] family):
//!
//! * [`LOCK_FILE`] (`.broth-lock`) is held for the whole command by every
//!   writer: exclusively by `broth run --out` and by a sweep with `--force`,
//!   shared by sweeps. So sweeps of one plan (a Slurm array's tasks) write
//!   side by side, while a run, a `--force`, or a second run is refused at
//!   once while anything else writes there.
//! * [`GATE_FILE`] (`.broth-gate`) is held exclusively, for milliseconds, by
//!   whoever is deciding what the folder is: taking the folder lock, reading
//!   and writing the manifest, finishing an interrupted commit. Deciding one
//!   at a time is what makes two sweeps with different plans started at the
//!   same moment see each other: the second reads the manifest the first
//!   wrote and is refused.
//!
//! The folder lock is only ever taken or changed while the gate is held, so
//! turning an exclusive lock into a shared one (not atomic in `flock`) can
//! never let a third process in between. While the gate is held, the
//! holder of the folder lock keeps a line in the lock file saying who it is
//! (command, host, process, start), which a refused command quotes. Locks
//! go with the process: a killed writer leaves no lock behind.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::error::OutputError;
use super::manifest::now_rfc3339;
use super::staging::{COMMIT_DIR, finish_commit};

/// The folder lock's file name (see the module doc).
pub const LOCK_FILE: &str = ".broth-lock";

/// The gate's file name (see the module doc).
pub const GATE_FILE: &str = ".broth-gate";

/// How a writer holds the folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// Alone: `broth run --out`, a sweep with `--force`.
    Exclusive,
    /// Beside other sweeps of the same plan.
    Shared,
}

/// Opens (creating it when missing) the lock file `name` in `dir`.
fn open_lock(dir: &Path, name: &str) -> Result<File, OutputError> {
    let path = dir.join(name);
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| OutputError::io(&path, "open lock file", e))
}

/// The gate of an output folder, held exclusively while deciding what the
/// folder is (see the module doc); released when dropped.
#[derive(Debug)]
pub struct Gate {
    dir: PathBuf,
    _file: File,
}

impl Gate {
    /// Waits for the gate of `dir` (which must exist) and holds it. Holders
    /// keep it for milliseconds, so the wait is short.
    pub fn enter(dir: &Path) -> Result<Gate, OutputError> {
        let file = open_lock(dir, GATE_FILE)?;
        file.lock()
            .map_err(|e| OutputError::io(dir.join(GATE_FILE), "lock", e))?;
        Ok(Gate {
            dir: dir.to_path_buf(),
            _file: file,
        })
    }

    /// Takes the folder lock as `hold`, without waiting: a folder already
    /// held in a way that excludes it is [`OutputError::Busy`], naming the
    /// holder. `who` says what this command is, for those refused later.
    pub fn lock(&self, hold: Hold, who: &str) -> Result<FolderLock, OutputError> {
        let mut file = open_lock(&self.dir, LOCK_FILE)?;
        let path = self.dir.join(LOCK_FILE);
        let tried = match hold {
            Hold::Exclusive => file.try_lock(),
            Hold::Shared => file.try_lock_shared(),
        };
        match tried {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(OutputError::Busy {
                    dir: self.dir.clone(),
                    holder: if holder.is_empty() {
                        "another broth".to_string()
                    } else {
                        holder.to_string()
                    },
                });
            }
            Err(TryLockError::Error(e)) => return Err(OutputError::io(&path, "lock", e)),
        }
        write_holder(&mut file, who);
        Ok(FolderLock {
            dir: self.dir.clone(),
            file,
            hold,
        })
    }

    /// Turns an exclusive folder lock into a shared one, for a sweep that
    /// started over with `--force` and now writes beside others.
    pub fn share(&self, lock: &mut FolderLock, who: &str) -> Result<(), OutputError> {
        let path = self.dir.join(LOCK_FILE);
        lock.file
            .lock_shared()
            .map_err(|e| OutputError::io(&path, "lock", e))?;
        lock.hold = Hold::Shared;
        write_holder(&mut lock.file, who);
        Ok(())
    }
}

/// Replaces the lock file's text with `who`. This is only for the message
/// of a command refused later, so a failure (a full disk) is let go.
fn write_holder(file: &mut File, who: &str) {
    let _ = file
        .set_len(0)
        .and_then(|()| file.seek(SeekFrom::Start(0)))
        .and_then(|_| file.write_all(format!("{who}\n").as_bytes()));
}

/// The folder lock, held until dropped (or the process ends).
#[derive(Debug)]
pub struct FolderLock {
    dir: PathBuf,
    file: File,
    hold: Hold,
}

impl FolderLock {
    /// How the folder is held.
    pub fn hold(&self) -> Hold {
        self.hold
    }

    /// The folder it locks.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// For readers: finishes a commit of `broth run --out` that a killed writer
/// left half done ([`finish_commit`]), so that what is read is one
/// whole set. A writer committing right now is waited for (a commit takes
/// milliseconds); returns whether a commit was finished here.
pub fn settle(dir: &Path) -> Result<bool, OutputError> {
    let pending = || dir.join(COMMIT_DIR).is_dir();
    if !pending() {
        return Ok(false);
    }
    let who = holder_text("broth, finishing an interrupted commit");
    for _ in 0..200 {
        let gate = Gate::enter(dir)?;
        match gate.lock(Hold::Exclusive, &who) {
            Ok(_lock) => return finish_commit(dir),
            Err(OutputError::Busy { .. }) => {}
            Err(e) => return Err(e),
        }
        drop(gate);
        if !pending() {
            return Ok(false);
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    Err(OutputError::Busy {
        dir: dir.to_path_buf(),
        holder: "a writer that has been committing its results for 10 s".to_string(),
    })
}

/// The text a holder leaves in the lock file: what it is, where and since when.
pub fn holder_text(what: &str) -> String {
    format!(
        "{what} (process {} on {}, since {})",
        std::process::id(),
        super::dir::host(),
        now_rfc3339()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dir::tests::Scratch;

    #[test]
    fn exclusive_excludes_and_shared_shares() {
        let s = Scratch::new("lock");
        let d = s.path();
        let gate = Gate::enter(d).unwrap();
        let a = gate.lock(Hold::Shared, "sweep a").unwrap();
        let b = gate.lock(Hold::Shared, "sweep b").unwrap();
        let err = gate.lock(Hold::Exclusive, "run").unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, OutputError::Busy { .. }), "{text}");
        assert!(text.contains("sweep b"), "the holder is named: {text}");
        drop((a, b));
        let mut x = gate.lock(Hold::Exclusive, "run x").unwrap();
        assert_eq!(x.hold(), Hold::Exclusive);
        let err = gate.lock(Hold::Shared, "sweep").unwrap_err();
        assert!(err.to_string().contains("run x"), "{err}");
        gate.share(&mut x, "sweep x").unwrap();
        assert_eq!(x.hold(), Hold::Shared);
        let c = gate.lock(Hold::Shared, "sweep c").unwrap();
        drop((x, c));
        gate.lock(Hold::Exclusive, "run y").unwrap();
    }
}
