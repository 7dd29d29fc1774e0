//! The `full` estimator's tuning: what counts as still, how hard tilt and bias are corrected,
//! how uncertainty grows, scaled to a sensor's datasheet by [`FullOptions::for_profile`].

#[cfg(doc)]
use super::FullEstimator;
#[cfg(doc)]
use crate::estimate::HandEstimate;
use crate::estimate::zupt::ErrorPriors;
use crate::glove::{AxisCalibration, G, SensorProfile};

/// How long the rate must stay near zero and the force steady before the shown position holds,
/// ahead of the stillness window (s): two samples of the 2010 board. (At 0.2 s the estimate
/// still stepped 2.12 cm beyond the hand on the 2010 fixture before the hold; at 0.12, 1.90 —
/// on the datasheet glove, 0.90 and 0.93 cm, pauses found unchanged.)
pub const SEEMS_STOPPED_S: f64 = 0.12;

/// Position σ grown in one motion (m) beyond which the position is unreliable: a metre is more
/// than a reach, so the arm should not follow it. (At 0.5 m the datasheet glove's 3–5 s
/// motions of `motion-60s` held in 10 places.) On BROAD's recorded IMU, whose motions
/// run for tens of seconds between breaks, the position ran off by hundreds of metres.
pub const MAX_MOTION_SIGMA_M: f64 = 1.0;

/// Tuning of [`FullEstimator`]: when the hand counts as still, how hard tilt and bias are
/// corrected, the longest gap integrated. [`FullOptions::for_profile`] scales it to a sensor.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct FullOptions {
    /// Still when every sample of the window has | |f| − g | below this (m/s²)…
    pub still_accel: f64,
    /// …and |ω − bias| below this (rad/s).
    pub still_gyro: f64,
    /// Stillness window (s).
    pub still_window: f64,
    /// …and the mean force within this of where gravity is expected (m/s²)…
    pub still_direction: f64,
    /// …or quiet for this long (s).
    pub trust_quiet: f64,
    /// Complementary-filter gain towards the accelerometer tilt (1/s) while still, and during
    /// motion when |f| is within `tilt_gate` of g.
    pub kp_still: f64,
    /// The same gain during motion (1/s), applied only within `tilt_gate` and once a motion has
    /// gone on for `LONG_MOTION_S` (2 s) without a rest: linear acceleration pulls the tilt off, so
    /// it only pays where the gyro's drift has had long enough to cost more.
    pub kp_moving: f64,
    /// How close |f| must be to the rest |f| for `kp_moving` to apply (fraction of g).
    pub tilt_gate: f64,
    /// Gyro-bias learning rate while still (1/s).
    pub bias_rate: f64,
    /// Learn a start-frame acceleration bias from each ZUPT (fraction of the constant part of
    /// the error model). Off by default: the model finds each motion's constant error itself,
    /// and carrying it into the next motion as a bias made mixed motion drift more (as shipped,
    /// mean of 14 seeds: 6.4 cm/min at 0.5, 4.4 at 0).
    pub accel_bias_gain: f64,
    /// Longest time step integrated (s).
    pub max_gap: f64,
    /// Calibration: the first this-many seconds of stillness set the initial tilt and bias.
    pub initial_rest: f64,
    /// Uncertainty model: how fast heading error grows while nothing corrects it (rad/s, 1σ)…
    pub heading_rate_sigma: f64,
    /// …and per radian turned (scale and cross-axis errors, fraction).
    pub turn_sigma: f64,
    /// Acceleration error during a motion (m/s², 1σ): what integrates into position error.
    pub accel_sigma: f64,
    /// How much the sensor's errors move gravity's direction per radian turned since the last
    /// rest (m/s²/rad): the accelerometer offset turning with the hand, the gyro's scale and
    /// cross-axis errors tilting the estimate. A quiet window may point this much further from
    /// where gravity is expected. Without it, a datasheet glove missed the 0.4 s pause of a
    /// reach that turned 40° and tilted 20°.
    pub turn_leak: f64,
    /// …and its magnitude (m/s²/rad): the offset's projection on gravity changes as the hand
    /// turns, and scale errors weigh the axes differently.
    pub norm_leak: f64,
    /// The sizes of the causes a rest's error model weighs (see `zupt`).
    pub zupt_priors: ErrorPriors,
    /// How long the hand must seem stopped (rate near zero, force steady) before the shown
    /// position holds until a rest is found (s): `SEEMS_STOPPED_S` (0.12 s) without a full gyro, the
    /// stillness window with one. With a full gyro the tilt is tracked in motion, so a quiet
    /// window is a rest unless gravity reads off (after a turn, until the 1 s fallback), and a
    /// hand accelerating steadily is quiet too: held from 0.12 s, the demo's calibrated
    /// datasheet glove lagged its hand (RMS 1.6 → 3.7 mm, largest error 4 → 26 mm); from the
    /// window, 2.1 and 15.5 mm. Not held at all, the datasheet glove's endpoints on
    /// `reach-turn-lift` were 5.9 cm off on average, worst 12.1 (14 seeds); held, 2.4 and 5.3.
    pub seems_stopped: f64,
    /// The orientation reported is VQF's (see `attitude`), for gloves with a full gyro;
    /// otherwise that of the complementary filter above (`kp_still`, `kp_moving`, `bias_rate`),
    /// for the 2010 board's single yaw gyro.
    pub vqf: bool,
    /// Position σ grown since the last rest (m) beyond which position is unreliable: the shown
    /// position holds there and the next rest re-anchors it (see
    /// [`HandEstimate::position_reliable`]).
    pub max_motion_sigma: f64,
    /// The glove's nominal sample rate (Hz), which the filters that find a rest under a
    /// tremor are built for.
    pub rate_hz: f64,
}

