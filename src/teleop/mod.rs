//! The teleop stage: hand pose (relative to where the session started) → end-effector target.
//!
//! - The hand's start pose maps to the arm's home tool pose.
//! - Translation: the hand's displacement, in the start frame's axes (gravity-aligned, yaw of
//!   the hand at the start — the user faces the way the arm's base does), times
//!   `translation_scale`, added to the anchor tool position; the result is clamped into the
//!   workspace box (base frame).
//! - Orientation: the hand's rotation since the anchor, expressed in world axes, applied to the
//!   tool about its own origin (turn the hand 30° about the vertical and the tool turns 30°
//!   about the vertical), if `map_orientation`.
//! - Tremor (off by default): an adaptive canceller takes a 4–12 Hz tremor out of the hand's
//!   pose without delaying the voluntary motion (see [`TremorCanceller`]); the glove's path
//!   runs it on every sample, before the mapping.
//! - Smoothing: a first-order low-pass on position and rotation.
//! - Prediction (off by default): the hand's position extrapolated by its estimated velocity
//!   over a lead, to take back the lag the smoothing and the estimate's age add (see
//!   [`Prediction`]). Position only: the estimate carries no angular rate to extrapolate the
//!   rotation by.
//! - Clutch: while engaged the target holds still whatever the hand does; on release the hand's
//!   pose at that moment becomes the new anchor for the target where it stopped, so the user
//!   can re-centre (bring the hand back to a comfortable place) and continue. The glove signals
//!   it by a gesture no grasp makes: the thumb flexed while the index finger stays straight
//!   (see [`clutch_gesture`]).
//! - Modes: position (all of the above) or rate, where the hand's tilt from a neutral pose
//!   sets the tool's velocity and no position estimate is used, so nothing drifts (see
//!   [`RateConfig`]). Two short clutch taps switch between them with the tool held still
//!   (see [`ModeGesture`]).
//! - Grasp assist (off by default): the object the hand heads for is inferred from its motion
//!   and the target drawn toward it by confidence × the user's authority; the grip and the
//!   height stay the user's (see [`GraspAssist`]).

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::estimate::HandEstimate;
use crate::geometry::Pose;

mod assist;
mod gesture;
mod intervention;
mod rate;
mod speed;
mod target;
mod tremor;
pub use assist::{AssistConfig, AssistState, GraspAssist, MAX_GOALS, PROXIMITY_WEIGHT};
pub use gesture::{ModeGesture, TAP_GAP_S, TAP_MAX_S, TAP_MIN_S, clutch_gesture};
pub use intervention::{Intervention, InterventionKind, NOTICEABLE};
pub use rate::{ModeChange, ModeChangeCause, RateConfig, RateTrack, TeleopMode};
pub use speed::limit_tool_speed;
pub use target::{GripperCommand, IkWeights};
pub use tremor::{TremorCanceller, TremorFilter};

/// How hand motion maps to the tool target: scale, workspace box, smoothing, orientation and
/// clutch gesture. Every field has a default, so a config may give only some.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MappingConfig {
    /// Tool displacement per hand displacement (m/m): above 1 for a longer reach, below 1 for
    /// finer motion; default 1.
    pub translation_scale: f64,
    /// Workspace box of the tool position, in the arm's base frame (m).
    pub workspace_min: [f64; 3],
    /// Upper corner of the workspace box, in the arm's base frame (m); see `workspace_min`.
    pub workspace_max: [f64; 3],
    /// Low-pass time constant (s); 0 = none.
    pub smoothing_tau: f64,
    /// Whether the hand's rotation turns the tool; `false` keeps the anchor orientation
    /// (position-only teleop).
    pub map_orientation: bool,
    /// Clutch gesture: thumb grip above this, index grip below `1 − clutch_threshold`.
    pub clutch_threshold: f64,
    /// Whether and how far ahead the hand's position is extrapolated (TOML `"off"`, `"auto"`,
    /// or `{ lead = 0.03 }`).
    pub predict: Prediction,
    /// Whether a tremor is cancelled from the hand's pose before it is mapped (TOML `"off"` or
    /// `{ band = [4.0, 12.0] }`; see [`TremorCanceller`]).
    pub tremor_filter: TremorFilter,
    /// The mode a session starts in (TOML `"position"` or `"rate"`).
    pub mode: TeleopMode,
    /// Rate mode's dead band, gain and top speed.
    pub rate: RateConfig,
    /// Whether two clutch taps switch the mode (recordings made before the gesture existed
    /// read as `false`, so they re-run as made).
    pub mode_gesture: bool,
    /// Position mode: whether the target holds while the estimator finds the hand at rest, so
    /// what a rest corrects (velocity zeroed, tilt re-levelled, bias relearned, the motion's
    /// drift taken back) is not played out as motion; the held correction is paid back during
    /// the next motion, at most [`PAYBACK_SHARE`] of it. Recordings made before it existed read
    /// as `false`.
    pub hold_at_rest: bool,
    /// Grasp assist: how strongly the target is drawn toward the object the hand heads for
    /// (TOML `[assist]`, `authority = 0` off, the default; see [`GraspAssist`]).
    pub assist: AssistConfig,
}

