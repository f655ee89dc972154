//! The error type of sweeps: refusals of a folder (bad input) apart from failures while running.

use crate::output::{MANIFEST_FILE, OutputError};
use crate::scenario::ScenarioErrors;
use std::path::PathBuf;

/// Everything that can stop a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The folder cannot take this sweep (it holds another plan, a single
    /// run, parts with other options, ...): bad input, exit status 2.
    #[error("{0}")]
    Refused(String),

    /// A run of the plan does not resolve into a valid scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioErrors),

    /// A run's arena cannot be built from its scenario (its robots do not
    /// fit): bad input, exit status 2.
    #[error("run {run_id} (seed {seed}): {message}")]
    Environment {
        run_id: String,
        seed: u64,
        message: String,
    },

    /// A run's threads (`--threads-per-run`) could not be started.
    #[error("starting a run's threads: {0}")]
    Threads(String),

    /// The `series` table was asked for without its bin width.
    #[error("the series table needs its bin width (--series SECONDS)")]
    SeriesWidth,

    /// Writing a run's tables, or making or clearing the sweep's folders, failed.
    #[error(transparent)]
    Output(#[from] OutputError),

    /// The folder's manifest could not be written at the end of the sweep.
    #[error("writing manifest.json: {0}")]
    Manifest(OutputError),

    /// The sweep was told to stop ([`super::run_prepared_until`]) before
    /// its shard was done.
    #[error(
        "stopped: {ran} runs finished in this invocation and {skipped} were finished before, of {total} in the shard; run the same sweep again to go on"
    )]
    Stopped {
        ran: usize,
        skipped: usize,
        total: usize,
    },
}

impl SweepError {
    /// Whether the sweep was refused for bad input (exit status 2) rather than failing.
    pub fn is_refused(&self) -> bool {
        matches!(
            self,
            SweepError::Refused(_) | SweepError::Environment { .. }
        )
    }
}

/// Why a sweep folder's plan, or where its runs stand, cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// No manifest and no results.
    #[error("{} holds no results (no {MANIFEST_FILE})", dir.display())]
    Empty { dir: PathBuf },
    /// Results but no manifest to say what they are.
    #[error(
        "{} holds results ({}) but no {MANIFEST_FILE}: a write was cut short or the files were put there by hand, so what they are is unknown",
        dir.display(),
        found.join(", ")
    )]
    NoManifest {
        dir: PathBuf,
        /// The result files and folders found.
        found: Vec<String>,
    },
    /// The manifest cannot be read.
    #[error("{0}")]
    Manifest(OutputError),
    /// The folder holds the results of `broth run --out`.
    #[error("{} holds a single run (broth run --out), not a sweep", dir.display())]
    SingleRun { dir: PathBuf },
    /// The manifest records a kind broth does not know.
    #[error("{} is not a sweep folder (its manifest says kind \"{kind}\")", dir.display())]
    OtherKind { dir: PathBuf, kind: String },
    /// The manifest records no kind.
    #[error("{} is not a sweep folder (its manifest records no kind)", dir.display())]
    NoKind { dir: PathBuf },
    /// The scenario the manifest records does not load.
    #[error("its scenario does not load: {0}")]
    Scenario(ScenarioErrors),
    /// The recorded scenario loads but its plan, or one of its runs, does not resolve.
    #[error("{0}")]
    Plan(ScenarioErrors),
    /// The folder's `runs` parts cannot be listed.
    #[error("{0}")]
    Parts(OutputError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_what_failed_and_refusals_are_told_apart() {
        let io = SweepError::from(OutputError::io(
            "/sweep/runs",
            "remove",
            std::io::Error::from_raw_os_error(13),
        ));
        assert!(
            io.to_string()
                .contains("remove /sweep/runs: Permission denied"),
            "{io}"
        );
        assert_eq!(
            SweepError::SeriesWidth.to_string(),
            "the series table needs its bin width (--series SECONDS)"
        );
        assert!(SweepError::Refused("another plan".into()).is_refused());
        assert!(!io.is_refused() && !SweepError::SeriesWidth.is_refused());
    }
}
