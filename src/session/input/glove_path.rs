//! The glove's path through the stages, shared by every glove input: sample → estimator →
//! grip detector → clutch → teleop mapping → tool target, recorded on the way and scored
//! against the truth and the script where a synthetic glove has them.

use crate::estimate::{Estimator, EstimatorKind, GripCalibration, GripEstimator, HandEstimate};
use crate::glove::synthetic::HandTruth;
use crate::glove::{GloveSample, SensorCalibration};
use crate::robot::{GripperCommand, IkWeights, Pose};
use crate::teleop::{
    GraspAssist, Intervention, InterventionKind, ModeChange, ModeChangeCause, ModeGesture,
    RateConfig, RateTrack, Teleop, TeleopMode, TeleopOutput, TremorCanceller, TremorFilter,
    clutch_gesture,
};

use super::{Command, GloveSettings, InputRecord, SessionStart};
use crate::session::report::GloveReport;

/// IK weights for glove targets: a top-down grasp leaves the rotation about the tool's axis
/// free, as the scenario does.
pub const GLOVE_IK_WEIGHTS: IkWeights = IkWeights {
    position: [1.0; 3],
    rotation: [1.0, 1.0, 0.0],
};

/// Estimator, grip detector and mapping of one glove, with its scores.
pub struct GlovePath {
    estimator: Box<dyn Estimator>,
    /// The glove's own calibration, applied before the estimator.
    calibration: Option<SensorCalibration>,
    grip: GripEstimator,
    teleop: Teleop,
    clutch_threshold: f64,
    /// The newest hand estimate.
    last: HandEstimate,
    /// The tremor canceller (`mapping.tremor_filter`), and the newest estimate with the
    /// tremor taken out, which the mapping then follows; `None` without a canceller (or
    /// while it cannot run), when the mapping follows `last`.
    tremor: Option<TremorCanceller>,
    steady: Option<HandEstimate>,
    /// The mode gesture's detector (`mapping.mode_gesture`), and a switch not yet taken by
    /// [`GlovePath::take_mode_change`].
    gesture: Option<ModeGesture>,
    mode_change: Option<TeleopMode>,
    /// The starting mode has been recorded.
    mode_recorded: bool,
    /// The grasp assist (`mapping.assist` on), over the session's objects.
    assist: Option<GraspAssist>,
    /// Per-channel grip of the newest sample (0 open – 1 closed).
    channels: Vec<f64>,
    /// The newest overall grip value, and whether it reads as closed.
    grip_value: f64,
    closed: bool,
    scores: Scores,
    profile: String,
    estimator_name: String,
}

#[derive(Default)]
struct Scores {
    pos_sq: f64,
    pos_max: f64,
    ori_sq: f64,
    ori_max: f64,
    n: usize,
    target_sq: f64,
    target_max: f64,
    target_ticks: usize,
    clamped: usize,
    lead_sum: f64,
    mapped: usize,
    /// The assist's goal and blend at the tick the gripper first closed.
    assist_at_grip: Option<(Option<usize>, f64)>,
    /// The tool target's path so far (m), and where it was last.
    target_path: f64,
    last_target: Option<nalgebra::Vector3<f64>>,
    /// The target's path the true hand does not explain (m), as `eval` measures phantom
    /// motion: `Σ |Δtarget − scale·Δhand|` tick by tick; the true hand's newest position and
    /// where it was at the last tick; the mapping's translation scale.
    phantom_path: f64,
    true_hand: Option<nalgebra::Vector3<f64>>,
    true_hand_last: Option<nalgebra::Vector3<f64>>,
    /// In rate mode what the true hand's turns ask is the tool's motion instead: rate mode's
    /// law over them, integrated (`true_asked`), and where that was at the last tick.
    law: RateConfig,
    asked: RateTrack,
    true_asked: Option<nalgebra::Vector3<f64>>,
    true_asked_last: Option<nalgebra::Vector3<f64>>,
    scale: f64,
}

impl GlovePath {
    /// A fresh path for `settings`, its mapping anchored on the tool's home pose, its assist
    /// (if on) weighing the session's objects.
    pub fn new(settings: &GloveSettings, start: &SessionStart) -> Self {
        let calibration = GripCalibration {
            open: settings.profile.flex_open.clone(),
            closed: settings.profile.flex_closed.clone(),
        };
        let mut mapping = settings.mapping.clone();
        // Only the full estimator knows the hand's orientation.
        mapping.map_orientation =
            mapping.map_orientation && settings.estimator == EstimatorKind::Full;
        let tremor = match mapping.tremor_filter {
            TremorFilter::Off => None,
            TremorFilter::Band(band) => TremorCanceller::new(band, settings.profile.rate_hz),
        };
        Self {
            estimator: settings.estimator.build(&settings.profile),
            tremor,
            steady: None,
            calibration: settings.calibration.clone(),
            grip: GripEstimator::new(calibration),
            clutch_threshold: mapping.clutch_threshold,
            gesture: mapping.mode_gesture.then(ModeGesture::default),
            mode_change: None,
            mode_recorded: false,
            assist: mapping
                .assist
                .is_on()
                .then(|| GraspAssist::new(mapping.assist, &start.goals)),
            teleop: Teleop::new(mapping, start.base_from_home_tool),
            last: HandEstimate::at_start(0.0),
            channels: Vec::new(),
            grip_value: 0.0,
            closed: false,
            scores: Scores {
                scale: settings.mapping.translation_scale,
                law: settings.mapping.rate,
                ..Scores::default()
            },
            profile: settings.profile.name.clone(),
            estimator_name: settings.estimator.name().to_string(),
        }
    }

