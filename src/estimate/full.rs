//! `full`: 3D strapdown inertial navigation for the glove, live (causal).
//!
//! - Orientation reported: VQF's, for a glove with a full gyro (see `attitude`: on a real IMU
//!   it reads the tilt 4× better than the filter below).
//! - Navigation orientation (what position is integrated with, and the 2010 board's reported
//!   one): quaternion integration of the bias-corrected gyro, with a Mahony-style
//!   complementary correction towards the accelerometer's gravity direction, applied only when
//!   the specific force is close to 1 g (otherwise it is mostly linear acceleration).
//! - Gyro bias: estimated while the hand is still (the gyro should read zero then); in long
//!   motions, VQF's estimate in motion.
//! - Stillness: judged against thresholds learnt from the glove's own noise at rest (see
//!   `noise`), never below the profile's.
//! - Position reliability: a motion too long without a rest for its σ holds the position and
//!   says so (see `uncertainty`).
//! - Position: gravity removed in the start frame, trapezoidal double integration.
//! - Zero-velocity updates: when the hand is still for a short window, velocity is set to zero.
//!   The velocity error that reveals and the acceleration error the rest reads (true linear
//!   acceleration is zero then) go through [`super::zupt`]'s error model — a constant error, a
//!   ramp, and the body-frame accelerometer offset turning with the hand — for the position
//!   error the motion left. (Taken as a constant acceleration error, `v_err·T/2`, mixed motion
//!   drifted 15.3 cm/min as shipped and 3.5 calibrated, mean of 14 seeds; with the model 4.4
//!   and 0.8.) The correction is not applied in one sample: it is spread over
//!   [`ZUPT_SPREAD_S`], at most [`MAX_CORRECTION_SPEED`] and [`MAX_CORRECTION_STEP_M`] per
//!   sample. Applied at once, datasheet-grade sensors made 175 of 385 corrections step the
//!   estimate by over 5 cm, the largest 215 cm: a lunge of the tool target in teleop.
//! - A rest begins where the window that found it began: that window was quiet from its first
//!   sample, so what the integration added since is gravity leaking in through the motion's
//!   tilt error, taken back exactly, and the error model explains the motion before it. And a
//!   hand that seems stopped (quiet for [`FullOptions::seems_stopped`]) holds the shown
//!   position until a rest is found (or the motion goes on, and the hidden displacement comes
//!   back spread).
//!   Both matter where the window is long: the 2010 board's 0.67 s window let the live
//!   estimate run off at 41 cm/s while the lifted hand held, and the 2010 fixture ended 14.2 cm
//!   off live (now 7.7); at 200 Hz (0.25 s) they change little (14 datasheet seeds: reach
//!   endpoints 2.11 → 1.84 cm worst-case mean, drift in mixed motion 3.40 → 3.97 cm/min).
//! - The accelerometer offset is learnt from the rests after turns: each rest's error model
//!   gives the body-frame offset's posterior for its motion, the motions' likelihoods are
//!   summed, and the fused offset is taken off every reading from then on — the tilt the next
//!   rest corrects to is then gravity's, not gravity plus the offset. (As shipped, 14 seeds:
//!   orientation 1.12° → 1.08° RMS, mixed-motion drift 4.4 → 3.4 cm/min.) Only gloves with a
//!   full gyro: the 2010 board's turns are yaw only and leave the offset unobserved.
//! - Stillness after a turn: the accelerometer offset turns with the hand and the gyro's errors
//!   tilt the estimate, so gravity reads off where it is expected in magnitude and direction;
//!   the tolerances grow with the angle turned since the last rest (`turn_leak`, `norm_leak`).
//!   Pauses of 0.3 s or more found: 94.5 % → 99.7 % as shipped (14 seeds).
//! - Rests audited (see `audit`): a strapdown on the gyro alone from the last rest, against
//!   gravity as that rest read it, tells a slow reach from a rest; a rest it says moved is a
//!   motion from where it began. (A 20 cm reach in 3 s was taken for a rest: 124–128 mm RMS
//!   off; audited, 4–12.) Dormant on a glove far noisier than its profile, as BROAD's.
//! - Missing gyro axes (the 2010 glove has only z): those rates are taken as zero; tilt then
//!   comes from the accelerometer when still, yaw from the single gyro.
//! - Gaps: a time step that is non-positive or longer than `max_gap` freezes the integration
//!   for that sample instead of integrating garbage.

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

use super::zupt::MotionShape;

