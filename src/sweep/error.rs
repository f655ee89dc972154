//! The error type of sweeps: refusals of a folder (bad input) apart from failures while running.

use crate::output::OutputError;
use crate::scenario::ScenarioErrors;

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