/// How far ahead the mapping extrapolates the hand: the target lags the hand by the
/// smoothing's time constant (a first-order low-pass delays a ramp by exactly τ) plus the
/// newest estimate's age when the control tick maps it (live: the link's queue and the wait
/// for the tick; 1 to 5 ms measured), so extrapolating by `v · lead` takes that lag back at
/// steady speed.
///
/// The trade-off: the extrapolation passes the velocity estimate's noise on, times the lead
/// (at 30 ms, a 1 cm/s velocity error is 0.3 mm), and at a stop it runs ahead for about three
/// leads (a minimum-jerk stop overshoots by 4·c·lead³, under 0.1 mm at 30 ms). It does not
/// take back the arm's own servo lag behind its targets: extrapolating further than the
/// mapping's lag would amplify the estimate's noise for what the arm's dynamics then lose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// No extrapolation: the target follows the smoothed hand.
    #[default]
    Off,
    /// The lag measured each tick: the smoothing's τ plus the estimate's age (capped at
    /// [`MAX_PREDICTED_AGE_S`]).
    Auto,
    /// A fixed lead (s), 0 to [`MAX_LEAD_S`].
    Lead(f64),
}

/// The most of a motion's own displacement by which the target pays back a correction held at
/// the rest before it: small enough to pass as part of the motion (a reach of 20 cm takes
/// back 2 cm), large enough that the target ends where the hand is after a reach or two.
pub const PAYBACK_SHARE: f64 = 0.1;

/// The longest lead a mapping takes (s): past this an extrapolated hand is a guess.
pub const MAX_LEAD_S: f64 = 0.2;
/// The oldest estimate `auto` extrapolates over (s); an older one is about to go stale.
pub const MAX_PREDICTED_AGE_S: f64 = 0.1;

impl Prediction {
    /// The names `--predict` takes besides a number of seconds.
    pub const NAMES: &'static [&'static str] = &["off", "auto"];

    /// `off`, `auto` or a lead in seconds.
    pub fn parse(text: &str) -> Result<Self, MappingError> {
        match text {
            "off" => Ok(Self::Off),
            "auto" => Ok(Self::Auto),
            s => match s.parse::<f64>() {
                Ok(lead) => {
                    let p = Self::Lead(lead);
                    p.validate()?;
                    Ok(p)
                }
                Err(_) => Err(MappingError::Predict {
                    given: s.to_string(),
                }),
            },
        }
    }

    fn validate(&self) -> Result<(), MappingError> {
        match self {
            Self::Lead(s) if !(s.is_finite() && (0.0..=MAX_LEAD_S).contains(s)) => {
                Err(MappingError::Field {
                    field: "predict.lead",
                    value: *s,
                    wanted: "between 0 and 0.2 s",
                })
            }
            _ => Ok(()),
        }
    }
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            translation_scale: 1.0,
            // In front of and beside the base, from just above the table to 0.6 m up.
            workspace_min: [0.1, -0.6, -0.03],
            workspace_max: [0.85, 0.6, 0.6],
            smoothing_tau: 0.03,
            map_orientation: true,
            clutch_threshold: 0.6,
            predict: Prediction::Off,
            tremor_filter: TremorFilter::Off,
            mode: TeleopMode::Position,
            rate: RateConfig::default(),
            mode_gesture: true,
            hold_at_rest: true,
            assist: AssistConfig::default(),
        }
    }
}