mod attitude;
mod audit;
mod noise;
mod options;
mod rest;
#[cfg(test)]
mod test_streams;
mod tremor;
mod uncertainty;
use super::{Estimator, HandEstimate};
use crate::glove::{G, GloveSample};
pub use options::FullOptions;

/// How long a zero-velocity update's position correction is spread over (s): about one
/// stillness window, so that the estimate has settled by the time a hold is over.
pub const ZUPT_SPREAD_S: f64 = 0.25;
/// Fastest a correction moves the estimate (m/s): 5 mm per sample at 200 Hz, under the 1 cm a
/// teleop target may step between two samples beyond what the hand moved…
pub const MAX_CORRECTION_SPEED: f64 = 1.0;
/// …and never more than this in one sample (m), however slow the glove: the 2010 board's
/// 15 Hz would otherwise step 6.6 cm. (At 2 cm, a correction plus the hand's own motion stepped
/// the 2010 fixture's live estimate 2.12 cm beyond the hand; at 1.5, 1.90.)
pub const MAX_CORRECTION_STEP_M: f64 = 0.015;

/// How long a motion must go on without a rest before the accelerometer corrects the tilt
/// during it (s). Applied from the start of every motion, the correction cost a reach 0.17° of
/// orientation and the demo's hand 2 mm of RMS; on a 6 s circle it saved 0.1°.
pub const LONG_MOTION_S: f64 = 2.0;

/// How long the rate must stay near zero and the force steady for a rest to be taken even
/// where gravity's magnitude reads off the reference (s): a rest is recognised within 1 s.
pub const REST_ADAPT_S: f64 = 0.5;
/// Largest shift of the rest reference |f| accepted that way, as a fraction of g: scale and
/// cross-axis errors of a datasheet part move it by well under 2 %; a steady force 5 % off 1 g
/// is a hand accelerating steadily, not resting.
pub const MAX_REST_SHIFT: f64 = 0.05;

/// The `full` estimator: 3D strapdown with tilt correction, gyro-bias learning and ZUPT,
/// causal (see the module docs).
pub struct FullEstimator {
    o: FullOptions,
    q: UnitQuaternion<f64>,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    v: Vector3<f64>,
    p: Vector3<f64>,
    last_t: Option<f64>,
    last_accel: Vector3<f64>,
    /// Recent samples: time, specific force, whether the rate was near zero, and the
    /// start-frame linear acceleration.
    window: VecDeque<(f64, Vector3<f64>, bool, Vector3<f64>)>,
    was_still: bool,
    moving_since: f64,
    /// Since when the error model explains the motion's drift, and the rotation integrals
    /// since then, for the rest that ends it: the motion's start, or where a re-anchoring or
    /// the end of a hold under a tremor already took what came before.
    error_since: f64,
    shape: MotionShape,
    // Initial alignment.
    aligned: bool,
    rest_start: Option<f64>,
    quiet_since: Option<f64>,
    last_omega: Option<Vector3<f64>>,
    /// |f| at the initial rest: the stillness reference, since scale errors move it off 1 g.
    g_ref: f64,
    /// Position correction of the last zero-velocity updates not applied yet, and the rate it
    /// is applied at (m/s).
    pending: Vector3<f64>,
    pending_rate: f64,
    /// Since when, and from what specific force, the rate has been near zero and the force
    /// within `still_accel` of it: a hand that seems to have stopped, before a full window
    /// can say so.
    quiet_anchor: Option<(f64, Vector3<f64>)>,
    /// The displacement integrated while the hand seemed stopped, not shown (m): a rest, once
    /// found, takes it back as leaked; a motion shows it again, spread like a correction.
    hidden: Vector3<f64>,
    /// Since when the rate has been near zero and the force steady, whatever its magnitude.
    steady_since: Option<f64>,
    sigma: uncertainty::Sigma,
    /// The body-frame accelerometer offset learnt from the rests after turns (m/s²), taken off
    /// every reading; and the information the motions gave on it (their likelihoods summed:
    /// precision and precision-weighted mean).
    accel_offset: Vector3<f64>,
    offset_info: nalgebra::Matrix3<f64>,
    offset_eta: Vector3<f64>,
    /// Whether the offset is given (offline's second pass) rather than learnt.
    offset_fixed: bool,
    /// The orientation the last rest ended at: the tilt was corrected there.
    rest_orientation: UnitQuaternion<f64>,
    /// The orientation `g_ref` was read at.
    g_ref_orientation: UnitQuaternion<f64>,
    /// The inverse of the orientation the initial alignment found.
    aligned_from_start: UnitQuaternion<f64>,
    /// VQF, where the glove has a full gyro, from the end of the start rest: the orientation
    /// reported, and the gyro bias in long motions.
    attitude: Option<attitude::Attitude>,
    /// What rest looks like for this glove, and the profile's stillness thresholds (force,
    /// rate), the floor of those it implies.
    noise: noise::RestNoise,
    floors: (f64, f64),
    /// Where the shown position holds while the position is unreliable (a motion whose σ grew
    /// past `max_motion_sigma`): where it then was; `None` while it is reliable.
    held: Option<Vector3<f64>>,
    /// The acceleration error the rests revealed (m/s², RMS over motions, a recent motion
    /// weighing most): each rest's leftover velocity over the motion's length. A real glove's
    /// errors in motion can be ten times what its datasheet implies (on BROAD, tilt errors of
    /// a degree leak 0.2 m/s² of gravity in), and σ must say so.
    observed_accel_error: f64,
    /// The shown position where the current motion began (m).
    motion_start: Vector3<f64>,
    /// The gyro offset the start rest measured (rad/s).
    start_gyro_offset: Vector3<f64>,
    /// The shown position is on its way back to where an unreliable motion began.
    returning: bool,
    /// How much noisier than its profile the glove read in the start rest (≥ 1): its errors in
    /// motion are taken as that much larger until a rest measures them.
    noise_ratio: f64,
    /// Rests under a tremor, which the window never finds still (none on a glove too slow to
    /// see one).
    tremor: Option<tremor::TremorRests>,
    /// Rests audited on the gyro alone (see `audit`).
    audit: audit::Audit,
}

