//! The scripted demo session: scenario → tool target → IK → joint motors → physics → grasp.

use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use crate::estimate::{EstimatorKind, GripCalibration, GripEstimator, HandEstimate};
use crate::glove::SensorProfile;
use crate::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};
use crate::record::{JointStateMsg, Recorder, SessionMetadata};
use crate::robot::{ArmController, GripperCommand, IkOptions, IkWeights, Pose, Robot};
use crate::scenario::{Scenario, ScriptedDriver};
use crate::teleop::{MappingConfig, Teleop, clutch_gesture};
use crate::world::{
    GraspCriteria, GraspMonitor, GraspObservation, GraspSummary, JointTargets, SceneConfig, World,
    WorldError,
};

#[derive(Clone, Debug)]
pub struct DemoOptions {
    pub scene: SceneConfig,
    pub scenario: Scenario,
    /// Where the scenario is anchored (x, y); default: the ball's place. Anchoring it
    /// elsewhere makes the arm close on nothing.
    pub anchor: Option<[f64; 2]>,
    pub control_hz: f64,
    /// Time simulated after the scenario ends, to see whether the ball stays put (s).
    pub tail: f64,
    pub criteria: GraspCriteria,
    pub input: DemoInput,
    /// Record the session to this MCAP file.
    pub record: Option<std::path::PathBuf>,
    /// Extra session metadata for the recording (command line, …).
    pub metadata: SessionMetadata,
    /// Pace the session against the wall clock (1.0 = real time; `None` = as fast as it
    /// runs). Only the pacing uses the clock: the simulation itself never reads it.
    pub pace: Option<f64>,
    /// Set from outside (Ctrl-C) to end the session early; the recording is finished properly.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// End the session after this long (s) instead of when the scenario (plus `tail`) ends;
    /// a live session without it runs until stopped.
    pub duration: Option<f64>,
    /// Stream the session live to Foxglove (every recorded topic) through this server.
    pub live_view: Option<std::sync::Arc<crate::record::LiveServer>>,
}

/// What drives the arm.
#[derive(Clone, Debug)]
pub enum DemoInput {
    /// Tool targets straight from the scenario, no glove.
    Direct,
    /// A hand wearing a synthetic glove performs the scenario; the estimator and the teleop
    /// mapping turn its sensor readings into tool targets.
    Glove(Box<GloveInput>),
    /// A recorded raw glove stream, replayed through the current pipeline (`replay --resim`).
    Recorded(Box<RecordedInput>),
    /// A glove on a serial link, live: the session runs against the wall clock.
    Live(Box<super::live::LiveInput>),
}

#[derive(Clone, Debug)]
pub struct RecordedInput {
    pub glove: GloveInput,
    pub samples: Vec<crate::glove::RawSample>,
}

#[derive(Clone, Debug)]
pub struct GloveInput {
    pub profile: SensorProfile,
    pub estimator: EstimatorKind,
    /// Seed of the sensor noise.
    pub seed: u64,
    pub noise: bool,
    pub mapping: MappingConfig,
    /// Rest before the scenario starts, for calibration and bias estimation (s).
    pub rest: f64,
}

impl GloveInput {
    pub fn new(profile: SensorProfile, estimator: EstimatorKind, seed: u64) -> Self {
        Self {
            profile,
            estimator,
            seed,
            noise: true,
            mapping: MappingConfig::default(),
            rest: 3.0,
        }
    }
}

/// How well the glove path tracked the hand and the scripted targets.
#[derive(Clone, Debug, Serialize)]
pub struct GloveReport {
    pub profile: String,
    pub estimator: String,
    pub samples: usize,
    /// Estimated vs true hand position (m) and orientation (°), over the scenario.
    pub hand_position_rms: f64,
    pub hand_position_max: f64,
    pub hand_orientation_rms_deg: f64,
    pub hand_orientation_max_deg: f64,
    /// Tool target from the glove vs the scripted tool target (m).
    pub target_error_rms: f64,
    pub target_error_max: f64,
    /// Ticks whose target the workspace clamped.
    pub clamped_ticks: usize,
}

