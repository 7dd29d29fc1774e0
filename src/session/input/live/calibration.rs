//! `teleop --calibrate FILE`: the six-face procedure guided on the status line while the arm
//! waits, the fit saved, and the session going on with it applied.
//!
//! The samples are collected as they arrive; every quarter of a second the fit is tried on all
//! of them (`estimate::calibrate::fit`, O(n): a 10-minute procedure at 200 Hz is 120,000
//! samples, about a millisecond). While faces are missing, the prompt names them; once the fit
//! succeeds the file is written (beside its place, renamed when complete), and the user is
//! asked to put the glove back on and hold it palm down: the estimator starts afresh from that
//! rest, since what it integrated during the procedure is meaningless.

use std::collections::VecDeque;
use std::path::PathBuf;

use crate::estimate::FullOptions;
use crate::estimate::calibrate::{self, FitError};
use crate::files::FileError;
use crate::glove::Face;
use crate::glove::{GloveSample, SensorCalibration, SensorProfile};

/// How often the fit is tried (s).
const CHECK_EVERY_S: f64 = 0.25;
/// Longest procedure kept (s): past it the samples are dropped and the user is told.
pub const MAX_PROCEDURE_S: f64 = 600.0;
/// The glove must rest palm down this long before the session goes on (s).
const PALM_DOWN_S: f64 = 0.5;

/// What the procedure produced at a sample.
pub enum Progress {
    /// Still collecting (or waiting for the palm-down rest).
    Collecting,
    /// The calibration was fitted and saved; the glove now rests palm down: go on with it.
    Ready(SensorCalibration),
    /// The procedure cannot finish (too long, the file could not be written): go on without.
    Failed(LiveCalibrationError),
}

/// Why the guided procedure stopped without a calibration.
#[derive(Debug, thiserror::Error)]
pub enum LiveCalibrationError {
    /// No complete procedure within [`MAX_PROCEDURE_S`].
    #[error(
        "sensor calibration: no complete six-face procedure in {limit_s} s; going on without it"
    )]
    TooLong {
        /// The limit passed (s).
        limit_s: f64,
    },
    /// The samples cannot be fitted (other than faces still missing).
    #[error("sensor calibration: {0}")]
    Fit(#[source] FitError),
    /// The fitted calibration could not be saved.
    #[error("sensor calibration: {0}; going on without it")]
    Save(#[source] FileError),
}

/// The guided procedure's state.
pub struct LiveCalibration {
    /// Where the fit is saved; `None` in a re-run of a recorded procedure.
    out: Option<PathBuf>,
    profile: SensorProfile,
    options: FullOptions,
    samples: Vec<GloveSample>,
    next_check: f64,
    prompt: String,
    fitted: Option<SensorCalibration>,
    recent: VecDeque<GloveSample>,
}

impl LiveCalibration {
    /// A procedure for a glove read through `profile`, saved to `out` (`None`: a re-run of
    /// a recorded one, which saves nothing).
    pub fn new(out: Option<PathBuf>, profile: SensorProfile) -> Self {
        Self {
            out,
            options: FullOptions::for_profile(&profile),
            profile,
            samples: Vec::new(),
            next_check: 0.0,
            prompt: "sensor calibration: rest the glove palm down".into(),
            fitted: None,
            recent: VecDeque::new(),
        }
    }

    /// What the user should do now.
    pub fn prompt(&self) -> &str {
        &self.prompt
    }

    /// Takes the next sample (as the profile converts it, uncalibrated).
    pub fn add(&mut self, s: &GloveSample) -> Progress {
        if self.fitted.is_some() {
            let ready = self.palm_down(s);
            return match &self.fitted {
                Some(c) if ready => Progress::Ready(c.clone()),
                _ => Progress::Collecting,
            };
        }
        self.samples.push(s.clone());
        if s.t - self.samples[0].t > MAX_PROCEDURE_S {
            return Progress::Failed(LiveCalibrationError::TooLong {
                limit_s: MAX_PROCEDURE_S,
            });
        }
        if s.t < self.next_check {
            return Progress::Collecting;
        }
        self.next_check = s.t + CHECK_EVERY_S;
        match calibrate::fit(&self.samples, &self.profile) {
            Ok(fit) => self.save(fit.calibration),
            Err(FitError::MissingFaces { missing, .. }) => {
                self.prompt = missing_prompt(&missing);
                Progress::Collecting
            }
            Err(e) => Progress::Failed(LiveCalibrationError::Fit(e)),
        }
    }

    fn save(&mut self, c: SensorCalibration) -> Progress {
        let notes = [format!(
            "fitted live by teleop --calibrate from {} samples",
            self.samples.len()
        )];
        let text = c.to_toml(&notes);
        if let Some(out) = &self.out {
            if let Err(e) = crate::files::write_atomic(out, |w| w.write_all(text.as_bytes())) {
                return Progress::Failed(LiveCalibrationError::Save(e));
            }
            tracing::info!("sensor calibration saved to {}", out.display());
        }
        let saved = self
            .out
            .as_ref()
            .map_or_else(|| "not saved".into(), |o| o.display().to_string());
        self.prompt = format!("calibrated ({saved}): wear the glove, hold it palm down");
        self.fitted = Some(c);
        self.samples = Vec::new();
        Progress::Collecting
    }

    /// Whether the glove has rested palm down for [`PALM_DOWN_S`] up to `s`.
    fn palm_down(&mut self, s: &GloveSample) -> bool {
        self.recent.push_back(s.clone());
        while self.recent.front().is_some_and(|f| s.t - f.t > PALM_DOWN_S) {
            self.recent.pop_front();
        }
        let span = self.recent.front().map_or(0.0, |f| s.t - f.t);
        span >= PALM_DOWN_S * 0.9
            && calibrate::resting_face(&self.recent, &self.options) == Some(Face::PlusZ)
    }
}

fn missing_prompt(missing: &[Face]) -> String {
    let how = |f: &Face| match f {
        Face::PlusX => "+x fingers up",
        Face::MinusX => "-x fingers down",
        Face::PlusY => "+y left side up",
        Face::MinusY => "-y right side up",
        Face::PlusZ => "+z palm down",
        Face::MinusZ => "-z palm up",
    };
    let list: Vec<&str> = missing.iter().map(how).collect();
    format!("sensor calibration: rest 2 s on {}", list.join(", "))
}