impl FullEstimator {
    /// A fresh estimator; the first `initial_rest` seconds of samples are taken as rest for the
    /// initial alignment, and the pose stays the start pose until then.
    pub fn new(options: FullOptions) -> Self {
        Self {
            o: options,
            q: UnitQuaternion::identity(),
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            v: Vector3::zeros(),
            p: Vector3::zeros(),
            last_t: None,
            last_accel: Vector3::zeros(),
            window: VecDeque::new(),
            was_still: true,
            moving_since: 0.0,
            error_since: 0.0,
            shape: MotionShape::default(),
            aligned: false,
            rest_start: None,
            g_ref: G,
            quiet_since: None,
            last_omega: None,
            pending: Vector3::zeros(),
            pending_rate: 0.0,
            quiet_anchor: None,
            hidden: Vector3::zeros(),
            steady_since: None,
            sigma: uncertainty::Sigma::default(),
            accel_offset: Vector3::zeros(),
            offset_info: nalgebra::Matrix3::zeros(),
            offset_eta: Vector3::zeros(),
            offset_fixed: false,
            rest_orientation: UnitQuaternion::identity(),
            g_ref_orientation: UnitQuaternion::identity(),
            aligned_from_start: UnitQuaternion::identity(),
            attitude: None,
            noise: noise::RestNoise::default(),
            floors: (options.still_accel, options.still_gyro),
            held: None,
            noise_ratio: 1.0,
            motion_start: Vector3::zeros(),
            start_gyro_offset: Vector3::zeros(),
            returning: false,
            observed_accel_error: 0.0,
            tremor: tremor::TremorRests::for_rate(options.rate_hz),
            audit: audit::Audit::default(),
        }
    }

    /// The magnitude of the specific force measured at the initial rest (m/s²): gravity as this
    /// accelerometer reads it, scale errors included (standard gravity until aligned).
    pub fn rest_gravity(&self) -> f64 {
        self.g_ref
    }

    /// The same estimator with the accelerometer offset given, not learnt: offline's second
    /// pass, with what the whole stream taught the first.
    pub fn with_accel_offset(mut self, offset: Vector3<f64>) -> Self {
        self.accel_offset = offset;
        self.offset_fixed = true;
        self
    }

    /// The body-frame accelerometer offset learnt so far (m/s²), taken off every reading.
    pub fn accel_offset(&self) -> Vector3<f64> {
        self.accel_offset
    }

    /// The orientation position is integrated with (`start_from_hand`), which may differ from
    /// the one reported (see `shown_orientation`).
    pub fn nav_orientation(&self) -> UnitQuaternion<f64> {
        self.q
    }

    /// The gyro offset the start rest measured (rad/s, body frame; 0 until it ends and on
    /// axes the glove lacks).
    pub fn start_gyro_offset(&self) -> Vector3<f64> {
        self.start_gyro_offset
    }

