//! Why a session cannot run: the world, the input, or one of the session's options, named.

use super::{MAX_TAIL_S, PACE_RANGE};
use crate::glove::synthetic::{MAX_REACH_M, MAX_SLOWDOWN, MIN_REACH_M};
use crate::robot::RobotError;
use crate::world::WorldError;

/// Why a session cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The scene or the robot cannot be built into a world.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The input's scenario is not usable.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The input's teleop mapping is not usable.
    #[error(transparent)]
    Mapping(#[from] crate::teleop::MappingError),
    /// A synthetic hand's tremor out of range.
    #[error(transparent)]
    Tremor(#[from] crate::glove::synthetic::TremorError),
    /// The glove's calibration is not usable (implausible, or for another profile).
    #[error(transparent)]
    Calibration(#[from] crate::glove::SensorCalibrationError),
    /// The control rate is below 1 Hz or above the physics rate.
    #[error("control rate {hz} Hz must be between 1 Hz and the physics rate ({physics_hz} Hz)")]
    ControlRate {
        /// The control rate asked (Hz).
        hz: f64,
        /// The scene's physics rate (Hz).
        physics_hz: f64,
    },
    /// The scene's safety layer cannot be built for the robot (its clearance guard).
    #[error("the safety layer: {0}")]
    Safety(#[source] RobotError),
    /// A pace outside [`PACE_RANGE`].
    #[error(
        "pace {pace} must be between {} and {} (1 = real time)",
        PACE_RANGE.start(),
        PACE_RANGE.end()
    )]
    Pace {
        /// The pace asked (1 = real time).
        pace: f64,
    },
    /// A duration that is not a positive number of seconds.
    #[error("duration {seconds} s must be a positive number of seconds")]
    Duration {
        /// The duration asked (s).
        seconds: f64,
    },
    /// A tail that is not finite or longer than [`MAX_TAIL_S`].
    #[error("tail {seconds} s must be at most {MAX_TAIL_S} s")]
    Tail {
        /// The tail asked (s).
        seconds: f64,
    },
    /// A synthetic glove's condition (error scale, added latency, sample loss) out of range.
    #[error("glove {field} {value} must be between 0 and {max}")]
    GloveCondition {
        /// The condition, with its unit where it has one (`error_scale`, `latency (s)`,
        /// `sample_loss`).
        field: &'static str,
        /// The value given.
        value: f64,
        /// Its largest accepted value.
        max: f64,
    },
    /// A rest before the scenario that is not finite or out of range.
    #[error("rest {seconds} s must be between 0 and {max} s")]
    Rest {
        /// The rest asked (s).
        seconds: f64,
        /// The longest rest accepted (s).
        max: f64,
    },
    /// A synthetic hand's aim that is not finite or too far off.
    #[error("aim ({:.3}, {:.3}) m must be finite and within 0.2 m each way", aim[0], aim[1])]
    Aim {
        /// The aim given (m, world x and y).
        aim: [f64; 2],
    },
    /// A synthetic hand's range or slowdown outside what the model allows.
    #[error(
        "a hand's reach {reach:?} must be within {MIN_REACH_M} … {MAX_REACH_M} m (or none) and its slowdown {slowdown} within 1 … {MAX_SLOWDOWN} (seconds per second of script)"
    )]
    HandLimits {
        /// The reach given (m).
        reach: Option<f64>,
        /// The slowdown given.
        slowdown: f64,
    },
    /// A recorded calibration applied at a time that is not finite.
    #[error("a calibration applied at t = {t} s")]
    CalibrationTime {
        /// The time recorded (s).
        t: f64,
    },
}