impl DemoOptions {
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scene: SceneConfig::default(),
            scenario,
            anchor: None,
            control_hz: 100.0,
            tail: 0.5,
            criteria: GraspCriteria::default(),
            input: DemoInput::Direct,
            record: None,
            metadata: SessionMetadata::new(),
            pace: None,
            stop: None,
            duration: None,
            live_view: None,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct DemoReport {
    pub robot: String,
    pub scenario: String,
    pub ball_start: [f64; 3],
    pub ball_end: [f64; 3],
    pub grasp: GraspSummary,
    pub sim_time: f64,
    pub wall_time: f64,
    pub real_time_factor: f64,
    pub physics_steps: u64,
    pub physics_hz: f64,
    pub control_hz: f64,
    /// Control ticks whose target the IK could not reach.
    pub ik_unreachable_ticks: usize,
    pub control_ticks: usize,
    /// Largest tool position error left by the IK (m), i.e. how far the closest reachable pose
    /// was from the target.
    pub max_ik_position_error: f64,
    /// Largest distance between the target and the achieved tool position (m).
    pub max_tracking_error: f64,
    /// When that largest tracking error happened (s).
    pub max_tracking_error_at: f64,
    /// Largest displacement of the ball in the tool frame while grasped and lifted, from where
    /// it sat when the lift began (m): how far it slipped in the fingers.
    pub max_slip: f64,
    /// Deepest finger-ball overlap seen (m).
    pub max_penetration: f64,
    /// Every body stayed finite, bounded and slower than the explosion limits.
    pub world_sane: bool,
    /// Arm joints at the end (config order).
    pub final_arm_q: Vec<f64>,
    /// Present when a glove drove the arm.
    pub glove: Option<GloveReport>,
    /// Present for a live glove: what came over its link.
    pub live: Option<crate::serial::LiveCounters>,
    /// Present for a live glove: input-to-command latency and tick lateness.
    pub live_timing: Option<super::live::LiveTiming>,
    /// The session was stopped early (Ctrl-C).
    pub interrupted: bool,
    /// Where the session was recorded, and why recording stopped if it failed.
    pub recording: Option<String>,
    pub recording_error: Option<String>,
}

/// IK weights for glove targets: a top-down grasp leaves the rotation about the tool's axis
/// free, as the scenario does.
const GLOVE_IK_WEIGHTS: IkWeights = IkWeights {
    position: [1.0; 3],
    rotation: [1.0, 1.0, 0.0],
};

/// Records through `recorder` unless it already failed; a failure stops the recording (the
/// session goes on) and is kept for the report.
fn record(
    recorder: &mut Option<Recorder>,
    error: &mut Option<String>,
    f: impl FnOnce(&mut Recorder) -> Result<(), crate::record::RecordError>,
) {
    if let Some(r) = recorder.as_mut()
        && let Err(e) = f(r)
    {
        tracing::warn!("recording stopped: {e}");
        *error = Some(e.to_string());
        *recorder = None;
    }
}

/// The glove path of one demo: synthetic glove → estimator → grip → teleop.
struct GlovePath {
    samples: Vec<crate::glove::GloveSample>,
    /// Truth per sample, for synthetic gloves (empty for a recorded stream).
    truth: Vec<crate::glove::synthetic::HandTruth>,
    next: usize,
    estimator: Box<dyn crate::estimate::Estimator>,
    grip: GripEstimator,
    teleop: Teleop,
    last: HandEstimate,
    channels: Vec<f64>,
    closed: bool,
    clutch_threshold: f64,
    // Scores.
    pos_sq: f64,
    pos_max: f64,
    ori_sq: f64,
    ori_max: f64,
    n: usize,
    target_sq: f64,
    target_max: f64,
    ticks: usize,
    clamped: usize,
    report_base: (String, String),
    live: Option<LiveState>,
}

/// A live glove's side of the path: what is held while the input is stale, and the rate.
struct LiveState {
    input: super::live::LiveInput,
    stale: bool,
    hold: Option<Pose>,
    last_target: Option<Pose>,
    last_t: f64,
    /// Arrival times of the last second's samples.
    arrivals: std::collections::VecDeque<f64>,
    clutched: bool,
    grip: f64,
    /// Session time of the first sample.
    first_sample: Option<f64>,
    /// Grip calibration in progress: (phase 0 open / 1 fist, phase start, sums, count).
    grip_cal: Option<GripCal>,
}

struct GripCal {
    seconds: f64,
    phase: usize,
    started: Option<f64>,
    sums: [Vec<f64>; 2],
    counts: [usize; 2],
}

/// The hand motion that performs the scenario: each waypoint's tool displacement from home,
/// divided by the mapping's scale, after `rest` seconds of rest; grip follows the gripper
/// command of each waypoint.
fn synthetic_session(
    input: &GloveInput,
    driver: &ScriptedDriver,
    base_from_world: &Pose,
    base_from_home_tool: &Pose,
) -> crate::glove::synthetic::SyntheticSession {
    let scale = if input.mapping.translation_scale.abs() > 1e-9 {
        input.mapping.translation_scale
    } else {
        1.0
    };
    let mut keyframes = vec![HandKeyframe::at_start(0.0, "rest")];
    for (t, world_from_tool, gripper) in driver.waypoint_targets() {
        let d = ((base_from_world * world_from_tool).translation.vector
            - base_from_home_tool.translation.vector)
            / scale;
        keyframes.push(HandKeyframe {
            t: input.rest + t,
            position: [d.x, d.y, d.z],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            grip: if gripper == GripperCommand::Closed {
                1.0
            } else {
                0.0
            },
            label: "waypoint".into(),
        });
    }
    let motion = HandMotion {
        name: driver.scenario().name.clone(),
        keyframes,
    };
    generate(
        &motion,
        &input.profile,
        SyntheticOptions {
            seed: input.seed,
            noise: input.noise,
            quantise: true,
        },
    )
}

/// The synthetic glove session that performs a demo's scenario (what `demo` feeds through the
/// pipeline, and what `glove emulate` plays onto a serial port).
pub fn glove_session(
    robot: &Robot,
    options: &DemoOptions,
    input: &GloveInput,
) -> crate::glove::synthetic::SyntheticSession {
    let base_from_home_tool = robot.chain.forward(&robot.config.home);
    let world_from_base = options.scene.world_from_base();
    let ball = options.anchor.unwrap_or(options.scene.ball.position);
    let anchor = Vector3::new(ball[0], ball[1], options.scene.ball_rest_z());
    let driver = ScriptedDriver::new(
        options.scenario.clone(),
        anchor,
        world_from_base * base_from_home_tool,
    );
    synthetic_session(
        input,
        &driver,
        &world_from_base.inverse(),
        &base_from_home_tool,
    )
}

impl GlovePath {
    fn new(
        input: &GloveInput,
        driver: &ScriptedDriver,
        base_from_world: &Pose,
        base_from_home_tool: &Pose,
    ) -> Self {
        let session = synthetic_session(input, driver, base_from_world, base_from_home_tool);
        Self::with_samples(input, session.samples, session.truth, base_from_home_tool)
    }

