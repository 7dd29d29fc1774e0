//! How a session runs: the options every session takes besides its robot and its input
//! (the scene, rates, recording, pacing, IK mode), with the checks on the numbers that become
//! loop bounds.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::record::LiveServer;
use crate::robot::IkMode;
use crate::world::{GraspCriteria, SceneConfig};

use super::pipeline::{MAX_TAIL_S, PACE_RANGE, SessionError};

/// How a session runs (what drives it is its [`SessionInput`](super::SessionInput)).
#[derive(Clone, Debug)]
pub struct SessionOptions {
    /// What kind of session this is, for the recording: `demo`, `teleop`, …
    pub kind: String,
    /// Physics, table, ball, mount.
    pub scene: SceneConfig,
    /// Where the scenario is anchored (x, y); default: the ball's place. Anchoring it
    /// elsewhere makes the arm close on nothing.
    pub anchor: Option<[f64; 2]>,
    /// Control-loop rate (Hz).
    pub control_hz: f64,
    /// Time simulated after the scenario ends, to see whether the ball stays put (s).
    pub tail: f64,
    /// What counts as a grasp.
    pub criteria: GraspCriteria,
    /// Record the session to this MCAP file.
    pub record: Option<PathBuf>,
    /// Notes for the recording's description (command line, ball seed, …).
    pub notes: BTreeMap<String, String>,
    /// Pace the session against the wall clock (1.0 = real time; `None` = as fast as it
    /// runs). Only the pacing uses the clock: the simulation itself never reads it. Live
    /// inputs always run at 1.0.
    pub pace: Option<f64>,
    /// Set from outside (Ctrl-C) to end the session early; the recording is finished properly.
    pub stop: Option<Arc<AtomicBool>>,
    /// End the session after this long (s) instead of when its input ends; a live session
    /// without it runs until stopped.
    pub duration: Option<f64>,
    /// Stream the session live to Foxglove (every recorded topic) through this server.
    pub live_view: Option<Arc<LiveServer>>,
    /// How the controller solves IK each tick (a resim takes the recording's).
    pub ik: IkMode,
}

impl Default for SessionOptions {
    fn default() -> Self {
        Self {
            kind: "demo".into(),
            scene: SceneConfig::default(),
            anchor: None,
            control_hz: 100.0,
            tail: 0.5,
            criteria: GraspCriteria::default(),
            record: None,
            notes: BTreeMap::new(),
            pace: None,
            stop: None,
            duration: None,
            live_view: None,
            ik: IkMode::default(),
        }
    }
}

impl SessionOptions {
    /// Checks the numbers that become loop bounds and sleeps: pace, duration, tail.
    pub fn validate(&self) -> Result<(), SessionError> {
        if let Some(pace) = self.pace
            && !PACE_RANGE.contains(&pace)
        {
            return Err(SessionError::Pace { pace });
        }
        if let Some(seconds) = self.duration
            && !(seconds.is_finite() && seconds > 0.0)
        {
            return Err(SessionError::Duration { seconds });
        }
        if !(self.tail.is_finite() && self.tail <= MAX_TAIL_S) {
            return Err(SessionError::Tail { seconds: self.tail });
        }
        Ok(())
    }

    /// Adds a note to the recording's description.
    pub fn note(&mut self, key: &str, value: impl Into<String>) -> &mut Self {
        self.notes.insert(key.to_string(), value.into());
        self
    }
}
