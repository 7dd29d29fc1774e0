//! The live glove input: a glove on a serial link drives the arm in real time. The serial
//! stage's line feed turns link events into samples (or the 2010 glove's own estimates);
//! this input holds the arm while the glove is stale or lost, limits the tool target's
//! speed, runs an optional grip calibration, and reports a status line.

mod calibration;
mod latency;
mod status;

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::mpsc::Sender;
use std::time::Instant;

use nalgebra::{UnitQuaternion, Vector3};

pub use crate::serial::{LiveCounters, SerialRecord};

use crate::estimate::{GripCalibration, HandEstimate};
use crate::glove::GloveSample;
use crate::record::SensorCalibrationApplied;
use crate::robot::Pose;
use crate::serial::{Haptic, LiveFeed, LiveItem, SeedLine, WireFormat, feedback_line};
use crate::teleop::{Intervention, InterventionKind, TeleopMode, limit_tool_speed};
use crate::world::GraspEventKind;

use super::glove_path::GlovePath;
use super::synthetic::describe_glove;
use super::{
    Command, GloveSettings, Input, InputRecord, InputReport, LiveHooks, SessionStart, TickTiming,
};
use crate::session::description::{GloveSource, InputDescription, LiveLinkDescription};
use calibration::{LiveCalibration, Progress};
pub(crate) use latency::{LatencyTracker, StageTimes};
pub use status::{LiveStatus, LiveTiming};

/// How long the tool's speed limits take to ramp in after a takeover (s): the arm starts from
/// rest and reaches the full 0.5 m/s no sooner than this, so a hand already moving when the
/// glove came back does not yank it.
pub const RAMP_IN: f64 = 0.5;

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
    /// Fastest the tool target may turn (rad/s).
    pub max_tool_turn_rate: f64,
    /// Called about 4 times a second with the session's state.
    pub status: Option<StatusSink>,
    /// Calibrate the flex sensors at the start (after the rest): hand open, then a fist,
    /// this many seconds each. `None`: use the profile's stored values.
    pub grip_calibration: Option<f64>,
    /// Guide the user through the six-face sensor calibration first (`teleop --calibrate
    /// FILE`); the session then goes on with it applied.
    pub sensor_calibration: Option<GuidedCalibration>,
    /// Where feedback lines for the glove's vibration motor go (the link writes them to the
    /// port); `None`: no feedback (`--no-feedback`, or a `seed` glove, which only talks).
    pub feedback: Option<Sender<String>>,
}

/// The guided six-face sensor calibration at the start of a live session.
#[derive(Clone, Debug)]
pub struct GuidedCalibration {
    /// Where the fit is saved; `None` in a re-run of a recorded session (it saves nothing).
    pub save_to: Option<std::path::PathBuf>,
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
    /// The arm held at the last command (no fresh glove data, or a calibration).
    was_holding: bool,
    /// Session time of the last takeover, from which the tool's speed limits ramp in.
    ramp_from: Option<f64>,
    last_target: Option<Pose>,
    last_t: f64,
    /// Arrival times of the last second's samples.
    arrivals: VecDeque<f64>,
    clutched: bool,
    /// Session time of the first sample.
    first_sample: Option<f64>,
    grip_cal: Option<GripCal>,
    sensor_cal: Option<LiveCalibration>,
    start: SessionStart,
    next_status: f64,
    last_status: Option<LiveStatus>,
    /// The stage times of the newest sample, until the pipeline takes them.
    trace: Option<StageTimes>,
    /// The next feedback line's number.
    feedback_seq: u32,
}

impl LiveGloveInput {
    /// Starts reading; session time counts from `start.wall`.
    pub fn new(mut settings: LiveSettings, start: &SessionStart) -> Self {
        settings.feed.restart_clock(start.wall);
        Self {
            path: GlovePath::new(&settings.glove, start),
            grip_cal: settings.grip_calibration.map(GripCal::new),
            sensor_cal: settings
                .sensor_calibration
                .clone()
                .map(|g| LiveCalibration::new(g.save_to, settings.glove.profile.clone())),
            start: start.clone(),
            settings,
            stale: true,
            hold: None,
            was_holding: true,
            ramp_from: None,
            last_target: None,
            last_t: 0.0,
            arrivals: VecDeque::new(),
            clutched: false,
            first_sample: None,
            next_status: 0.0,
            last_status: None,
            trace: None,
            feedback_seq: 0,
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
    fn calibrate_sensors(&mut self, s: &GloveSample, records: &mut Vec<InputRecord>) {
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
                records.push(InputRecord::Calibration(applied));
                records.push(InputRecord::Log {
                    t: s.t,
                    level: 2,
                    source: "calibration",
                    text: "sensor calibration applied; estimating afresh from this rest".into(),
                });
                self.settings.glove.calibration = Some(c);
                self.path = GlovePath::new(&self.settings.glove, &self.start);
                self.sensor_cal = None;
            }
            Progress::Failed(why) => {
                let why = why.to_string();
                tracing::warn!("{why}");
                records.push(InputRecord::Log {
                    t: s.t,
                    level: 3,
                    source: "calibration",
                    text: why,
                });
                self.sensor_cal = None;
            }
        }
    }