    /// A glove path over given samples (a recorded stream; `truth` may be empty).
    fn with_samples(
        input: &GloveInput,
        samples: Vec<crate::glove::GloveSample>,
        truth: Vec<crate::glove::synthetic::HandTruth>,
        base_from_home_tool: &Pose,
    ) -> Self {
        let calibration = GripCalibration {
            open: input.profile.flex_open.clone(),
            closed: input.profile.flex_closed.clone(),
        };
        let mut mapping = input.mapping.clone();
        mapping.map_orientation = mapping.map_orientation && input.estimator == EstimatorKind::Full;
        Self {
            samples,
            truth,
            next: 0,
            estimator: input.estimator.build(&input.profile),
            grip: GripEstimator::new(calibration),
            clutch_threshold: mapping.clutch_threshold,
            teleop: Teleop::new(mapping, *base_from_home_tool),
            last: HandEstimate::at_start(0.0),
            channels: Vec::new(),
            closed: false,
            pos_sq: 0.0,
            pos_max: 0.0,
            ori_sq: 0.0,
            ori_max: 0.0,
            n: 0,
            target_sq: 0.0,
            target_max: 0.0,
            ticks: 0,
            clamped: 0,
            report_base: (
                input.profile.name.clone(),
                input.estimator.name().to_string(),
            ),
            live: None,
        }
    }

    /// A path fed by a live glove.
    fn live(input: &super::live::LiveInput, base_from_home_tool: &Pose) -> Self {
        let mut path =
            Self::with_samples(&input.glove, Vec::new(), Vec::new(), base_from_home_tool);
        path.live = Some(LiveState {
            input: input.clone(),
            stale: true,
            hold: None,
            last_target: None,
            last_t: 0.0,
            arrivals: std::collections::VecDeque::new(),
            clutched: false,
            grip: 0.0,
            first_sample: None,
            grip_cal: input.grip_calibration.map(|seconds| GripCal {
                seconds,
                phase: 0,
                started: None,
                sums: [Vec::new(), Vec::new()],
                counts: [0, 0],
            }),
        });
        path
    }

    /// Grip calibration, live: once the estimator is calibrated (hand still), averages the
    /// flex readings over `seconds` with the hand open, then as a fist, and recalibrates the
    /// grip detector. Returns the prompt while it runs.
    fn calibrate_grip(&mut self, t: f64, flex: &[f64]) -> Option<&'static str> {
        let calibrated = self.last.calibrated;
        let live = self.live.as_mut()?;
        let cal = live.grip_cal.as_mut()?;
        if !calibrated {
            return Some("hold still");
        }
        let started = *cal.started.get_or_insert(t);
        if t - started >= cal.seconds {
            if cal.phase == 0 {
                cal.phase = 1;
                cal.started = Some(t);
            } else {
                let mean = |i: usize| -> Vec<f64> {
                    cal.sums[i]
                        .iter()
                        .map(|s| s / cal.counts[i].max(1) as f64)
                        .collect()
                };
                let (open, closed) = (mean(0), mean(1));
                let usable = !open.is_empty()
                    && open.len() == closed.len()
                    && open.iter().zip(&closed).all(|(o, c)| (o - c).abs() > 1.0);
                if usable {
                    tracing::info!("grip calibrated: open {open:?}, fist {closed:?}");
                    self.grip = GripEstimator::new(GripCalibration { open, closed });
                } else {
                    tracing::warn!(
                        "grip calibration: open and fist read the same; keeping the stored values"
                    );
                }
                live.grip_cal = None;
                return None;
            }
        }
        let i = cal.phase;
        if !flex.is_empty() {
            if cal.sums[i].len() != flex.len() {
                cal.sums[i] = vec![0.0; flex.len()];
                cal.counts[i] = 0;
            }
            for (s, f) in cal.sums[i].iter_mut().zip(flex) {
                *s += f;
            }
            cal.counts[i] += 1;
        }
        Some(if i == 0 {
            "open your hand"
        } else {
            "make a fist"
        })
    }