    /// The current gyro-bias estimate (rad/s, body frame); 0 on axes the glove lacks.
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.gyro_bias
    }

    /// The orientation reported: VQF's where the glove has a full gyro and the start rest is
    /// over, else the navigation orientation `q` that position is integrated with. Two tracks
    /// because each is better at its own job: on BROAD's recorded IMU, reporting `q` (gyro
    /// alone in the first 2 s of each motion, the tilt pulled to the accelerometer at rest) read
    /// the inclination 0.84° RMS off where VQF reads 0.73°, worst in fast rotations, where a
    /// real gyro's scale error builds up within a turn; for position, gyro-only strapdown in a
    /// short motion leaks no motion acceleration into the tilt, which VQF's 3 s force filter
    /// does (0.155° after a noise-free 20 cm reach).
    fn shown_orientation(&self) -> UnitQuaternion<f64> {
        match &self.attitude {
            Some(a) if self.aligned => a.start_from_hand(),
            _ => self.q,
        }
    }

    fn estimate(&self, t: f64, still: bool, zupt: bool) -> HandEstimate {
        HandEstimate {
            t,
            position: self.held.unwrap_or(self.p - self.hidden),
            orientation: self.shown_orientation(),
            velocity: self.v,
            still,
            zupt,
            calibrated: self.aligned,
            position_sigma: Some(self.position_sigma()),
            heading_sigma: Some(self.heading_sigma()),
            position_reliable: self.held.is_none(),
        }
    }

    /// Initial alignment from the first rest: tilt from the mean specific force (yaw stays 0,
    /// the start frame's definition), gyro bias from the mean rate.
    fn align(&mut self, s: &GloveSample) -> bool {
        let start = *self.rest_start.get_or_insert(s.t);
        self.noise.add_start(&s.accel, &s.gyro);
        if s.t - start < self.o.initial_rest {
            return false;
        }
        self.noise.end_start();
        self.update_thresholds();
        self.noise_ratio = self.noise.accel_ratio(self.floors.0);
        let (n, f, bias) = self.noise.start_means();
        self.g_ref = f.norm();
        if let Some(tilt) = UnitQuaternion::rotation_between(&f, &Vector3::z()) {
            self.q = tilt;
        }
        self.aligned_from_start = self.q.inverse();
        self.rest_orientation = self.q;
        self.g_ref_orientation = self.q;
        self.gyro_bias = Vector3::from_fn(|i, _| if s.gyro_axes[i] { bias[i] } else { 0.0 });
        self.start_gyro_offset = self.gyro_bias;
        if self.o.vqf && s.gyro_axes.iter().all(|&a| a) && n > 1 {
            let period = (s.t - start) / (n - 1) as f64;
            if period > 0.0 && period.is_finite() {
                self.attitude = Some(attitude::Attitude::new(period, self.gyro_bias, &self.q, &f));
            }
        }
        self.aligned = true;
        true
    }

    /// Starts the error model's motion at `t`: the drift the next rest explains grows from here.
    fn start_error_model(&mut self, t: f64) {
        self.error_since = t;
        self.shape = MotionShape::new(self.q.to_rotation_matrix().into_inner());
    }

    /// Whether the motion has gone on for [`LONG_MOTION_S`] without a rest. A slow motion an
    /// audit found is never long: its tilt is the gyro's, the force tilts with its push.
    fn long_motion(&self, t: f64) -> bool {
        t - self.moving_since > LONG_MOTION_S && self.audit.slow.is_none()
    }

    /// The stillness thresholds for what this glove showed at rest (see `noise`).
    fn update_thresholds(&mut self) {
        self.o.still_accel = self.noise.accel_threshold(self.floors.0);
        self.o.still_gyro = self.noise.gyro_threshold(self.floors.1);
    }

    /// Orientation: learns the gyro bias while still, integrates rate plus tilt correction.
    fn integrate_orientation(
        &mut self,
        s: &GloveSample,
        f: Vector3<f64>,
        omega: Vector3<f64>,
        f_norm: f64,
        still: bool,
        dt: f64,
    ) {
        let mut correction = Vector3::zeros();
        let kp = if still {
            self.o.kp_still
        } else if (f_norm - self.g_ref).abs() < self.o.tilt_gate * G && self.long_motion(s.t) {
            self.o.kp_moving
        } else {
            0.0
        };
        if kp > 0.0 && f_norm > 1e-6 {
            let up_measured = f / f_norm;
            let up_estimated = self.q.inverse() * Vector3::z();
            correction = up_measured.cross(&up_estimated) * kp;
        }
        if still {
            let rate = self.o.bias_rate * dt;
            for i in 0..3 {
                if s.gyro_axes[i] {
                    self.gyro_bias[i] += (s.gyro[i] - self.gyro_bias[i]) * rate.min(1.0);
                }
            }
        }
        // Rotating the body by +k (f × v) turns the estimated up direction v towards f.
        self.propagate(omega, correction, dt);
    }

    /// Integrates the rate (the mean of this and the previous one, trapezoidal: second order
    /// in dt) plus a correction rate over `dt`.
    fn propagate(&mut self, omega: Vector3<f64>, correction: Vector3<f64>, dt: f64) {
        let w = (omega + self.last_omega.unwrap_or(omega)) * 0.5 + correction;
        self.last_omega = Some(omega);
        self.q *= UnitQuaternion::from_scaled_axis(w * dt);
        self.q.renormalize();
    }

    /// Position over `dt`, with ZUPT at rest onset and window replay at motion onset; true on ZUPT.
    fn integrate_position(
        &mut self,
        s: &GloveSample,
        f: Vector3<f64>,
        still: bool,
        dt: f64,
    ) -> bool {
        let accel_world = match &self.audit.slow {
            _ if still => Vector3::zeros(),
            // Against the gravity the audit read, which its velocity was integrated with.
            Some(slow) => self.q * f - slow.gravity,
            None => self.q * f - Vector3::new(0.0, 0.0, self.g_ref) - self.accel_bias,
        };
        let v_before = self.v;
        self.v += (self.last_accel + accel_world) * 0.5 * dt;
        self.last_accel = accel_world;
        let mut zupt = false;
        if still {
            if !self.was_still {
                self.zupt_onset(s.t, dt, v_before);
                zupt = true;
            }
            self.v = Vector3::zeros();
        } else if self.was_still {
            self.motion_onset(s.t, accel_world);
        } else {
            self.p += (v_before + self.v) * 0.5 * dt;
            self.shape
                .add(&self.q.to_rotation_matrix().into_inner(), dt);
        }
        zupt
    }
}

