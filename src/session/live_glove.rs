//! The live glove input: a glove on a serial link drives the arm in real time. The serial
//! stage's line feed turns link events into samples (or the 2010 glove's own estimates);
//! this input holds the arm while the glove is stale or lost, limits the tool target's
//! speed, runs an optional grip calibration, and reports a status line.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

pub use crate::serial::{LiveCounters, SerialRecord};

use crate::estimate::{GripCalibration, HandEstimate};
use crate::glove::GloveSample;
use crate::record::SensorCalibrationApplied;
use crate::robot::Pose;
use crate::serial::{LiveFeed, LiveItem, SeedLine, WireFormat};
use crate::world::GraspEventKind;

use super::description::{GloveSource, InputDescription};
use super::glove_path::GlovePath;
use super::input::{Command, GloveSettings, Input, InputReport, SessionStart};
use super::live_calibration::{LiveCalibration, Progress};
use super::outputs::Outputs;
use super::stats::percentile;
use super::synthetic_glove::describe_glove;

/// Where a live session reports its state (a terminal's status line, say).
pub type StatusSink = Arc<dyn Fn(&LiveStatus) + Send + Sync>;

/// A live glove as a session input.
pub struct LiveSettings {
    /// The glove and its mapping.
    pub glove: GloveSettings,
    /// What the glove sends.
    pub format: WireFormat,
    /// The link's events turned into samples.
    pub feed: LiveFeed,
    /// No sample for this long (s): the arm holds where it is.
    pub stale_after: f64,
    /// Fastest the tool target may move (m/s).
    pub max_tool_speed: f64,
    /// Called about 4 times a second with the session's state.
    pub status: Option<StatusSink>,
    /// Calibrate the flex sensors at the start (after the rest): hand open, then a fist,
    /// this many seconds each. `None`: use the profile's stored values.
    pub grip_calibration: Option<f64>,
    /// Guide the user through the six-face sensor calibration first and save it here
    /// (`teleop --calibrate FILE`); the session then goes on with it applied.
    pub sensor_calibration: Option<std::path::PathBuf>,
}

/// How promptly a live session acted on its input.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveTiming {
    /// From a line's arrival on the host to the motor targets it led to (µs): updates made as
    /// input arrives, between physics ticks.
    pub latency_p50_us: f64,
    /// 99th percentile of that latency (µs).
    pub latency_p99_us: f64,
    /// Largest latency (µs).
    pub latency_max_us: f64,
    /// Updates made between ticks.
    pub updates: usize,
    /// How late control ticks started against the wall clock (µs).
    pub tick_late_p50_us: f64,
    /// 99th percentile of the lateness (µs).
    pub tick_late_p99_us: f64,
    /// Largest lateness (µs).
    pub tick_late_max_us: f64,
}

impl LiveTiming {
    /// The figures of the measured latencies and lateness (µs), sorted in place.
    pub fn from_samples(latency_us: &mut [f64], late_us: &mut [f64]) -> Self {
        Self {
            latency_p50_us: percentile(latency_us, 50.0),
            latency_p99_us: percentile(latency_us, 99.0),
            latency_max_us: percentile(latency_us, 100.0),
            updates: latency_us.len(),
            tick_late_p50_us: percentile(late_us, 50.0),
            tick_late_p99_us: percentile(late_us, 99.0),
            tick_late_max_us: percentile(late_us, 100.0),
        }
    }
}