/// A mapping that cannot be used, named by its field.
#[derive(Debug, thiserror::Error)]
pub enum MappingError {
    /// A number out of its range.
    #[error("teleop mapping: {field} {value} must be {wanted}")]
    Field {
        /// The field, as a config names it (`translation_scale`, `rate.gain`).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        wanted: &'static str,
    },
    /// A workspace box whose minimum is not below its maximum, or not finite.
    #[error(
        "teleop mapping: workspace_min {min:?} must be finite and below workspace_max {max:?} on every axis"
    )]
    Workspace {
        /// `workspace_min`.
        min: [f64; 3],
        /// `workspace_max`.
        max: [f64; 3],
    },
    /// A `predict` that is neither `off`, `auto` nor a number.
    #[error("teleop mapping: predict '{given}': give off, auto or a lead in seconds")]
    Predict {
        /// What was given.
        given: String,
    },
    /// A mode name that is neither `position` nor `rate`.
    #[error("teleop mapping: mode '{given}': give position or rate")]
    Mode {
        /// What was given.
        given: String,
    },
    /// A tremor band outside 2–20 Hz, or low not below high.
    #[error("teleop mapping: tremor_filter band {0:?} Hz must lie within 2–20 Hz, low below high")]
    TremorBand([f64; 2]),
}

impl MappingConfig {
    /// Checks every field: finite, a positive scale, a workspace whose minimum is below its
    /// maximum on every axis (`f64::clamp` panics otherwise), a non-negative smoothing time
    /// constant and a clutch threshold in [0.5, 1].
    pub fn validate(&self) -> Result<(), MappingError> {
        let field = |field, value, wanted| {
            Err(MappingError::Field {
                field,
                value,
                wanted,
            })
        };
        if !(self.translation_scale.is_finite() && self.translation_scale > 0.0) {
            return field("translation_scale", self.translation_scale, "positive");
        }
        let (lo, hi) = (self.workspace_min, self.workspace_max);
        if lo.iter().chain(&hi).any(|v| !v.is_finite()) || (0..3).any(|i| lo[i] > hi[i]) {
            return Err(MappingError::Workspace { min: lo, max: hi });
        }
        if !(self.smoothing_tau.is_finite() && self.smoothing_tau >= 0.0) {
            return field("smoothing_tau", self.smoothing_tau, ">= 0");
        }
        if !(0.5..=1.0).contains(&self.clutch_threshold) {
            return field("clutch_threshold", self.clutch_threshold, "in [0.5, 1]");
        }
        self.predict.validate()?;
        self.rate.validate()?;
        self.assist.validate()?;
        self.tremor_filter.check()
    }
}

/// The tool target of one update, and how it came about.
#[derive(Clone, Debug, PartialEq)]
pub struct TeleopOutput {
    /// The tool target pose in the arm's base frame, smoothed and clamped to the workspace.
    pub base_from_tool: Pose,
    /// The clutch is engaged, so the target held still (a non-finite hand estimate also holds
    /// it, but reports `false`).
    pub clutched: bool,
    /// The estimate said the hand's position is unreliable, so the target held.
    pub unreliable: bool,
    /// The target was clamped to the workspace.
    pub clamped: bool,
    /// How far the clamp moved the target (m); 0 when it did not.
    pub clamped_by: f64,
    /// How far ahead the hand was extrapolated (s); 0 without prediction or while held.
    pub lead: f64,
    /// The mode the target was made in.
    pub mode: TeleopMode,
    /// Rate mode: the tool velocity the hand's tilt asked for (m/s, base axes); zero in
    /// position mode or while held.
    pub velocity: Vector3<f64>,
    /// Position mode: the estimator found the hand at rest, so the target held
    /// (`hold_at_rest`).
    pub resting: bool,
}

impl TeleopOutput {
    /// What this update held or clamped: the clutch, the workspace box.
    pub fn interventions(&self) -> Vec<Intervention> {
        let mut out = Vec::new();
        if self.clutched {
            out.push(Intervention::hold(
                InterventionKind::Clutch,
                "clutch gesture held: the target holds, the hand re-centres",
            ));
        }
        if self.unreliable {
            out.push(Intervention::hold(
                InterventionKind::PositionUnreliable,
                "hand position unreliable (a long motion without a rest): the target holds until the hand rests (two clutch taps switch to rate mode, which needs no position)",
            ));
        }
        if self.clamped {
            out.push(Intervention::hold(
                InterventionKind::Workspace,
                format!(
                    "target {:.1} cm outside the workspace box, clamped to its edge",
                    self.clamped_by * 100.0
                ),
            ));
        }
        out
    }
}

/// The hand-to-tool mapping and its state: anchor, clutch and smoothed target (see the module
/// docs).
pub struct Teleop {
    config: MappingConfig,
    mode: TeleopMode,
    anchor_hand: Option<(Vector3<f64>, UnitQuaternion<f64>)>,
    anchor_tool: Pose,
    /// Rate mode: the integrated, clamped tool point the smoothed target follows.
    rate_point: Vector3<f64>,
    /// Position mode: what rests moved the mapped hand by while the target held, not yet paid
    /// back (m); the mapped hand of the last tick; whether that tick was at rest.
    rest_offset: Vector3<f64>,
    last_raw: Option<Vector3<f64>>,
    at_rest: bool,
    target: Pose,
    clutched: bool,
    last_t: Option<f64>,
}