impl Estimator for FullEstimator {
    fn name(&self) -> &'static str {
        "full"
    }

    fn update(&mut self, s: &GloveSample) -> HandEstimate {
        let finite = s.t.is_finite() && s.gyro.iter().chain(s.accel.iter()).all(|v| v.is_finite());
        if !finite {
            return self.estimate(self.last_t.unwrap_or(0.0), false, false);
        }
        if !self.aligned {
            self.last_t = Some(s.t);
            if !self.align(s) {
                return self.estimate(s.t, true, false);
            }
            self.last_accel = Vector3::zeros();
            return self.estimate(s.t, true, false);
        }
        let dt = self.last_t.map(|l| s.t - l).unwrap_or(0.0);
        self.last_t = Some(s.t);
        if dt <= 0.0 || dt > self.o.max_gap {
            // A gap or a jump: restart the integrators' memory, keep the state.
            self.last_accel = Vector3::zeros();
            self.last_omega = None;
            self.window.clear();
            if let Some(t) = &mut self.tremor {
                t.restart();
            }
            return self.estimate(s.t, false, false);
        }

        let f = s.accel - self.accel_offset;
        let long_motion = !self.was_still && self.long_motion(s.t);
        if let Some(a) = &mut self.attitude {
            a.update(&s.gyro, &s.accel, dt);
            // In a long motion the bias VQF estimates in motion is newer than the last rest's.
            if long_motion {
                self.gyro_bias = a.bias();
            }
        }
        let omega = s.gyro - self.gyro_bias;
        let f_norm = f.norm();
        let still = self.detect_still(s, f, omega, dt);
        let broke = self.audit_rest(s.t, (f, omega), still, dt);
        let still = still && !broke;

        // Orientation.
        self.integrate_orientation(s, f, omega, f_norm, still, dt);

        // Position.
        let p_before = self.p;
        let zupt = self.integrate_position(s, f, still, dt);
        self.hide_if_stopped(s.t, f, omega, still, self.p - p_before);
        let hold = self.hold_under_tremor((s.t, dt), f, still);
        self.apply_pending(dt);
        // A hold under a tremor ends a motion as a rest does, for the position's σ and its
        // reliability (inside the estimator the motion goes on); it is not shown as a rest.
        let corrects = zupt || hold.onset.is_some();
        self.check_reliable(corrects, (s.t, dt));
        self.grow_sigma(still || hold.holding, corrects, dt);
        self.was_still = still;
        self.estimate(s.t, still, corrects)
    }
}