    /// Takes what the glove sent since the last call.
    /// Takes what the glove sent since the last call; the stage times of the newest sample,
    /// when one came (parsed and estimated; the target is stamped by the command).
    fn poll(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Option<(Instant, Instant)> {
        let items = self.settings.feed.poll_until(t);
        let parsed = Instant::now();
        let mut samples = 0;
        for item in items {
            samples += usize::from(matches!(item, LiveItem::Sample(_) | LiveItem::Pose { .. }));
            match item {
                LiveItem::Sample(s) => {
                    self.calibrate_sensors(&s, records);
                    self.calibrate_grip(s.t, &s.flex);
                    self.path.consume(&s, None, records);
                    self.sample_arrived(t);
                }
                LiveItem::Pose { t: at, line } => {
                    let estimate = estimate_from_seed(at, &line);
                    let flex = [f64::from(line.index), f64::from(line.thumb)];
                    self.calibrate_grip(at, &flex);
                    self.path.accept(estimate, &flex, records);
                    self.sample_arrived(t);
                }
                LiveItem::Serial(line) => records.push(InputRecord::Serial(line)),
                LiveItem::Record(r) => records.push(InputRecord::Link(r)),
                LiveItem::Link {
                    t: at,
                    connected,
                    why,
                } => records.push(link_changed(at, connected, &why)),
            }
        }
        while self.arrivals.front().is_some_and(|&a| a < t - 1.0) {
            self.arrivals.pop_front();
        }
        // The glove confirms a mode switch: the user made it blind, with the tool held still.
        if let Some(mode) = self.path.take_mode_change() {
            self.feedback(match mode {
                TeleopMode::Rate => Haptic::RateMode,
                TeleopMode::Position => Haptic::PositionMode,
            });
        }
        (samples > 0).then(|| (parsed, Instant::now()))
    }

    fn sample_arrived(&mut self, t: f64) {
        self.arrivals.push_back(t);
        self.first_sample.get_or_insert(t);
    }

    /// Whether the arm must hold at `t`: no fresh sample (stale or lost glove), or a
    /// calibration running; updates `stale`.
    fn holding(&mut self, t: f64) -> bool {
        let feed = &self.settings.feed;
        self.stale = !feed.connected()
            || feed
                .last_sample_at()
                .is_none_or(|s| t - s > self.settings.stale_after);
        self.stale || self.grip_cal.is_some() || self.sensor_cal.is_some()
    }

    /// After a hold (the start, a stale or lost glove, a calibration): the mapping restarts
    /// from the held target, and the tool's speed limits ramp in over [`RAMP_IN`].
    fn take_over(&mut self, t: f64) {
        if let Some(held) = self.hold.take().or(self.last_target) {
            self.path.reanchor(held);
        }
        self.ramp_from = Some(t);
    }

    /// The live target: the mapping's, held while `holding`, at most `max_tool_speed` and
    /// `max_tool_turn_rate` (ramped in after a takeover) away from the last one; with each
    /// hold and limit that acted, appended to `why`.
    fn target(&mut self, t: f64, mapped: Pose, holding: bool, why: &mut Vec<Intervention>) -> Pose {
        let wanted = if holding {
            why.push(if self.stale {
                Intervention::hold(InterventionKind::StaleGlove, self.stale_cause(t))
            } else {
                Intervention::hold(InterventionKind::Calibration, "calibrating: the arm waits")
            });
            *self.hold.get_or_insert(self.last_target.unwrap_or(mapped))
        } else {
            mapped
        };
        let ramp = self
            .ramp_from
            .map_or(1.0, |from| ((t - from) / RAMP_IN).clamp(0.0, 1.0));
        let target = match self.last_target {
            Some(prev) => {
                let limited = limit_tool_speed(
                    &prev,
                    &wanted,
                    (t - self.last_t).max(0.0),
                    self.settings.max_tool_speed * ramp,
                    self.settings.max_tool_turn_rate * ramp,
                );
                why.extend(limited.1.map(|mut l| {
                    if ramp < 1.0 {
                        l.cause.push_str(", ramping in after a takeover");
                    }
                    l
                }));
                limited.0
            }
            None => wanted,
        };
        self.last_target = Some(target);
        self.last_t = t;
        target
    }

    fn stale_cause(&self, t: f64) -> String {
        let feed = &self.settings.feed;
        match feed.last_sample_at() {
            None => "no glove data yet: holding the arm".into(),
            _ if !feed.connected() => "glove lost: holding the arm, reconnecting".into(),
            Some(s) => format!("no glove data for {:.2} s: holding the arm", t - s),
        }
    }

    fn snapshot(&self, t: f64, grasp: Option<GraspEventKind>, timing: TickTiming) -> LiveStatus {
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
            mode: self.path.mode(),
            grasp: grasp.map_or("no grasp".into(), |k| format!("{k:?}").to_lowercase()),
            loop_us: timing.loop_us,
            overruns: timing.overruns,
            since_first_sample: self.first_sample.map_or(0.0, |f| t - f),
            limits: Vec::new(),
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
        position_reliable: true,
    }
}

/// The `/log` message for a link that came or went.
fn link_changed(t: f64, connected: bool, why: &str) -> InputRecord {
    let text = if connected {
        format!("glove connected ({why})")
    } else {
        format!("glove lost: {why}; holding the arm, reconnecting")
    };
    if !connected {
        tracing::warn!("{text}");
    }
    InputRecord::Log {
        t,
        level: if connected { 2 } else { 3 },
        source: "glove",
        text,
    }
}

impl Input for LiveGloveInput {
    fn describe(&self) -> InputDescription {
        let mut d = describe_glove(&self.settings.glove, GloveSource::Live, None);
        if let InputDescription::Glove(g) = &mut d {
            g.format = Some(self.settings.format);
            g.live = Some(Box::new(LiveLinkDescription {
                stale_after: self.settings.stale_after,
                max_tool_speed: self.settings.max_tool_speed,
                max_tool_turn_rate: self.settings.max_tool_turn_rate,
                grip_calibration: self.settings.grip_calibration,
                sensor_calibration: self.settings.sensor_calibration.is_some(),
            }));
        }
        d
    }

