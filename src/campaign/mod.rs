//! Campaigns: many sessions as one experiment, run anywhere and scored together.
//!
//! - [`spec`]: a TOML spec expands into trials (robots × scene perturbations × glove
//!   conditions × ball places, or recorded sessions × perturbations: the same recorded glove
//!   input re-run against varied physics).
//! - [`trial`]: one trial, as plain data, and what it gave; a trial is deterministic on one
//!   machine (the physics is bit-exact there), and its result carries a digest of the final
//!   state to check that.
//! - [`run`]: one shard of a manifest over the machine's cores, one JSON line per finished
//!   trial, resumable (a rerun skips what is written) and never losing a written result when
//!   killed: each line is written whole and synced before the next trial's result.
//! - [`mod@report`]: success rates with Wilson intervals, per perturbed parameter, the range each
//!   holds over, and the outcomes that flip between two result sets.
//!
//! The stage sits after the session: it builds sessions' options and inputs, runs them without
//! recording, and reads their reports.

pub mod report;
pub mod run;
pub mod spec;
pub mod trial;

pub use report::{CampaignReport, report};
pub use run::{RunSummary, Shard, read_results, run_shard};
pub use spec::{CampaignSpec, plan};
pub use trial::{GloveTrial, Trial, TrialError, TrialInput, TrialResult, run_trial};

/// Why a campaign step cannot go on; each names the file or the trial at fault.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A spec or manifest that does not parse or does not make sense.
    #[error("{origin}: {message}")]
    Invalid {
        /// The file (and line, for a manifest).
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A spec's robot or the scenario its ball places are drawn for cannot be set up.
    #[error("{origin}: {source}")]
    Setup {
        /// The campaign and robot concerned.
        origin: String,
        /// Why (boxed: the other variants are a fraction of its size).
        #[source]
        source: Box<TrialError>,
    },
    /// A file that cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The system's reason.
        #[source]
        source: std::io::Error,
    },
}

impl CampaignError {
    pub(crate) fn invalid(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            origin: origin.into(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}
