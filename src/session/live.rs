//! A live glove on a serial link, as input to a session: the serial stage's line feed
//! ([`crate::serial::LiveFeed`]) with what the session adds on top — how stale input is
//! handled and reported ([`LiveInput`], [`LiveStatus`]), how promptly it was acted on
//! ([`LiveTiming`]), and the glove's own printed pose as a hand estimate
//! ([`estimate_from_seed`]).

use std::sync::{Arc, Mutex};

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use super::stats::percentile;
use crate::estimate::HandEstimate;
use crate::serial::{LiveCounters, LiveFeed, SeedLine, WireFormat};

/// The hand estimate a `seed` glove printed, arrived at `t` (s of session time): its yaw and
/// position (cm → m) in the session's start frame; the 2010 glove reports no velocity and
/// prints only once calibrated.
#[must_use]
pub fn estimate_from_seed(t: f64, line: &SeedLine) -> HandEstimate {
    HandEstimate {
        t,
        position: Vector3::from(line.position_cm) / 100.0,
        orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), line.angle),
        velocity: Vector3::zeros(),
        still: false,
        zupt: false,
        calibrated: true,
    }
}

/// How promptly a live session acted on its input.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveTiming {
    /// Median time from a line's arrival on the host to the motor targets it led to (µs):
    /// updates made as input arrives, between physics ticks.
    pub latency_p50_us: f64,
    /// 99th percentile of that latency (µs).
    pub latency_p99_us: f64,
    /// Longest such latency (µs).
    pub latency_max_us: f64,
    /// Updates made as input arrived.
    pub updates: usize,
    /// How late control ticks started against the wall clock (µs), median.
    pub tick_late_p50_us: f64,
    /// 99th percentile of the ticks' lateness (µs).
    pub tick_late_p99_us: f64,
    /// Latest tick start (µs).
    pub tick_late_max_us: f64,
}

impl LiveTiming {
    /// The summary of per-update latencies and per-tick lateness (µs; sorted in place).
    pub fn from_samples(latency_us: &mut [f64], late_us: &mut [f64]) -> Self {
        Self {
            latency_p50_us: percentile(latency_us, 50.0),
            latency_p99_us: percentile(latency_us, 99.0),
            latency_max_us: latency_us.last().copied().unwrap_or(0.0),
            updates: latency_us.len(),
            tick_late_p50_us: percentile(late_us, 50.0),
            tick_late_p99_us: percentile(late_us, 99.0),
            tick_late_max_us: late_us.last().copied().unwrap_or(0.0),
        }
    }
}

/// Where a live session reports its state (a terminal's status line, say).
pub type StatusSink = Arc<dyn Fn(&LiveStatus) + Send + Sync>;

/// A live glove as a session input.
#[derive(Clone)]
pub struct LiveInput {
    /// The glove's profile, estimator and mapping.
    pub glove: crate::session::demo::GloveInput,
    /// What the glove sends.
    pub format: WireFormat,
    /// The glove's lines, read on the link's thread.
    pub feed: Arc<Mutex<LiveFeed>>,
    /// No sample for this long (s): the arm holds where it is.
    pub stale_after: f64,
    /// Fastest the tool target may move (m/s).
    pub max_tool_speed: f64,
    /// Called about 4 times a second with the session's state.
    pub status: Option<StatusSink>,
    /// Calibrate the flex sensors at the start (after the rest): hand open, then a fist,
    /// this many seconds each. `None`: use the profile's stored values.
    pub grip_calibration: Option<f64>,
}

impl std::fmt::Debug for LiveInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveInput")
            .field("format", &self.format)
            .field("stale_after", &self.stale_after)
            .field("max_tool_speed", &self.max_tool_speed)
            .finish()
    }
}

/// The live session's state, for a status line.
#[derive(Clone, Debug, Serialize)]
pub struct LiveStatus {
    /// Session time (s).
    pub t: f64,
    /// The link is up.
    pub connected: bool,
    /// No sample for longer than the stale limit: the arm holds.
    pub stale: bool,
    /// The estimator has finished its calibration.
    pub calibrated: bool,
    /// Samples per second over the last second.
    pub rate: f64,
    /// What came over the link so far.
    pub counters: LiveCounters,
    /// Hand position (m, start frame).
    pub hand: [f64; 3],
    /// Grip, 0 (open) to 1 (closed).
    pub grip: f64,
    /// The clutch gesture holds the arm.
    pub clutched: bool,
    /// The grasp detector's state.
    pub grasp: String,
    /// Control-loop work of the last tick (µs).
    pub loop_us: f64,
    /// During grip calibration: what the user should do.
    pub prompt: Option<String>,
    /// Seconds since the first sample (calibration progress).
    pub since_first_sample: f64,
}

impl LiveStatus {
    /// One line for a terminal.
    pub fn line(&self) -> String {
        let prompt = self.prompt.clone();
        let calibrating: String;
        let state = if let Some(p) = prompt.as_deref() {
            p
        } else if !self.connected {
            "GLOVE LOST: holding"
        } else if self.stale {
            "no data: holding"
        } else if !self.calibrated {
            calibrating = format!("calibrating {:.1} s: hold still", self.since_first_sample);
            &calibrating
        } else if self.clutched {
            "clutch"
        } else {
            "live"
        };
        format!(
            "{:7.1} s  {state:<22} {:5.1} /s  bad {:<4} lost {:<4} hand {:+.2} {:+.2} {:+.2} m  grip {:.2}  {}  loop {:.0} µs",
            self.t,
            self.rate,
            self.counters.bad_lines(),
            self.counters.lost_samples,
            self.hand[0],
            self.hand[1],
            self.hand[2],
            self.grip,
            self.grasp,
            self.loop_us
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_poses_become_estimates_in_metres() {
        let line = SeedLine::parse("0.5000000000,12.0000000000,-3.0000000000,0.0000000000,640,512")
            .unwrap();
        let e = estimate_from_seed(2.5, &line);
        assert_eq!(e.t, 2.5);
        assert!((e.position - Vector3::new(0.12, -0.03, 0.0)).norm() < 1e-12);
        assert!((e.orientation.angle() - 0.5).abs() < 1e-9);
        assert!(e.calibrated && !e.still);
    }
}