    /// One sample through the estimator and the grip detector, recorded.
    fn consume(
        &mut self,
        s: &crate::glove::GloveSample,
        truth: Option<&crate::glove::synthetic::HandTruth>,
        recorder: &mut Option<Recorder>,
        rec_error: &mut Option<String>,
    ) {
        self.last = self.estimator.update(s);
        let g = self.grip.update(s.t, &s.flex);
        let clutch = clutch_gesture(&g.channels, self.clutch_threshold);
        record(recorder, rec_error, |r| {
            r.glove_raw(&s.raw)?;
            if let Some(truth) = truth {
                r.glove_truth(truth)?;
            }
            r.hand(&self.last)?;
            r.grip(s.t, &g, clutch)
        });
        self.channels = g.channels;
        self.closed = g.closed;
        if let Some(live) = self.live.as_mut() {
            live.grip = g.value;
        }
        if let Some(truth) = truth.filter(|_| self.last.calibrated) {
            let dp = (self.last.position - truth.position).norm();
            let dr = self
                .last
                .orientation
                .angle_to(&truth.orientation)
                .to_degrees();
            self.pos_sq += dp * dp;
            self.ori_sq += dr * dr;
            self.pos_max = self.pos_max.max(dp);
            self.ori_max = self.ori_max.max(dr);
            self.n += 1;
        }
    }

    /// Takes what the live glove sent since the last tick.
    fn poll_live(
        &mut self,
        t: f64,
        recorder: &mut Option<Recorder>,
        rec_error: &mut Option<String>,
    ) {
        use crate::serial::LiveItem;
        let Some(live) = self.live.as_ref() else {
            return;
        };
        let items = match live.input.feed.lock() {
            Ok(mut feed) => feed.poll(),
            Err(_) => Vec::new(),
        };
        for item in items {
            match item {
                LiveItem::Sample(s) => {
                    self.calibrate_grip(s.t, &s.flex);
                    self.consume(&s, None, recorder, rec_error);
                    if let Some(live) = self.live.as_mut() {
                        live.arrivals.push_back(t);
                        live.first_sample.get_or_insert(t);
                    }
                }
                LiveItem::Pose { t: arrival, line } => {
                    let flex = line.flex();
                    self.last = super::live::estimate_from_seed(arrival, &line);
                    self.calibrate_grip(self.last.t, &flex);
                    let g = self.grip.update(self.last.t, &flex);
                    let clutch = clutch_gesture(&g.channels, self.clutch_threshold);
                    record(recorder, rec_error, |r| {
                        r.hand(&self.last)?;
                        r.grip(self.last.t, &g, clutch)
                    });
                    self.channels = g.channels;
                    self.closed = g.closed;
                    if let Some(live) = self.live.as_mut() {
                        live.grip = g.value;
                        live.arrivals.push_back(t);
                        live.first_sample.get_or_insert(t);
                    }
                }
                LiveItem::Serial(line) => {
                    record(recorder, rec_error, |r| r.serial_line(line.t, &line));
                }
                LiveItem::Link {
                    t: at,
                    connected,
                    why,
                } => {
                    let text = if connected {
                        format!("glove connected ({why})")
                    } else {
                        format!("glove lost: {why}; holding the arm, reconnecting")
                    };
                    if !connected {
                        tracing::warn!("{text}");
                    }
                    record(recorder, rec_error, |r| {
                        r.log(at, if connected { 2 } else { 3 }, "glove", &text)
                    });
                }
            }
        }
        if let Some(live) = self.live.as_mut() {
            while live.arrivals.front().is_some_and(|&a| a < t - 1.0) {
                live.arrivals.pop_front();
            }
        }
    }