    fn label(&self) -> String {
        format!("live glove ({})", self.settings.format)
    }

    fn end(&self, _tail: f64) -> Option<f64> {
        None
    }

    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command {
        let stamped = self.poll(t, records);
        let holding = self.holding(t);
        if self.was_holding && !holding {
            self.take_over(t);
        }
        self.was_holding = holding;
        let (mapped, clutch) = self.path.map(t, records);
        self.clutched = clutch;
        let mut why = mapped.interventions();
        let target = self.target(t, mapped.base_from_tool, holding, &mut why);
        let command = self.path.command(target, why, None);
        if let (Some((parsed, estimated)), Some(arrival)) =
            (stamped, self.settings.feed.last_arrival())
        {
            self.trace = Some(StageTimes {
                arrival,
                parsed,
                estimated,
                target: Instant::now(),
            });
        }
        command
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.settings.feed.counters().samples)),
            live: Some(self.settings.feed.counters().clone()),
            last_status: self.last_status.clone(),
        }
    }

    fn live(&mut self) -> Option<&mut dyn LiveHooks> {
        Some(self)
    }
}

impl LiveHooks for LiveGloveInput {
    fn wall_clock(&self) -> bool {
        self.settings.feed.is_live()
    }

    fn news_by(&mut self, t: f64) -> bool {
        self.settings.feed.news_by(t)
    }

    fn last_arrival(&self) -> Option<Instant> {
        self.settings.feed.last_arrival()
    }

    fn take_trace(&mut self) -> Option<StageTimes> {
        self.trace.take()
    }

    fn feedback(&mut self, pattern: Haptic) {
        // Before the first sample the glove has not been lost: it has not started.
        if pattern == Haptic::Lost && self.first_sample.is_none() {
            return;
        }
        if let Some(tx) = &self.settings.feedback {
            // The link thread gone (the session ending) is not this input's business.
            let _ = tx.send(feedback_line(self.feedback_seq, pattern));
            self.feedback_seq = self.feedback_seq.wrapping_add(1);
        }
    }

    fn status(
        &mut self,
        t: f64,
        grasp: Option<GraspEventKind>,
        timing: TickTiming,
        interventions: &[Intervention],
    ) {
        if t < self.next_status {
            return;
        }
        self.next_status = t + 0.25;
        let mut status = self.snapshot(t, grasp, timing);
        status.limits = interventions.to_vec();
        if let Some(sink) = &self.settings.status {
            sink(&status);
        }
        self.last_status = Some(status);
    }
}