/// The live session's state, for a status line.
#[derive(Clone, Debug, Serialize)]
pub struct LiveStatus {
    /// Session time (s).
    pub t: f64,
    /// The port is open.
    pub connected: bool,
    /// No sample for longer than `stale_after`: the arm holds.
    pub stale: bool,
    /// The estimator has calibrated (the hand was held still).
    pub calibrated: bool,
    /// Samples per second over the last second.
    pub rate: f64,
    /// What came over the link.
    pub counters: LiveCounters,
    /// The hand's estimated position (m).
    pub hand: [f64; 3],
    /// The estimator's position and heading uncertainty (m, °; 1σ), where it has a model.
    pub sigma: Option<(f64, f64)>,
    /// The grip (0 open – 1 closed).
    pub grip: f64,
    /// The clutch gesture is held.
    pub clutched: bool,
    /// The newest grasp event, or `no grasp`.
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
        let calibrating: String;
        let state = if let Some(p) = self.prompt.as_deref() {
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
        let sigma = self
            .sigma
            .map(|(p, h)| format!(" ±{:.1} cm {:.1}°", p * 100.0, h))
            .unwrap_or_default();
        format!(
            "{:7.1} s  {state:<22} {:5.1} /s  bad {:<4} lost {:<4} hand {:+.2} {:+.2} {:+.2} m{sigma}  grip {:.2}  {}  loop {:.0} µs",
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

/// Grip calibration in progress: open hand (phase 0), then a fist (phase 1).
struct GripCal {
    seconds: f64,
    phase: usize,
    started: Option<f64>,
    sums: [Vec<f64>; 2],
    counts: [usize; 2],
}

impl GripCal {
    fn new(seconds: f64) -> Self {
        Self {
            seconds,
            phase: 0,
            started: None,
            sums: [Vec::new(), Vec::new()],
            counts: [0, 0],
        }
    }

    fn add(&mut self, flex: &[f64]) {
        let i = self.phase;
        if flex.is_empty() {
            return;
        }
        if self.sums[i].len() != flex.len() {
            self.sums[i] = vec![0.0; flex.len()];
            self.counts[i] = 0;
        }
        for (s, f) in self.sums[i].iter_mut().zip(flex) {
            *s += f;
        }
        self.counts[i] += 1;
    }

    /// The open and fist means, when they differ on every channel.
    fn result(&self) -> Option<GripCalibration> {
        let mean = |i: usize| -> Vec<f64> {
            let n = self.counts[i].max(1) as f64;
            self.sums[i].iter().map(|s| s / n).collect()
        };
        let (open, closed) = (mean(0), mean(1));
        let usable = !open.is_empty()
            && open.len() == closed.len()
            && open.iter().zip(&closed).all(|(o, c)| (o - c).abs() > 1.0);
        usable.then_some(GripCalibration { open, closed })
    }

    fn prompt(&self) -> &'static str {
        if self.phase == 0 {
            "grip: open your hand"
        } else {
            "grip: make a fist"
        }
    }
}

/// A glove on a serial link, running.
pub struct LiveGloveInput {
    settings: LiveSettings,
    path: GlovePath,
    stale: bool,
    hold: Option<Pose>,
    last_target: Option<Pose>,
    last_t: f64,
    /// Arrival times of the last second's samples.
    arrivals: VecDeque<f64>,
    clutched: bool,
    /// Session time of the first sample.
    first_sample: Option<f64>,
    grip_cal: Option<GripCal>,
    sensor_cal: Option<LiveCalibration>,
    base_from_home_tool: Pose,
    next_status: f64,
    last_status: Option<LiveStatus>,
}

impl LiveGloveInput {
    /// Starts reading; session time counts from `start.wall`.
    pub fn new(mut settings: LiveSettings, start: &SessionStart) -> Self {
        settings.feed.restart_clock(start.wall);
        Self {
            path: GlovePath::new(&settings.glove, &start.base_from_home_tool),
            grip_cal: settings.grip_calibration.map(GripCal::new),
            sensor_cal: settings
                .sensor_calibration
                .clone()
                .map(|out| LiveCalibration::new(out, settings.glove.profile.clone())),
            base_from_home_tool: start.base_from_home_tool,
            settings,
            stale: true,
            hold: None,
            last_target: None,
            last_t: 0.0,
            arrivals: VecDeque::new(),
            clutched: false,
            first_sample: None,
            next_status: 0.0,
            last_status: None,
        }
    }

    /// Grip calibration: once the estimator is calibrated (hand still), averages the flex
    /// readings over `seconds` with the hand open, then as a fist, and recalibrates the grip
    /// detector.
    fn calibrate_grip(&mut self, t: f64, flex: &[f64]) {
        if !self.path.hand().calibrated || self.sensor_cal.is_some() {
            return;
        }
        let Some(cal) = self.grip_cal.as_mut() else {
            return;
        };
        let started = *cal.started.get_or_insert(t);
        if t - started < cal.seconds {
            cal.add(flex);
        } else if cal.phase == 0 {
            cal.phase = 1;
            cal.started = Some(t);
            cal.add(flex);
        } else {
            match cal.result() {
                Some(c) => {
                    tracing::info!("grip calibrated: open {:?}, fist {:?}", c.open, c.closed);
                    self.path.recalibrate_grip(c);
                }
                None => tracing::warn!(
                    "grip calibration: open and fist read the same; keeping the stored values"
                ),
            }
            self.grip_cal = None;
        }
    }

    /// The guided six-face procedure, while it runs: once fitted, saved and the glove rests
    /// palm down, the glove's path starts afresh with the calibration applied.
    fn calibrate_sensors(&mut self, s: &GloveSample, out: &mut Outputs) {
        let Some(cal) = self.sensor_cal.as_mut() else {
            return;
        };
        match cal.add(s) {
            Progress::Collecting => {}
            Progress::Ready(c) => {
                let applied = SensorCalibrationApplied {
                    t: s.t,
                    calibration: c.clone(),
                };
                out.record(|r| {
                    r.glove_calibration(&applied)?;
                    r.log(
                        s.t,
                        2,
                        "calibration",
                        "sensor calibration applied; estimating afresh from this rest",
                    )
                });
                self.settings.glove.calibration = Some(c);
                self.path = GlovePath::new(&self.settings.glove, &self.base_from_home_tool);
                self.sensor_cal = None;
            }
            Progress::Failed(why) => {
                tracing::warn!("{why}");
                out.record(|r| r.log(s.t, 3, "calibration", &why));
                self.sensor_cal = None;
            }
        }
    }

    /// Takes what the glove sent since the last call.
    fn poll(&mut self, t: f64, out: &mut Outputs) {
        for item in self.settings.feed.poll() {
            match item {
                LiveItem::Sample(s) => {
                    self.calibrate_sensors(&s, out);
                    self.calibrate_grip(s.t, &s.flex);
                    self.path.consume(&s, None, out);
                    self.sample_arrived(t);
                }
                LiveItem::Pose { t: at, line } => {
                    let estimate = estimate_from_seed(at, &line);
                    let flex = [f64::from(line.index), f64::from(line.thumb)];
                    self.calibrate_grip(at, &flex);
                    self.path.accept(estimate, &flex, out);
                    self.sample_arrived(t);
                }
                LiveItem::Serial(line) => out.record(|r| r.serial_line(line.t, &line)),
                LiveItem::Link {
                    t: at,
                    connected,
                    why,
                } => link_changed(at, connected, &why, out),
            }
        }
        while self.arrivals.front().is_some_and(|&a| a < t - 1.0) {
            self.arrivals.pop_front();
        }
    }

    fn sample_arrived(&mut self, t: f64) {
        self.arrivals.push_back(t);
        self.first_sample.get_or_insert(t);
    }

    /// The live target: the mapping's, held while the input is stale (or the grip is being
    /// calibrated), at most `max_tool_speed` away from the last one.
    fn target(&mut self, t: f64, mapped: Pose) -> Pose {
        let feed = &self.settings.feed;
        self.stale = !feed.connected()
            || feed
                .last_sample_at()
                .is_none_or(|s| t - s > self.settings.stale_after);
        let wanted = if self.stale || self.grip_cal.is_some() || self.sensor_cal.is_some() {
            *self.hold.get_or_insert(self.last_target.unwrap_or(mapped))
        } else {
            self.hold = None;
            mapped
        };
        let target = match self.last_target {
            Some(prev) => {
                let max = self.settings.max_tool_speed * (t - self.last_t).max(0.0);
                let d = wanted.translation.vector - prev.translation.vector;
                if d.norm() > max {
                    Pose::from_parts(
                        (prev.translation.vector + d * (max / d.norm())).into(),
                        wanted.rotation,
                    )
                } else {
                    wanted
                }
            }
            None => wanted,
        };
        self.last_target = Some(target);
        self.last_t = t;
        target
    }

    fn snapshot(&self, t: f64, grasp: Option<GraspEventKind>, loop_us: f64) -> LiveStatus {
        let hand = self.path.hand();
        LiveStatus {
            t,
            connected: self.settings.feed.connected(),
            stale: self.stale,
            calibrated: hand.calibrated,
            rate: self.arrivals.len() as f64,
            counters: self.settings.feed.counters().clone(),
            hand: hand.position.into(),
            sigma: hand
                .position_sigma
                .zip(hand.heading_sigma)
                .map(|(p, h)| (p, h.to_degrees())),
            grip: self.path.grip_value(),
            clutched: self.clutched,
            grasp: grasp.map_or("no grasp".into(), |k| format!("{k:?}").to_lowercase()),
            loop_us,
            since_first_sample: self.first_sample.map_or(0.0, |f| t - f),
            prompt: match (&self.sensor_cal, &self.grip_cal) {
                (Some(s), _) => Some(s.prompt().to_string()),
                (None, Some(c)) if hand.calibrated => Some(c.prompt().to_string()),
                (None, Some(_)) => Some("calibrating: hold still".to_string()),
                (None, None) => None,
            },
        }
    }
}

/// The 2010 glove's printed pose (cm, rad) as a hand estimate: planar, yaw only, always
/// "calibrated" (the glove calibrated itself before it printed).
pub fn estimate_from_seed(t: f64, line: &SeedLine) -> HandEstimate {
    HandEstimate {
        t,
        position: Vector3::from(line.position_cm) / 100.0,
        orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), line.angle),
        velocity: Vector3::zeros(),
        still: false,
        zupt: false,
        calibrated: true,
        position_sigma: None,
        heading_sigma: None,
    }
}

