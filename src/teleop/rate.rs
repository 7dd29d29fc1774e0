//! Rate mode: the hand's tilt from a neutral pose drives the tool's velocity, as a
//! joystick drives an assistive arm (Kinova JACO's translation mode: tilt the stick to move
//! in the plane, twist it to move up and down).
//!
//! Why a second mode: position mode double-integrates the accelerometer, so its target carries
//! the estimator's position drift (centimetres a minute with a datasheet glove, metres with a
//! tremor that hides every rest). Rate mode reads the orientation only — which the estimator
//! holds to about a degree, levelled by gravity at every sample — so nothing can drift while
//! the hand is held at neutral. The trade-off is the user's: a velocity command is slower to
//! aim than a position one, and the arm moves only while the hand is held tilted.
//!
//! - Pitch (fingers down / up, about the start frame's y axis) moves the tool forward / back
//!   (x), roll (about x) sideways (right side down moves right, −y), twist (about the
//!   vertical, counter-clockwise seen from above) up (+z).
//! - Within the dead band nothing moves: the hand's rest jitter, a filtered tremor's residue
//!   and the heading's slow gyro drift stay below it. Past it the speed grows by `gain` per
//!   degree, up to `max_speed` (the whole vector's, not per axis).
//! - Back to neutral stops at once: the velocity is the present tilt's, with no memory, so the
//!   target stops within the mapping's smoothing (a 30 ms low-pass by default).
//!
//! The twist axis uses the heading, which a 6-axis glove integrates from its gyro alone; the
//! estimator relearns the gyro's bias at each rest, so what drifts stays well inside the dead
//! band (on a real recorded IMU, held in whatever pose for 8–30 s, the estimate turned by at
//! most 0.5°). A user who finds it drifting re-takes the neutral with the clutch.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::MappingError;

/// Which way the hand drives the tool.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum TeleopMode {
    /// The tool follows the hand's displacement (and turn) since the anchor.
    #[default]
    Position,
    /// The hand's tilt from a neutral pose sets the tool's velocity; the tool's orientation
    /// holds (see the module docs).
    Rate,
}

impl TeleopMode {
    /// The names `--mode` takes.
    pub const NAMES: &'static [&'static str] = &["position", "rate"];

    /// `position` or `rate`.
    pub fn parse(text: &str) -> Result<Self, MappingError> {
        match text {
            "position" => Ok(Self::Position),
            "rate" => Ok(Self::Rate),
            other => Err(MappingError::Mode {
                given: other.to_string(),
            }),
        }
    }

    /// Its name: `position`, `rate`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Position => "position",
            Self::Rate => "rate",
        }
    }

    /// The other mode (what the mode gesture switches to).
    pub fn other(self) -> Self {
        match self {
            Self::Position => Self::Rate,
            Self::Rate => Self::Position,
        }
    }
}

/// The mapping's mode taking effect (`/assist`): at the start, or switched by the gesture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ModeChange {
    /// Session time (s): the sample that started the session or completed the gesture.
    pub t: f64,
    /// The mode from then on.
    pub mode: TeleopMode,
    /// Why.
    pub cause: ModeChangeCause,
}

/// Why the mode is what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ModeChangeCause {
    /// The session started in it (`mapping.mode`).
    Start,
    /// Two clutch taps switched to it.
    Gesture,
}

impl ModeChange {
    /// A line for `/log` and a terminal: `mode: rate (two clutch taps)`.
    pub fn describe(&self) -> String {
        let why = match self.cause {
            ModeChangeCause::Start => "at the start",
            ModeChangeCause::Gesture => "two clutch taps",
        };
        format!("mode: {} ({why})", self.mode.name())
    }
}

/// Rate mode's law: dead band, gain and top speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RateConfig {
    /// Tilt (or twist) from neutral that moves nothing (degrees, per axis).
    pub dead_band_deg: f64,
    /// Tool speed per degree past the dead band (m/s per degree).
    pub gain: f64,
    /// The tool's top speed (m/s), for the whole velocity vector.
    pub max_speed: f64,
}

impl Default for RateConfig {
    /// 8° dead band (a parkinsonian tremor rolls the wrist by about 4°, and what the
    /// canceller leaves of it is well under that), 1 cm/s per degree past it, 12 cm/s top
    /// speed (reached at 20° of tilt).
    fn default() -> Self {
        Self {
            dead_band_deg: 8.0,
            gain: 0.01,
            max_speed: 0.12,
        }
    }
}

impl RateConfig {
    /// Checks every field: finite, a dead band in [0°, 45°), a positive gain and top speed
    /// (at most 1 m/s).
    pub fn validate(&self) -> Result<(), MappingError> {
        let field = |name: &'static str, value: f64, wanted: &'static str| {
            Err(MappingError::Field {
                field: name,
                value,
                wanted,
            })
        };
        if !(self.dead_band_deg.is_finite() && (0.0..45.0).contains(&self.dead_band_deg)) {
            return field("rate.dead_band_deg", self.dead_band_deg, "in [0, 45)");
        }
        if !(self.gain.is_finite() && self.gain > 0.0) {
            return field("rate.gain", self.gain, "positive");
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0 && self.max_speed <= 1.0) {
            return field("rate.max_speed", self.max_speed, "in (0, 1] m/s");
        }
        Ok(())
    }