    /// One sensor sample through the estimator and the grip detector, recorded; scored
    /// against `truth` where there is one.
    pub fn consume(
        &mut self,
        s: &GloveSample,
        truth: Option<&HandTruth>,
        records: &mut Vec<InputRecord>,
    ) {
        self.last = match &self.calibration {
            Some(c) => self.estimator.update(&c.apply(s)),
            None => self.estimator.update(s),
        };
        self.steady = Self::steadied(self.tremor.as_mut(), &self.last);
        let g = self.grip.update(s.t, &s.flex);
        let clutch = clutch_gesture(&g.channels, self.clutch_threshold);
        records.push(InputRecord::GloveRaw(s.raw.clone()));
        if let Some(truth) = truth {
            records.push(InputRecord::GloveTruth(truth.clone()));
            let s = &mut self.scores;
            s.true_hand = Some(truth.position);
            s.true_asked = Some(s.asked.add(&s.law, truth.t, &truth.orientation));
        }
        records.push(InputRecord::Hand(self.last.clone()));
        self.channels = g.channels.clone();
        self.closed = g.closed;
        self.grip_value = g.value;
        records.push(InputRecord::Grip {
            t: s.t,
            grip: g,
            clutch,
        });
        self.watch_mode(s.t, clutch, records);
        if let Some(truth) = truth.filter(|_| self.last.calibrated) {
            self.score_hand(truth);
        }
    }

    /// A pose the glove estimated itself (the 2010 firmware's printed line) with its flex
    /// counts, through the grip detector, recorded.
    pub fn accept(&mut self, estimate: HandEstimate, flex: &[f64], records: &mut Vec<InputRecord>) {
        self.steady = Self::steadied(self.tremor.as_mut(), &estimate);
        self.last = estimate;
        let g = self.grip.update(self.last.t, flex);
        let clutch = clutch_gesture(&g.channels, self.clutch_threshold);
        records.push(InputRecord::Hand(self.last.clone()));
        self.channels = g.channels.clone();
        self.closed = g.closed;
        self.grip_value = g.value;
        records.push(InputRecord::Grip {
            t: self.last.t,
            grip: g,
            clutch,
        });
        self.watch_mode(self.last.t, clutch, records);
    }

    /// The mode at the first sample, and a switch when two clutch taps complete at `t`
    /// (recorded on `/assist` and `/log`).
    fn watch_mode(&mut self, t: f64, clutch: bool, records: &mut Vec<InputRecord>) {
        let mut cause = None;
        if !self.mode_recorded {
            self.mode_recorded = true;
            cause = Some(ModeChangeCause::Start);
        }
        if self.gesture.as_mut().is_some_and(|g| g.update(t, clutch)) {
            let mode = self.teleop.mode().other();
            self.teleop.set_mode(mode);
            self.mode_change = Some(mode);
            cause = Some(ModeChangeCause::Gesture);
        }
        let Some(cause) = cause else {
            return;
        };
        let change = ModeChange {
            t,
            mode: self.teleop.mode(),
            cause,
        };
        if cause == ModeChangeCause::Gesture {
            records.push(InputRecord::Log {
                t,
                level: 2,
                source: "teleop",
                text: change.describe(),
            });
        }
        records.push(InputRecord::Mode(change));
    }

    /// The mode the gesture switched to since this was last asked, if it did.
    pub fn take_mode_change(&mut self) -> Option<TeleopMode> {
        self.mode_change.take()
    }

    /// The mapping's mode now.
    pub fn mode(&self) -> TeleopMode {
        self.teleop.mode()
    }

    /// `hand` with its tremor taken out by `canceller`; `None` without one, or when the
    /// estimate cannot be used (not calibrated yet, or not finite: the canceller starts afresh).
    fn steadied(
        canceller: Option<&mut TremorCanceller>,
        hand: &HandEstimate,
    ) -> Option<HandEstimate> {
        let canceller = canceller?;
        let finite = hand
            .position
            .iter()
            .chain(hand.orientation.coords.iter())
            .all(|v| v.is_finite());
        if !(hand.calibrated && finite) {
            canceller.reset();
            return None;
        }
        let (position, orientation) = canceller.update(hand.t, &hand.position, &hand.orientation);
        Some(HandEstimate {
            position,
            orientation,
            ..hand.clone()
        })
    }

