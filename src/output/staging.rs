//! The result set of `broth run --out`: staged in a hidden folder, committed by one rename, moved into place.
//!
//! See [`Staging::commit`] for the order of the steps and why a kill at any
//! moment leaves the old set or (after [`finish_commit`]) the new one.

use std::fs;
use std::path::{Path, PathBuf};

use super::dir::{
    MANIFEST_FILE, STAGING_PREFIX, atomic_write, existing_results, sync_parent, unique_tag,
};
use super::error::OutputError;

/// The hidden folder a complete staged set is renamed to: its rename is the
/// commit point of `broth run --out` (see [`Staging::commit`]).
pub const COMMIT_DIR: &str = ".broth-commit";

/// A result set being written: every file goes into a hidden staging folder
/// inside the output folder, and [`Staging::commit`] swaps the complete set
/// in. Until then the folder's previous results are untouched; if the
/// staging is dropped without a commit (an error), it is removed.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    stage: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates the staging folder in `dir` (which must exist): this is also
    /// the check that `dir` can be written, made before any work is done.
    pub fn begin(dir: &Path) -> Result<Staging, OutputError> {
        let stage = dir.join(format!("{STAGING_PREFIX}{}", unique_tag()));
        fs::create_dir(&stage).map_err(|e| OutputError::io(dir, "write into output folder", e))?;
        let probe = stage.join(".probe");
        atomic_write(&probe, b"")?;
        fs::remove_file(&probe).map_err(|e| OutputError::io(&probe, "remove", e))?;
        Ok(Staging {
            dir: dir.to_path_buf(),
            stage,
            committed: false,
        })
    }

    /// Where the file `name` of the set is written before the commit.
    pub fn path(&self, name: &str) -> PathBuf {
        self.stage.join(name)
    }

    /// Swaps the staged set in; its `manifest.json` (staged last) names its files.
    ///
    /// The commit is one rename: the staging folder becomes [`COMMIT_DIR`].
    /// A kill before it leaves the previous set as it was; after it,
    /// [`finish_commit`] (run here, and by the next broth that opens the
    /// folder) moves the new set into place: the old manifest goes first,
    /// then the old result files the new set lacks, then the new files, and
    /// the new manifest last. So a folder that has a manifest holds exactly
    /// the set it names, and every step can be done again after a kill. The
    /// caller holds the folder's lock exclusively.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let manifest = self.stage.join(MANIFEST_FILE);
        if !manifest.is_file() {
            return Err(OutputError::io(
                &manifest,
                "commit a result set without",
                std::io::Error::new(std::io::ErrorKind::NotFound, "no staged manifest"),
            ));
        }
        finish_commit(&self.dir)?;
        sync_parent(&manifest);
        let commit = self.dir.join(COMMIT_DIR);
        fs::rename(&self.stage, &commit)
            .map_err(|e| OutputError::io(&commit, "commit the new result set as", e))?;
        sync_parent(&commit);
        self.committed = true;
        finish_commit(&self.dir)?;
        Ok(())
    }
}

/// Moves a committed set ([`COMMIT_DIR`]) into place, when there is one
/// (see [`Staging::commit`]); returns whether there was. Whoever calls it
/// holds the folder's lock exclusively, or shared with the gate held (no
/// exclusive holder can then be committing).
pub fn finish_commit(dir: &Path) -> Result<bool, OutputError> {
    apply_commit(dir, usize::MAX)
}