    /// The live target: the mapping's, held while the input is stale, at most
    /// `max_tool_speed` away from the last one.
    fn live_target(&mut self, t: f64, mapped: Pose) -> Pose {
        let Some(live) = self.live.as_mut() else {
            return mapped;
        };
        let (connected, last_sample) = match live.input.feed.lock() {
            Ok(feed) => (feed.connected(), feed.last_sample_at()),
            Err(_) => (false, None),
        };
        live.stale = !connected || last_sample.is_none_or(|s| t - s > live.input.stale_after);
        // The arm waits at its pose while the flex sensors are being calibrated.
        let wanted = if live.stale || live.grip_cal.is_some() {
            *live.hold.get_or_insert(live.last_target.unwrap_or(mapped))
        } else {
            live.hold = None;
            mapped
        };
        let target = match live.last_target {
            Some(prev) => {
                let max = live.input.max_tool_speed * (t - live.last_t).max(0.0);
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
        live.last_target = Some(target);
        live.last_t = t;
        target
    }

    /// The live session's state for a status line.
    fn live_status(&self, t: f64, grasp: &str, loop_us: f64) -> Option<super::live::LiveStatus> {
        let live = self.live.as_ref()?;
        let (connected, counters) = match live.input.feed.lock() {
            Ok(feed) => (feed.connected(), feed.counters().clone()),
            Err(_) => (false, Default::default()),
        };
        Some(super::live::LiveStatus {
            t,
            connected,
            stale: live.stale,
            calibrated: self.last.calibrated,
            rate: live.arrivals.len() as f64,
            counters,
            hand: self.last.position.into(),
            grip: live.grip,
            clutched: live.clutched,
            grasp: grasp.to_string(),
            loop_us,
            since_first_sample: live.first_sample.map_or(0.0, |f| t - f),
            prompt: live.grip_cal.as_ref().map(|c| {
                if !self.last.calibrated {
                    "calibrating: hold still".to_string()
                } else if c.phase == 0 {
                    "grip: open your hand".to_string()
                } else {
                    "grip: make a fist".to_string()
                }
            }),
        })
    }

    /// Live only: waits up to `timeout` for input; whether some came.
    fn live_wait(&self, timeout: std::time::Duration) -> bool {
        match self.live.as_ref().map(|l| l.input.feed.lock()) {
            Some(Ok(mut feed)) => feed.wait(timeout),
            _ => {
                std::thread::sleep(timeout);
                false
            }
        }
    }

    fn live_last_arrival(&self) -> Option<Instant> {
        let live = self.live.as_ref()?;
        live.input.feed.lock().ok()?.last_arrival()
    }

    fn live_counters(&self) -> Option<crate::serial::LiveCounters> {
        let live = self.live.as_ref()?;
        live.input.feed.lock().ok().map(|f| f.counters().clone())
    }

    /// Feeds every sample up to time `t`; returns the tool target and gripper command.
    fn tick(
        &mut self,
        t: f64,
        scripted: &Pose,
        recorder: &mut Option<Recorder>,
        rec_error: &mut Option<String>,
    ) -> (Pose, GripperCommand) {
        while self.next < self.samples.len() && self.samples[self.next].t <= t + 1e-9 {
            let s = self.samples[self.next].clone();
            let truth = self.truth.get(self.next).cloned();
            self.consume(&s, truth.as_ref(), recorder, rec_error);
            self.next += 1;
        }
        self.poll_live(t, recorder, rec_error);
        let clutch = clutch_gesture(&self.channels, self.clutch_threshold);
        let mut out = self.teleop.update(&self.last, clutch);
        if let Some(live) = self.live.as_mut() {
            live.clutched = clutch;
        }
        if self.live.is_some() {
            out.base_from_tool = self.live_target(t, out.base_from_tool);
        }
        let e = (out.base_from_tool.translation.vector - scripted.translation.vector).norm();
        self.target_sq += e * e;
        self.target_max = self.target_max.max(e);
        self.ticks += 1;
        self.clamped += usize::from(out.clamped);
        (
            out.base_from_tool,
            if self.closed {
                GripperCommand::Closed
            } else {
                GripperCommand::Open
            },
        )
    }

    fn report(&self) -> GloveReport {
        let n = self.n.max(1) as f64;
        GloveReport {
            profile: self.report_base.0.clone(),
            estimator: self.report_base.1.clone(),
            samples: self.samples.len(),
            hand_position_rms: (self.pos_sq / n).sqrt(),
            hand_position_max: self.pos_max,
            hand_orientation_rms_deg: (self.ori_sq / n).sqrt(),
            hand_orientation_max_deg: self.ori_max,
            target_error_rms: (self.target_sq / self.ticks.max(1) as f64).sqrt(),
            target_error_max: self.target_max,
            clamped_ticks: self.clamped,
        }
    }
}

/// The robot's mesh files, so the recording is self-contained (named by their resolved path).
fn mesh_attachments(robot: &Robot) -> Vec<(String, String, Vec<u8>)> {
    let mut out: Vec<(String, String, Vec<u8>)> = Vec::new();
    for link in &robot.urdf.description.links {
        let geometries = link
            .visual
            .iter()
            .map(|v| &v.geometry)
            .chain(link.collision.iter().map(|c| &c.geometry));
        for g in geometries {
            if let rapier3d_urdf::urdf_rs::Geometry::Mesh { filename, .. } = g
                && !out.iter().any(|a| a.0 == format!("meshes{filename}"))
                && let Ok(bytes) = std::fs::read(filename)
            {
                let media = match std::path::Path::new(filename)
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_lowercase)
                    .as_deref()
                {
                    Some("stl") => "model/stl",
                    Some("obj") => "model/obj",
                    Some("dae") => "model/vnd.collada+xml",
                    _ => "application/octet-stream",
                };
                out.push((format!("meshes{filename}"), media.to_string(), bytes));
            }
        }
    }
    out
}

/// Everything a replay needs to run the session again, as metadata entries.
fn describe_session(m: &mut SessionMetadata, o: &DemoOptions, world: &World) {
    let json = |v: &dyn erased::Json| v.to_json();
    m.set("session", "demo")
        .set("physics_hz", o.scene.physics_hz.to_string())
        .set("control_hz", o.control_hz.to_string())
        .set("tail", o.tail.to_string())
        .set("scene", toml::to_string(&o.scene).unwrap_or_default())
        .set("scenario", json(&o.scenario))
        .set(
            "anchor",
            serde_json::to_string(&o.anchor).unwrap_or_default(),
        )
        .set("robot", world.robot().model().name.clone())
        .set("robot_urdf_origin", world.robot().urdf.origin.clone())
        .set(
            "robot_config",
            toml::to_string(&world.robot().config).unwrap_or_default(),
        );
    let glove = match &o.input {
        DemoInput::Direct => None,
        DemoInput::Glove(g) => Some((g.as_ref(), "synthetic")),
        DemoInput::Recorded(r) => Some((&r.glove, "recorded")),
        DemoInput::Live(l) => {
            m.set("glove_format", format!("{:?}", l.format).to_lowercase());
            Some((&l.glove, "live"))
        }
    };
    match glove {
        None => {
            m.set("input", "direct");
        }
        Some((g, kind)) => {
            m.set("input", kind)
                .set("profile", g.profile.name.clone())
                .set("estimator", g.estimator.name())
                .set("noise_seed", g.seed.to_string())
                .set("noise", g.noise.to_string())
                .set("rest", g.rest.to_string())
                .set(
                    "mapping",
                    serde_json::to_string(&g.mapping).unwrap_or_default(),
                );
        }
    }
}

mod erased {
    /// JSON of anything serialisable, for metadata entries.
    pub trait Json {
        fn to_json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> String {
            serde_json::to_string(self).unwrap_or_default()
        }
    }
}

/// Runs the demo to the end and reports its outcome.
pub fn run(robot: Robot, options: &DemoOptions) -> Result<DemoReport, WorldError> {
    let wall = Instant::now();
    if !(1.0..=options.scene.physics_hz).contains(&options.control_hz) {
        return Err(WorldError::Scene(format!(
            "control rate {} Hz must be between 1 Hz and the physics rate",
            options.control_hz
        )));
    }
    let mut controller = ArmController::new(&robot, IkOptions::default());
    let robot_name = robot.model().name.clone();
    let base_from_home_tool = robot.chain.forward(&robot.config.home);
    let mut world = World::new(robot, options.scene.clone())?;
    let world_from_base = *world.world_from_base();
    let base_from_world = world_from_base.inverse();

    let ball_start = world.world_from_ball().translation.vector;
    let anchor_xy = options.anchor.unwrap_or([ball_start.x, ball_start.y]);
    let anchor = Vector3::new(anchor_xy[0], anchor_xy[1], ball_start.z);
    let driver = ScriptedDriver::new(
        options.scenario.clone(),
        anchor,
        world_from_base * base_from_home_tool,
    );

    let (mut glove, offset) = match &options.input {
        DemoInput::Direct => (None, 0.0),
        DemoInput::Glove(g) => (
            Some(GlovePath::new(
                g,
                &driver,
                &base_from_world,
                &base_from_home_tool,
            )),
            g.rest,
        ),
        DemoInput::Live(l) => {
            if let Ok(mut feed) = l.feed.lock() {
                feed.restart_clock(wall);
            }
            (Some(GlovePath::live(l, &base_from_home_tool)), 0.0)
        }
        DemoInput::Recorded(r) => {
            let samples = r
                .samples
                .iter()
                .map(|raw| r.glove.profile.to_si(raw))
                .collect();
            (
                Some(GlovePath::with_samples(
                    &r.glove,
                    samples,
                    Vec::new(),
                    &base_from_home_tool,
                )),
                r.glove.rest,
            )
        }
    };
    let mut rec_error: Option<String> = None;
    // A recording, a live view, both (one recorder mirrors to the view) or neither.
    let created = match (&options.record, options.live_view.clone()) {
        (Some(path), live) => {
            let mut metadata = options.metadata.clone();
            describe_session(&mut metadata, options, &world);
            let urdf = world.robot().urdf.source.clone();
            let mut attachments = vec![(
                "robot.urdf".to_string(),
                "application/xml".to_string(),
                urdf.into_bytes(),
            )];
            attachments.extend(mesh_attachments(world.robot()));
            Some(
                Recorder::create(path, &metadata, &attachments).map(|r| match live {
                    Some(l) => r.with_live(l),
                    None => r,
                }),
            )
        }
        (None, Some(live)) => Some(Recorder::stream_only(live)),
        (None, None) => None,
    };
    let mut recorder = match created.map(|r| {
        r.and_then(|mut r| {
            r.scene(
                0.0,
                super::scene_geometry::entities(world.robot(), &options.scene),
            )?;
            Ok(r)
        })
    }) {
        Some(Ok(r)) => Some(r),
        Some(Err(e)) => {
            tracing::warn!("not recording: {e}");
            if options.record.is_some() {
                rec_error = Some(e.to_string());
            }
            None
        }
        None => None,
    };
    let mut events_recorded = 0usize;
    let joint_names: Vec<String> = {
        let c = &world.robot().config;
        c.arm_joints
            .iter()
            .chain(&c.finger_joints)
            .cloned()
            .collect()
    };
    let steps_per_tick = (options.scene.physics_hz / options.control_hz)
        .round()
        .max(1.0) as usize;
    let dt = world.dt();
    let tick_dt = dt * steps_per_tick as f64;
    let live = matches!(options.input, DemoInput::Live(_));
    let end = match options.duration {
        Some(d) => d,
        None if live => f64::INFINITY,
        None => offset + driver.scenario().duration() + options.tail.max(0.0),
    };
    // A live session never runs ahead of the wall clock.
    let pace = if live { Some(1.0) } else { options.pace };
    let mut next_status = 0.0;
    let mut latency_us: Vec<f64> = Vec::new();
    let mut late_us: Vec<f64> = Vec::new();
    let mut last_command_t = 0.0f64;
    let mut next_latch = 1.0;
    let mut monitor = GraspMonitor::new(options.criteria);
    let mut report_ticks = 0usize;
    let mut unreachable = 0usize;
    let mut max_ik_error = 0.0f64;
    let mut max_tracking = 0.0f64;
    let mut max_tracking_at = 0.0f64;
    let mut sane = true;
    let mut max_slip = 0.0f64;
    let mut max_penetration = 0.0f64;
    // The ball in the tool frame when the current lift began.
    let mut lifted_ball_in_tool: Option<Vector3<f64>> = None;

    let mut interrupted = false;
    while world.time() < end - 1e-9 {
        let t = world.time();
        if options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
        {
            interrupted = true;
            break;
        }
        if let Some(pace) = pace.filter(|p| *p > 0.0 && p.is_finite()) {
            let due = std::time::Duration::from_secs_f64(t / pace);
            if live {
                // Act on glove input as it arrives, between the physics ticks: glove →
                // estimate → target → IK → motor targets now, not at the next tick.
                while let Some(wait) = due.checked_sub(wall.elapsed()).filter(|w| !w.is_zero()) {
                    let Some(g) = glove.as_mut() else { break };
                    if !g.live_wait(wait) {
                        continue;
                    }
                    let now = wall.elapsed().as_secs_f64();
                    let scripted = base_from_world * driver.sample(now - offset).world_from_tool;
                    let (pose, gripper) = g.tick(now, &scripted, &mut recorder, &mut rec_error);
                    let weights = GLOVE_IK_WEIGHTS;
                    let arm_q = world.state().arm_q;
                    let dt = (now - last_command_t).max(0.0);
                    let out = controller.update(&pose, &weights, gripper, &arm_q, dt);
                    world.command(&JointTargets {
                        arm: out.arm,
                        fingers: out.fingers,
                    });
                    last_command_t = now;
                    if let Some(arrived) = g.live_last_arrival() {
                        latency_us.push(arrived.elapsed().as_secs_f64() * 1e6);
                    }
                }
                late_us.push(wall.elapsed().saturating_sub(due).as_secs_f64() * 1e6);
            } else if let Some(wait) = due.checked_sub(wall.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        let tick_start = Instant::now();
        let target = driver.sample(t - offset);
        let state = world.state();
        let scripted = base_from_world * target.world_from_tool;
        let (base_from_tool, gripper, weights) = match glove.as_mut() {
            None => (scripted, target.gripper, target.weights),
            Some(g) => {
                let (pose, gripper) = g.tick(t, &scripted, &mut recorder, &mut rec_error);
                (pose, gripper, GLOVE_IK_WEIGHTS)
            }
        };
        let control_dt = if live {
            (t - last_command_t).clamp(0.0, tick_dt)
        } else {
            tick_dt
        };
        let out = controller.update(&base_from_tool, &weights, gripper, &state.arm_q, control_dt);
        if live {
            last_command_t = t;
        }
        let compute_us = tick_start.elapsed().as_secs_f64() * 1e6;
        if t >= next_latch
            && let Some(live) = &options.live_view
        {
            live.republish_latched((t * 1e9) as u64);
            next_latch = t + 1.0;
        }
        if t >= next_status
            && let DemoInput::Live(l) = &options.input
            && let Some(callback) = &l.status
            && let Some(status) = glove.as_ref().and_then(|g| {
                let grasp = monitor
                    .summary()
                    .events
                    .last()
                    .map_or("no grasp".to_string(), |e| {
                        format!("{:?}", e.kind).to_lowercase()
                    });
                g.live_status(t, &grasp, compute_us)
            })
        {
            callback(&status);
            next_status = t + 0.25;
        }
        report_ticks += 1;
        if !out.ik.converged() {
            unreachable += 1;
        }
        max_ik_error = max_ik_error.max(out.ik.position_error);
        let achieved = controller.solver().chain().forward(&state.arm_q);
        let tracking = (achieved.translation.vector - base_from_tool.translation.vector).norm();
        if tracking > max_tracking {
            max_tracking = tracking;
            max_tracking_at = t;
        }
        let gripper_closed = gripper == GripperCommand::Closed;
        if recorder.is_some() {
            let effort = world.motor_efforts();
            let joints = JointStateMsg {
                effort,
                t,
                names: joint_names.clone(),
                position: state
                    .arm_q
                    .iter()
                    .chain(&state.fingers_q)
                    .copied()
                    .collect(),
                velocity: state
                    .arm_qd
                    .iter()
                    .copied()
                    .chain(state.fingers_q.iter().map(|_| f64::NAN))
                    .map(|v| if v.is_finite() { v } else { 0.0 })
                    .collect(),
                target: out.arm.iter().chain(&out.fingers).copied().collect(),
            };
            let v = state.ball_velocity;
            let links = world.link_poses();
            record(&mut recorder, &mut rec_error, |r| {
                r.tool_target(t, &base_from_tool, &out.ik, compute_us)?;
                r.joints(&joints)?;
                r.tf(t, &links, &state.world_from_ball, [v.x, v.y, v.z])?;
                r.contacts(t, &state.finger_contacts, &state.finger_forces)
            });
        }
        world.command(&JointTargets {
            arm: out.arm,
            fingers: out.fingers,
        });
        for _ in 0..steps_per_tick {
            world.step();
            let contacts = world.finger_contacts();
            monitor.observe(&GraspObservation {
                t: world.time(),
                gripper_closed,
                all_fingers_in_contact: !contacts.is_empty() && contacts.iter().all(|&c| c),
                lift: world.ball_lift(),
                ball: world.world_from_ball().translation.vector.into(),
            });
            let pen = world.finger_penetration();
            max_penetration = max_penetration.max(pen);
            if !world.is_sane() {
                sane = false;
                break;
            }
        }
        let events = &monitor.summary().events;
        if events.len() > events_recorded {
            let new: Vec<_> = events[events_recorded..].to_vec();
            events_recorded = events.len();
            record(&mut recorder, &mut rec_error, |r| {
                new.iter().try_for_each(|e| r.grasp_event(e))
            });
        }
        if !sane {
            break;
        }
        // Slip: the ball's place in the tool frame, tracked from the start of each lift.
        let after = world.state();
        let world_from_tool = world_from_base * controller.solver().chain().forward(&after.arm_q);
        let ball_in_tool = world_from_tool
            .inverse_transform_point(&after.world_from_ball.translation.vector.into())
            .coords;
        let lifted = monitor.is_lifted();
        match (lifted, lifted_ball_in_tool) {
            (true, None) => lifted_ball_in_tool = Some(ball_in_tool),
            (true, Some(start)) => max_slip = max_slip.max((ball_in_tool - start).norm()),
            (false, _) => lifted_ball_in_tool = None,
        }
    }
    let recording = match recorder.take() {
        Some(r) if options.record.is_some() => match r.finish() {
            Ok(()) => options.record.as_ref().map(|p| p.display().to_string()),
            Err(e) => {
                rec_error = Some(e.to_string());
                None
            }
        },
        // Only streamed: nothing to finish.
        _ => None,
    };
    let final_state = world.state();
    let ball_end = final_state.world_from_ball.translation.vector;
    let wall_time = wall.elapsed().as_secs_f64();
    let sim_time = world.time();
    Ok(DemoReport {
        robot: robot_name,
        scenario: driver.scenario().name.clone(),
        ball_start: [ball_start.x, ball_start.y, ball_start.z],
        ball_end: [ball_end.x, ball_end.y, ball_end.z],
        grasp: monitor.into_summary(),
        sim_time,
        wall_time,
        real_time_factor: if wall_time > 0.0 {
            sim_time / wall_time
        } else {
            f64::INFINITY
        },
        physics_steps: (sim_time / dt).round() as u64,
        physics_hz: options.scene.physics_hz,
        control_hz: options.control_hz,
        ik_unreachable_ticks: unreachable,
        control_ticks: report_ticks,
        max_ik_position_error: max_ik_error,
        max_tracking_error: max_tracking,
        max_tracking_error_at: max_tracking_at,
        max_slip,
        max_penetration,
        world_sane: sane,
        final_arm_q: final_state.arm_q,
        glove: glove.as_ref().map(GlovePath::report),
        live: glove.as_ref().and_then(GlovePath::live_counters),
        live_timing: live
            .then(|| super::live::LiveTiming::from_samples(&mut latency_us, &mut late_us)),
        interrupted,
        recording,
        recording_error: rec_error,
    })
}