    fn score_hand(&mut self, truth: &HandTruth) {
        let s = &mut self.scores;
        let dp = (self.last.position - truth.position).norm();
        let dr = self
            .last
            .orientation
            .angle_to(&truth.orientation)
            .to_degrees();
        s.pos_sq += dp * dp;
        s.ori_sq += dr * dr;
        s.pos_max = s.pos_max.max(dp);
        s.ori_max = s.ori_max.max(dr);
        s.n += 1;
    }

    /// Restarts the mapping from `base_from_tool` (see [`Teleop::reanchor`]).
    pub fn reanchor(&mut self, base_from_tool: Pose) {
        self.teleop.reanchor(base_from_tool);
        if let Some(a) = self.assist.as_mut() {
            a.reanchor();
        }
    }

    /// Replaces the grip detector's calibration (a live grip calibration).
    pub fn recalibrate_grip(&mut self, calibration: GripCalibration) {
        self.grip = GripEstimator::new(calibration);
    }

    /// The tool target the newest hand estimate maps to at `now` (s of session time: the
    /// estimate's age sets an `auto` prediction's lead), drawn toward the likely object by
    /// the assist if it is on (recorded), and whether the clutch is held.
    pub fn map(&mut self, now: f64, records: &mut Vec<InputRecord>) -> (TeleopOutput, bool) {
        let clutch = clutch_gesture(&self.channels, self.clutch_threshold);
        let hand = self.steady.as_ref().unwrap_or(&self.last);
        let mut out = self.teleop.update_at(hand, clutch, now);
        if let Some(a) = self.assist.as_mut() {
            out.base_from_tool = a.update(now, &out.base_from_tool, self.closed);
            let state = a.state();
            if self.closed && self.scores.assist_at_grip.is_none() {
                self.scores.assist_at_grip = Some((state.goal, state.blend));
            }
            records.push(InputRecord::Assist(state.clone()));
        }
        if out.lead > 0.0 {
            self.scores.lead_sum += out.lead;
            self.scores.mapped += 1;
        }
        (out, clutch)
    }

    /// The command for `target`, with what limited it on the way, scored against the
    /// `scripted` target where there is one.
    pub fn command(
        &mut self,
        target: Pose,
        interventions: Vec<Intervention>,
        scripted: Option<&Pose>,
    ) -> Command {
        let clamped = interventions
            .iter()
            .any(|i| i.kind == InterventionKind::Workspace);
        let rate = self.teleop.mode() == TeleopMode::Rate;
        let s = &mut self.scores;
        let p = target.translation.vector;
        if let Some(last) = s.last_target {
            s.target_path += (p - last).norm();
            let explained = if rate {
                s.true_asked.zip(s.true_asked_last).map(|(a, b)| a - b)
            } else {
                s.true_hand
                    .zip(s.true_hand_last)
                    .map(|(a, b)| (a - b) * s.scale)
            };
            if let Some(explained) = explained {
                s.phantom_path += ((p - last) - explained).norm();
            }
        }
        s.last_target = Some(p);
        s.true_hand_last = s.true_hand;
        s.true_asked_last = s.true_asked;
        if let Some(scripted) = scripted {
            let e = (target.translation.vector - scripted.translation.vector).norm();
            s.target_sq += e * e;
            s.target_max = s.target_max.max(e);
            s.target_ticks += 1;
        }
        s.clamped += usize::from(clamped);
        Command {
            base_from_tool: target,
            gripper: if self.closed {
                GripperCommand::Closed
            } else {
                GripperCommand::Open
            },
            weights: GLOVE_IK_WEIGHTS,
            interventions,
        }
    }

    /// The newest hand estimate.
    pub fn hand(&self) -> &HandEstimate {
        &self.last
    }

    /// The newest overall grip value (0 open – 1 closed).
    pub fn grip_value(&self) -> f64 {
        self.grip_value
    }

    /// The scores so far; `samples` is how many samples the glove provided.
    pub fn report(&self, samples: usize) -> GloveReport {
        let s = &self.scores;
        let n = s.n.max(1) as f64;
        let scripted = s.target_ticks > 0;
        GloveReport {
            calibrated: self.calibration.is_some(),
            profile: self.profile.clone(),
            estimator: self.estimator_name.clone(),
            samples,
            hand_position_rms: (s.pos_sq / n).sqrt(),
            hand_position_max: s.pos_max,
            hand_orientation_rms_deg: (s.ori_sq / n).sqrt(),
            hand_orientation_max_deg: s.ori_max,
            target_error_rms: scripted.then(|| (s.target_sq / s.target_ticks as f64).sqrt()),
            target_error_max: scripted.then_some(s.target_max),
            clamped_ticks: s.clamped,
            predict_lead_ms: (s.mapped > 0).then(|| 1e3 * s.lead_sum / s.mapped as f64),
            assist_goal_at_grip: s.assist_at_grip.and_then(|(goal, _)| goal),
            assist_blend_at_grip: s.assist_at_grip.map(|(_, blend)| blend),
            target_path: s.target_path,
            phantom_path: s.true_hand.map(|_| s.phantom_path),
        }
    }
}