/// [`finish_commit`], stopping (as a kill would) after `steps` changes to the folder.
fn apply_commit(dir: &Path, steps: usize) -> Result<bool, OutputError> {
    let commit = dir.join(COMMIT_DIR);
    if !commit.is_dir() {
        return Ok(false);
    }
    let mut budget = steps;
    let mut step = || {
        budget = budget.saturating_sub(1);
        budget == 0
    };
    let staged_manifest = commit.join(MANIFEST_FILE);
    if staged_manifest.is_file() {
        let m = super::manifest::read_manifest(&commit)?;
        let old = dir.join(MANIFEST_FILE);
        if old.exists() {
            fs::remove_file(&old).map_err(|e| OutputError::io(&old, "remove", e))?;
            if step() {
                return Ok(true);
            }
        }
        for name in existing_results(dir) {
            let name = name.trim_end_matches('/');
            if name == MANIFEST_FILE || m.files.iter().any(|f| f == name) {
                continue;
            }
            let p = dir.join(name);
            let gone = if p.is_dir() {
                fs::remove_dir_all(&p)
            } else {
                fs::remove_file(&p)
            };
            match gone {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(OutputError::io(p, "remove old result", e)),
            }
            if step() {
                return Ok(true);
            }
        }
        for name in m.files.iter().filter(|f| *f != MANIFEST_FILE) {
            let from = commit.join(name);
            if !from.exists() {
                continue;
            }
            let target = dir.join(name);
            fs::rename(&from, &target)
                .map_err(|e| OutputError::io(&target, "move new result into place as", e))?;
            if step() {
                return Ok(true);
            }
        }
        sync_parent(&old);
        fs::rename(&staged_manifest, &old)
            .map_err(|e| OutputError::io(&old, "move new result into place as", e))?;
        sync_parent(&old);
        if step() {
            return Ok(true);
        }
    }
    fs::remove_dir_all(&commit).map_err(|e| OutputError::io(&commit, "remove", e))?;
    Ok(true)
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.stage);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dir::tests::{Scratch, entries};

    /// Stages a set of `files` (name, bytes) with a manifest naming them.
    fn stage(d: &Path, files: &[(&str, &[u8])]) -> Staging {
        let st = Staging::begin(d).unwrap();
        for (name, bytes) in files {
            atomic_write(&st.path(name), bytes).unwrap();
        }
        let mut names: Vec<String> = files.iter().map(|(n, _)| n.to_string()).collect();
        names.push(MANIFEST_FILE.into());
        let m = crate::output::Manifest {
            files: names,
            scenario_name: files[0].0.into(),
            ..Default::default()
        };
        crate::output::write_manifest_at(&st.path(MANIFEST_FILE), &m).unwrap();
        st
    }

    /// The result files of `d` with their bytes, and the manifest's scenario name.
    fn set_of(d: &Path) -> (Vec<(String, Vec<u8>)>, Option<String>) {
        let files = existing_results(d)
            .into_iter()
            .filter(|n| n != MANIFEST_FILE && !n.ends_with('/'))
            .map(|n| (n.clone(), fs::read(d.join(&n)).unwrap()))
            .collect();
        let m = crate::output::read_manifest(d)
            .ok()
            .map(|m| m.scenario_name);
        (files, m)
    }

    #[test]
    fn staging_swaps_the_whole_set_in() {
        let s = Scratch::new("staging");
        let d = s.path();
        fs::write(d.join("notes.txt"), b"mine").unwrap();
        stage(
            d,
            &[("runs.parquet", b"old runs"), ("cycles.parquet", b"old")],
        )
        .commit()
        .unwrap();
        stage(d, &[("runs.parquet", b"new runs")]).commit().unwrap();
        assert_eq!(entries(d), ["manifest.json", "notes.txt", "runs.parquet"]);
        assert_eq!(fs::read(d.join("runs.parquet")).unwrap(), b"new runs");
        // A staging dropped without a commit leaves the folder as it was.
        let st = stage(d, &[("runs.parquet", b"newer")]);
        drop(st);
        assert_eq!(entries(d), ["manifest.json", "notes.txt", "runs.parquet"]);
        assert_eq!(fs::read(d.join("runs.parquet")).unwrap(), b"new runs");
    }

    #[test]
    fn a_commit_cut_short_at_any_step_is_finished_whole() {
        let old: &[(&str, &[u8])] = &[
            ("runs.parquet", b"old runs"),
            ("robots.parquet", b"old robots"),
            ("cycles.parquet", b"old cycles"),
        ];
        let new: &[(&str, &[u8])] = &[("runs.parquet", b"new runs"), ("series.parquet", b"new")];
        let s = Scratch::new("commit-steps");
        let whole = s.path().join("whole");
        fs::create_dir(&whole).unwrap();
        stage(&whole, new).commit().unwrap();
        let expected = set_of(&whole);
        for cut in 1..12 {
            let d = s.path().join(format!("cut{cut}"));
            fs::create_dir(&d).unwrap();
            stage(&d, old).commit().unwrap();
            let mut st = stage(&d, new);
            fs::rename(&st.stage, d.join(COMMIT_DIR)).unwrap();
            st.committed = true;
            apply_commit(&d, cut).unwrap();
            // Whatever the folder shows now, a manifest vouches only for the whole new set.
            let (files, m) = set_of(&d);
            if m.is_some() {
                assert_eq!((files, m), expected, "cut after {cut} steps");
            }
            assert!(finish_commit(&d).unwrap() || cut > 6, "cut {cut}");
            assert_eq!(set_of(&d), expected, "cut after {cut} steps, finished");
            assert!(!d.join(COMMIT_DIR).exists());
        }
    }

    #[cfg(unix)]
    #[test]
    fn special_files_and_links_are_not_replaced() {
        let s = Scratch::new("special");
        let d = s.path();
        let fifo = d.join("fifo");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        fs::write(d.join("real"), b"keep").unwrap();
        let link = d.join("link");
        std::os::unix::fs::symlink(d.join("real"), &link).unwrap();
        for (p, what) in [(&fifo, "a FIFO"), (&link, "a symbolic link")] {
            let err = atomic_write(p, b"data").unwrap_err();
            assert!(err.to_string().contains(what), "{err}");
        }
        use std::os::unix::fs::FileTypeExt;
        assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(d.join("real")).unwrap(), b"keep");
        assert_eq!(entries(d), ["fifo", "link", "real"]);
    }
}