    /// The tool velocity (m/s, in the start frame's axes, which the mapping takes as the
    /// base's) for a hand turned by `turn` from its neutral pose (world axes: `hand ·
    /// neutral⁻¹`).
    pub fn velocity(&self, turn: &UnitQuaternion<f64>) -> Vector3<f64> {
        let tilt = turn.scaled_axis().map(f64::to_degrees);
        let past = |deg: f64| deg.signum() * (deg.abs() - self.dead_band_deg).max(0.0) * self.gain;
        let v = Vector3::new(past(tilt.y), -past(tilt.x), past(tilt.z));
        let speed = v.norm();
        if speed > self.max_speed {
            v * (self.max_speed / speed)
        } else {
            v
        }
    }

    /// The tilt (degrees past neutral, on one axis) that asks for `speed` (m/s, below
    /// `max_speed`): what a user holds to move at that speed.
    pub fn tilt_for(&self, speed: f64) -> f64 {
        speed.signum() * (self.dead_band_deg + speed.abs().min(self.max_speed) / self.gain)
    }
}

/// Where a hand's turns ask the tool to go in rate mode: the law's velocity for the hand's
/// turn from its first pose (the neutral), integrated over the hand's samples. It is what a
/// hand "moved" the tool by, in rate mode, as its displacement (times the scale) is in
/// position mode: phantom motion is the target's motion beyond it.
#[derive(Clone, Copy, Debug, Default)]
pub struct RateTrack {
    neutral: Option<UnitQuaternion<f64>>,
    last: Option<(f64, Vector3<f64>)>,
    point: Vector3<f64>,
}

impl RateTrack {
    /// The hand at `orientation` at time `t` (s, in order): the point so far, with the
    /// velocity asked since the last sample held over the step.
    pub fn add(
        &mut self,
        law: &RateConfig,
        t: f64,
        orientation: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        let neutral = *self.neutral.get_or_insert(*orientation);
        let velocity = law.velocity(&(orientation * neutral.inverse()));
        if let Some((t0, v0)) = self.last {
            self.point += v0 * (t - t0).max(0.0);
        }
        self.last = Some((t, velocity));
        self.point
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turn(axis: Vector3<f64>, deg: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(axis * deg.to_radians())
    }

    #[test]
    fn the_dead_band_holds_and_past_it_each_axis_moves_its_way() {
        let c = RateConfig::default();
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            assert_eq!(c.velocity(&turn(axis, 7.9)), Vector3::zeros());
            assert_eq!(c.velocity(&turn(axis, -7.9)), Vector3::zeros());
        }
        // Fingers down (about +y) → forward; 13° is 5° past the band → 5 cm/s.
        let v = c.velocity(&turn(Vector3::y(), 13.0));
        assert!((v - Vector3::new(0.05, 0.0, 0.0)).norm() < 1e-12, "{v}");
        // Right side down (about +x) → right (−y).
        let v = c.velocity(&turn(Vector3::x(), 10.0));
        assert!((v - Vector3::new(0.0, -0.02, 0.0)).norm() < 1e-12, "{v}");
        // Counter-clockwise twist → up; clockwise → down.
        assert!(c.velocity(&turn(Vector3::z(), 12.0)).z > 0.039);
        assert!(c.velocity(&turn(Vector3::z(), -12.0)).z < -0.039);
    }

    #[test]
    fn the_top_speed_caps_the_whole_vector_and_tilt_for_inverts_the_law() {
        let c = RateConfig::default();
        let v = c.velocity(&turn(Vector3::new(1.0, 1.0, 0.0).normalize(), 60.0));
        assert!((v.norm() - c.max_speed).abs() < 1e-12);
        for speed in [0.0, 0.01, -0.05, 0.1] {
            let deg = c.tilt_for(speed);
            let v = c.velocity(&turn(Vector3::y(), deg));
            assert!((v.x - speed).abs() < 1e-9, "{speed}: {v}");
        }
    }

    #[test]
    fn a_track_integrates_what_the_turns_ask_and_a_turn_inside_the_band_asks_nothing() {
        let law = RateConfig::default();
        let mut track = RateTrack::default();
        let tilted = turn(Vector3::new(0.0, 1.0, 0.0), 13.0) * turn(Vector3::z(), 30.0);
        let neutral = turn(Vector3::z(), 30.0);
        // 1 s at neutral (a heading of 30° is the neutral), 2 s at 13° pitch (5 cm/s), 1 s
        // back inside the band: 10 cm forward.
        for i in 0..=400 {
            let t = i as f64 * 0.01;
            let q = if (1.0..3.0).contains(&t) {
                tilted
            } else if t < 1.0 {
                neutral
            } else {
                turn(Vector3::y(), 5.0) * neutral
            };
            track.add(&law, t, &q);
        }
        assert!(
            (track.point - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-3,
            "{}",
            track.point
        );
    }

    #[test]
    fn modes_parse_and_a_bad_law_names_its_field() {
        assert_eq!(TeleopMode::parse("rate").unwrap(), TeleopMode::Rate);
        assert_eq!(TeleopMode::Rate.other(), TeleopMode::Position);
        let e = TeleopMode::parse("joystick").unwrap_err().to_string();
        assert!(e.contains("joystick") && e.contains("position"), "{e}");
        let bad = RateConfig {
            gain: -1.0,
            ..RateConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("rate.gain") && e.contains("-1"), "{e}");
        assert!(RateConfig::default().validate().is_ok());
    }
}