fn link_changed(t: f64, connected: bool, why: &str, out: &mut Outputs) {
    let text = if connected {
        format!("glove connected ({why})")
    } else {
        format!("glove lost: {why}; holding the arm, reconnecting")
    };
    if !connected {
        tracing::warn!("{text}");
    }
    out.record(|r| r.log(t, if connected { 2 } else { 3 }, "glove", &text));
}

impl Input for LiveGloveInput {
    fn describe(&self) -> InputDescription {
        let mut d = describe_glove(&self.settings.glove, GloveSource::Live, None);
        if let InputDescription::Glove(g) = &mut d {
            g.format = Some(self.settings.format);
        }
        d
    }

    fn label(&self) -> String {
        format!("live glove ({})", self.settings.format)
    }

    fn end(&self, _tail: f64) -> Option<f64> {
        None
    }

    fn command(&mut self, t: f64, out: &mut Outputs) -> Command {
        self.poll(t, out);
        let (mapped, clutch) = self.path.map();
        self.clutched = clutch;
        let target = self.target(t, mapped.base_from_tool);
        self.path.command(target, mapped.clamped, None)
    }

    fn is_live(&self) -> bool {
        true
    }

    fn wait(&mut self, timeout: Duration) -> bool {
        self.settings.feed.wait(timeout)
    }

    fn last_arrival(&self) -> Option<Instant> {
        self.settings.feed.last_arrival()
    }

    fn status(&mut self, t: f64, grasp: Option<GraspEventKind>, loop_us: f64) {
        if t < self.next_status {
            return;
        }
        self.next_status = t + 0.25;
        let status = self.snapshot(t, grasp, loop_us);
        if let Some(sink) = &self.settings.status {
            sink(&status);
        }
        self.last_status = Some(status);
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.settings.feed.counters().samples)),
            live: Some(self.settings.feed.counters().clone()),
            last_status: self.last_status.clone(),
        }
    }
}
