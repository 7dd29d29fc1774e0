//! Campaigns: many sessions as one experiment, run anywhere and scored together.
//!
//! Its parts are private modules whose API is re-exported here.
//!
//! - spec ([`plan`]): a TOML spec expands into trials (robots × scene perturbations × glove
//!   conditions × ball places, or recorded sessions × perturbations: the same recorded glove
//!   input re-run against varied physics).
//! - trial ([`run_trial`]): one trial, as plain data, and what it gave; a trial is deterministic on one
//!   machine (the physics is bit-exact there), and its result carries a digest of the final
//!   state to check that.
//! - run ([`run_shard`]): one shard of a manifest over the machine's cores, one JSON line per finished
//!   trial, resumable (a rerun skips what is written) and never losing a written result when
//!   killed: each line is written whole and synced before the next trial's result.
//! - report ([`fn@report`]): success rates with Wilson intervals, per perturbed parameter, the range each
//!   holds over, and the outcomes that flip between two result sets.
//!
//! The stage sits after the session: it builds sessions' options and inputs, runs them without
//! recording, and reads their reports.

mod report;
mod run;
mod spec;
mod trial;

pub use report::{CampaignReport, Flips, HOLDS_AT, Margin, ParameterRate, Rate, ValueRate, report};
pub use run::{MAX_LINE, RunSummary, Shard, read_manifest, read_results, run_shard};
pub use spec::{CampaignSpec, GloveDims, MAX_TRIALS, SceneDims, plan};
pub use trial::{
    DEFAULT_ROBOT, GloveTrial, Trial, TrialError, TrialInput, TrialResult, load_robot, run_trial,
};

/// Why a campaign step cannot go on; each names the file or the trial at fault.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A spec that is not TOML of a spec's shape.
    #[error("{origin}: {source}")]
    SpecSyntax {
        /// The spec file.
        origin: String,
        /// The TOML reader's reason (with the line and column).
        #[source]
        source: Box<toml::de::Error>,
    },
    /// A spec that parses but cannot be run.
    #[error("{origin}: {problem}")]
    Spec {
        /// The spec file.
        origin: String,
        /// What is wrong with it.
        problem: SpecProblem,
    },
    /// A manifest line that is not a trial of this manifest.
    #[error("{origin}: {problem}")]
    Manifest {
        /// The manifest and the line.
        origin: String,
        /// What is wrong with the line.
        problem: ManifestProblem,
    },
    /// A `--shard` that is not `I/N` with `0 <= I < N`.
    #[error("--shard '{given}': give I/N, 0 <= I < N")]
    Shard {
        /// What was given.
        given: String,
    },
    /// The worker pool for `--jobs` could not start.
    #[error("--jobs: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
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

/// What makes a parsed spec unrunnable.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum SpecProblem {
    /// `robots` is empty.
    #[error("no robots")]
    NoRobots,
    /// `inputs` names `recording`.
    #[error("inputs are direct or glove; recorded sessions go in `recordings`")]
    RecordingInput,
    /// Neither `inputs` nor `recordings`.
    #[error("no inputs and no recordings: nothing to run")]
    NothingToRun,
    /// A scene value that is negative or not finite.
    #[error("scene.{field} {values:?}: values must be finite and >= 0")]
    SceneValue {
        /// The field under `scene`.
        field: &'static str,
        /// Its values.
        values: Vec<f64>,
    },
    /// More trials than a campaign runs.
    #[error("{0} trials, more than {max}", max = spec::MAX_TRIALS)]
    TooManyTrials(u128),
}

/// What makes a manifest line unusable.
#[derive(Debug, thiserror::Error)]
pub enum ManifestProblem {
    /// Longer than a trial line can be.
    #[error("a line over {max} bytes", max = run::MAX_LINE)]
    TooLong,
    /// Not a trial's JSON.
    #[error("not a trial: {0}")]
    NotATrial(#[source] serde_json::Error),
    /// A trial id seen before.
    #[error("trial id '{id}' twice")]
    DuplicateId {
        /// The id.
        id: String,
    },
    /// More trials than a campaign runs.
    #[error("more than {max} trials", max = spec::MAX_TRIALS)]
    TooManyTrials,
}

impl CampaignError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}