impl FullOptions {
    /// Thresholds scaled to a sensor's noise and resolution.
    pub fn for_profile(p: &SensorProfile) -> Self {
        // The coarsest count of a sensor's axes, in its unit.
        let coarsest = |axes: &[Option<AxisCalibration>; 3]| {
            axes.iter()
                .flatten()
                .map(|a| 1.0 / a.per_unit)
                .fold(0.0, f64::max)
        };
        let (accel_step, gyro_step) = (coarsest(&p.accel), coarsest(&p.gyro));
        let full_gyro = p.gyro.iter().all(Option::is_some);
        // Long enough that a slow reach's nearly constant mid-course velocity still shows a
        // change of acceleration inside the window.
        let still_window = (10.0 / p.rate_hz).max(0.25);
        Self {
            still_accel: (6.0 * p.noise.accel_noise).max(2.0 * accel_step).max(0.03),
            still_gyro: (6.0 * p.noise.gyro_noise)
                .max(2.0 * gyro_step)
                .max(0.5f64.to_radians()),
            still_window,
            still_direction: (6.0 * p.noise.accel_noise)
                .max(2.0 * accel_step)
                .max(G * 0.5f64.to_radians().sin()),
            // Without a full gyro the tilt is unobserved while moving, so a quiet hand is trusted
            // at once and pulled to the accelerometer's tilt fast.
            trust_quiet: if full_gyro { 1.0 } else { 0.0 },
            kp_still: if full_gyro { 2.0 } else { 10.0 },
            kp_moving: if full_gyro { 0.2 } else { 0.0 },
            tilt_gate: 0.005,
            bias_rate: 0.5,
            accel_bias_gain: 0.0,
            max_gap: (5.0 / p.rate_hz).max(0.1),
            initial_rest: 0.5,
            // The gyro bias is relearnt at every rest: what is left is its walk over the few
            // seconds between rests and the noise of its estimate. (Measured on datasheet
            // gloves: a median heading error of 0.12°; a σ grown from the warm-up drift and
            // every degree turned said 2.7°.)
            heading_rate_sigma: (p.noise.gyro_bias_walk * 5f64.sqrt())
                .max(p.noise.gyro_noise / (p.rate_hz * 0.5).sqrt())
                .max(gyro_step / 100.0),
            turn_sigma: p.noise.scale_error + p.noise.cross_axis / 2.0,
            // An accelerometer offset the tilt no longer absorbs once the hand has turned, and
            // a tilt error of ~1 mrad leaking gravity in.
            accel_sigma: p.noise.accel_bias + G * 1e-3 + accel_step / 4.0,
            // 2σ of the offset, 1σ of the gyro's errors: the direction test guards against the
            // peak of a smooth acceleration, which is steady only while the hand does not turn.
            turn_leak: 2.0
                * (p.noise.accel_bias + G * (p.noise.scale_error + p.noise.cross_axis / 2.0)),
            norm_leak: p.noise.accel_bias + G * p.noise.scale_error,
            seems_stopped: if full_gyro {
                still_window
            } else {
                SEEMS_STOPPED_S
            },
            zupt_priors: if full_gyro {
                ErrorPriors::for_sensor(p.noise.accel_bias, accel_step)
            } else {
                ErrorPriors::without_full_gyro()
            },
            vqf: full_gyro,
            max_motion_sigma: MAX_MOTION_SIGMA_M,
            rate_hz: p.rate_hz,
        }
    }
}