impl Teleop {
    /// Starts with the target at the arm's home tool pose `base_from_home_tool`; the first hand
    /// pose received becomes the anchor.
    pub fn new(config: MappingConfig, base_from_home_tool: Pose) -> Self {
        Self {
            mode: config.mode,
            config,
            anchor_hand: None,
            anchor_tool: base_from_home_tool,
            rate_point: base_from_home_tool.translation.vector,
            rest_offset: Vector3::zeros(),
            last_raw: None,
            at_rest: false,
            target: base_from_home_tool,
            clutched: false,
            last_t: None,
        }
    }

    /// The mode the mapping is in.
    pub fn mode(&self) -> TeleopMode {
        self.mode
    }

    /// Switches to `mode` where the target is now: the hand's next pose becomes the anchor
    /// (position) or the neutral (rate), so the switch itself moves nothing.
    pub fn set_mode(&mut self, mode: TeleopMode) {
        self.mode = mode;
        self.reanchor(self.target);
    }

    /// The mapping parameters in use.
    pub fn config(&self) -> &MappingConfig {
        &self.config
    }

    /// Takes over from `base_from_tool` (where the arm was held while the input could not be
    /// used: a stale or lost glove, a calibration): the target restarts there and the hand's
    /// next pose becomes the anchor, so only the hand's motion from then on moves the tool —
    /// never towards where the hand went meanwhile.
    pub fn reanchor(&mut self, base_from_tool: Pose) {
        self.anchor_hand = None;
        self.anchor_tool = base_from_tool;
        self.rate_point = base_from_tool.translation.vector;
        self.target = base_from_tool;
    }

    /// One tick at the estimate's own time: [`Teleop::update_at`] with `now` = `hand.t`.
    pub fn update(&mut self, hand: &HandEstimate, clutch: bool) -> TeleopOutput {
        self.update_at(hand, clutch, hand.t)
    }

    /// How far ahead to extrapolate `hand` when mapping it at `now` (s of session time).
    pub fn lead(&self, hand: &HandEstimate, now: f64) -> f64 {
        match self.config.predict {
            Prediction::Off => 0.0,
            Prediction::Lead(s) => s,
            Prediction::Auto => {
                let age = (now - hand.t).clamp(0.0, MAX_PREDICTED_AGE_S);
                (self.config.smoothing_tau + age).min(MAX_LEAD_S)
            }
        }
    }

    /// One tick at `now`: the tool target for hand estimate `hand` (its time, in s, sets the
    /// smoothing step) and the clutch input. While clutched, or when the estimate is not finite,
    /// the target holds and the next usable pose re-anchors (or, in rate mode, becomes the
    /// neutral).
    pub fn update_at(&mut self, hand: &HandEstimate, clutch: bool, now: f64) -> TeleopOutput {
        let dt = self.last_t.map(|l| (hand.t - l).max(0.0)).unwrap_or(0.0);
        self.last_t = Some(hand.t);
        let rate = self.mode == TeleopMode::Rate;
        let finite = (rate || hand.position.iter().all(|v| v.is_finite()))
            && hand.orientation.coords.iter().all(|v| v.is_finite());
        // Rate mode reads no position, so an unreliable one holds nothing there.
        let unreliable = !rate && !hand.position_reliable && !clutch;
        if clutch || !finite || unreliable {
            self.clutched = clutch;
            // Holding: the next release re-anchors at the hand's pose then.
            self.anchor_hand = None;
            return TeleopOutput {
                clutched: clutch,
                unreliable,
                ..self.output()
            };
        }
        if rate {
            return self.rate_update(hand, dt);
        }
        let lead = self.lead(hand, now);
        // The anchor is taken on the extrapolated hand too, so turning prediction on or a
        // re-anchor while the hand moves steps nothing.
        let position = if lead > 0.0 && hand.velocity.iter().all(|v| v.is_finite()) {
            hand.position + hand.velocity * lead
        } else {
            hand.position
        };
        if self.clutched || self.anchor_hand.is_none() {
            self.clutched = false;
            self.anchor_hand = Some((position, hand.orientation));
            self.anchor_tool = self.target;
            self.rest_offset = Vector3::zeros();
            self.last_raw = None;
            self.at_rest = false;
        }
        let (p0, q0) = self.anchor_hand.unwrap_or((position, hand.orientation));
        let c = &self.config;
        let raw = self.anchor_tool.translation.vector + (position - p0) * c.translation_scale;
        let step = self.last_raw.map_or(Vector3::zeros(), |last| raw - last);
        self.last_raw = Some(raw);
        if c.hold_at_rest && hand.still && hand.calibrated {
            // What the estimator corrects at a rest is bookkeeping, not the hand's motion: the
            // target holds and the correction is kept, to be paid back as the hand moves on.
            self.rest_offset += step;
            self.at_rest = true;
            return TeleopOutput {
                resting: true,
                ..self.output()
            };
        }
        if std::mem::take(&mut self.at_rest) {
            // The turn re-anchors where the target held: a re-levelled tilt steps nothing.
            self.anchor_hand = Some((p0, hand.orientation));
            self.anchor_tool.rotation = self.target.rotation;
        }
        let pay = (PAYBACK_SHARE * step.norm()).min(self.rest_offset.norm());
        if pay > 0.0 {
            self.rest_offset -= self.rest_offset.normalize() * pay;
        }
        let (clamped_pos, clamped_by) = self.clamp(&(raw - self.rest_offset));
        let q0 = self.anchor_hand.map_or(q0, |(_, q)| q);
        let rotation = if c.map_orientation {
            let turn_world = hand.orientation * q0.inverse();
            turn_world * self.anchor_tool.rotation
        } else {
            self.anchor_tool.rotation
        };
        self.smooth_toward(&clamped_pos, &rotation, dt);
        TeleopOutput {
            clamped: clamped_by > 0.0,
            clamped_by,
            lead,
            ..self.output()
        }
    }

    /// Rate mode's tick: the hand's tilt from its neutral sets the velocity the clamped tool
    /// point moves at; the tool's orientation holds where the mode began.
    fn rate_update(&mut self, hand: &HandEstimate, dt: f64) -> TeleopOutput {
        if self.clutched || self.anchor_hand.is_none() {
            self.clutched = false;
            self.anchor_hand = Some((Vector3::zeros(), hand.orientation));
            self.anchor_tool = self.target;
            self.rate_point = self.target.translation.vector;
        }
        let (_, neutral) = self
            .anchor_hand
            .unwrap_or((Vector3::zeros(), hand.orientation));
        let velocity = self
            .config
            .rate
            .velocity(&(hand.orientation * neutral.inverse()));
        // The point is kept inside the box: pushing against a wall winds nothing up, and
        // tilting back moves away from it at once.
        let (point, clamped_by) = self.clamp(&(self.rate_point + velocity * dt));
        self.rate_point = point;
        let rotation = self.anchor_tool.rotation;
        self.smooth_toward(&point, &rotation, dt);
        TeleopOutput {
            clamped: clamped_by > 0.0,
            clamped_by,
            velocity,
            ..self.output()
        }
    }

    /// The target as it is, in the present mode, with nothing held, clamped or led.
    fn output(&self) -> TeleopOutput {
        TeleopOutput {
            base_from_tool: self.target,
            clutched: false,
            unreliable: false,
            clamped: false,
            clamped_by: 0.0,
            lead: 0.0,
            mode: self.mode,
            velocity: Vector3::zeros(),
            resting: false,
        }
    }

    /// `wanted` clamped into the workspace box, and how far the clamp moved it (0 when
    /// inside, below 1e-12 m counted as inside).
    fn clamp(&self, wanted: &Vector3<f64>) -> (Vector3<f64>, f64) {
        let c = &self.config;
        let clamped =
            Vector3::from_fn(|i, _| wanted[i].clamp(c.workspace_min[i], c.workspace_max[i]));
        let by = (clamped - wanted).norm();
        (clamped, if by > 1e-12 { by } else { 0.0 })
    }

    /// Moves the target toward `position` and `rotation` through the low-pass, one `dt` step.
    fn smooth_toward(&mut self, position: &Vector3<f64>, rotation: &UnitQuaternion<f64>, dt: f64) {
        let tau = self.config.smoothing_tau;
        // A repeated estimate (dt 0) moves a smoothed target nowhere.
        let alpha = if tau > 0.0 { dt / (tau + dt) } else { 1.0 };
        let p = self.target.translation.vector.lerp(position, alpha);
        let r = self
            .target
            .rotation
            .try_slerp(rotation, alpha, 1e-9)
            .unwrap_or(*rotation);
        self.target = Pose::from_parts(Translation3::from(p), r);
    }
}

#[cfg(test)]
mod tests;
