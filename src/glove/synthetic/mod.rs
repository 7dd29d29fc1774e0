//! A synthetic glove: a scripted hand motion turned into what the glove's sensors would read.
//!
//! The motion is timed keyframes (position, yaw/pitch/roll, grip) joined by minimum-jerk
//! segments, so position, velocity, acceleration, orientation and body angular rate are all
//! analytic. The sensors read body-frame angular rate and specific force (`R⁻¹ (a − g)`, +1 g
//! up at rest); the sensor model adds scale error, turn-on bias, bias random walk and white
//! noise, then clips to the sensor range and quantises to counts. Ground truth travels with
//! every sample. Everything is deterministic for a seed.

use super::{GloveSample, Phase, SensorProfile};

mod motion;
mod overlay;
mod reader;
mod sensor_errors;
mod tilt_hand;
mod tremor;
mod user;

pub use motion::{HandKeyframe, HandMotion, HandTruth, MotionError};
pub use overlay::SegmentOverlay;
pub use tremor::{Tremor, TremorError};
pub use user::{
    HandLimits, IMPRECISE_SPREAD_M, MAX_AIM_M, MAX_REACH_M, MAX_SLOWDOWN, MIN_REACH_M, UserModel,
    aim_error,
};

pub use reader::GloveReader;
pub use sensor_errors::InjectedErrors;
pub use tilt_hand::TiltHand;

/// How the synthetic glove reads: with the profile's noise or none, quantised or exact.
#[derive(Clone, Copy, Debug)]
pub struct SyntheticOptions {
    /// Seed of the noise generator: the same seed, motion and profile give the same session.
    pub seed: u64,
    /// Apply the profile's noise model (bias, drift, scale error, white noise).
    pub noise: bool,
    /// Report SI values as the quantised counts say (true) or exactly (false, for tests).
    pub quantise: bool,
}

impl Default for SyntheticOptions {
    fn default() -> Self {
        Self {
            seed: 0,
            noise: true,
            quantise: true,
        }
    }
}

/// A generated session: samples as the estimator receives them, and the truth for each.
#[derive(Clone, Debug)]
pub struct SyntheticSession {
    /// The profile the stream was read through.
    pub profile: SensorProfile,
    /// What the glove sent: the calibration burst (if the profile has one), then the loop at
    /// `rate_hz`, in SI units with the raw reads attached.
    pub samples: Vec<GloveSample>,
    /// Truth at each sample's time (calibration reads included, at rest).
    pub truth: Vec<HandTruth>,
    /// When the motion starts (s): after the calibration burst, if the profile has one.
    pub motion_start: f64,
    /// The sensor errors this glove was given (none with noise off).
    pub errors: InjectedErrors,
}

impl SyntheticSession {
    /// This session, then `next` one sample period after its last sample (times, device
    /// clocks and truth shifted): a glove that performs the six-face procedure, then a scenario.
    pub fn followed_by(mut self, next: SyntheticSession) -> SyntheticSession {
        let period = 1.0 / self.profile.rate_hz.max(1e-9);
        let shift = self.samples.last().map_or(0.0, |s| s.t + period);
        for (mut s, mut truth) in next.samples.into_iter().zip(next.truth) {
            s.t += shift;
            s.raw.t += shift;
            s.raw.clock_ms = Some((s.raw.t * 1000.0).floor() as u32);
            truth.t += shift;
            self.samples.push(s);
            self.truth.push(truth);
        }
        self
    }
}

/// Generates the glove stream for `motion` read through `profile`.
pub fn generate(
    motion: &HandMotion,
    profile: &SensorProfile,
    options: SyntheticOptions,
) -> SyntheticSession {
    generate_shaking(motion, &Tremor::NONE, 0.0, profile, options)
}

/// Generates the glove stream for `motion` with `tremor` laid over it from `onset` seconds of
/// the motion on, read through `profile`.
pub fn generate_shaking(
    motion: &HandMotion,
    tremor: &Tremor,
    onset: f64,
    profile: &SensorProfile,
    options: SyntheticOptions,
) -> SyntheticSession {
    let mut reader = GloveReader::new(profile, options);
    let mut samples = Vec::new();
    let mut truths = Vec::new();

    let mut times: Vec<(f64, Phase)> = Vec::new();
    let mut t = 0.0;
    if profile.calibration_reads > 0 && profile.calibration_hz > 0.0 {
        for i in 0..profile.calibration_reads {
            times.push((i as f64 / profile.calibration_hz, Phase::Calibration));
        }
        t = profile.calibration_reads as f64 / profile.calibration_hz;
    }
    let motion_start = t;
    let steps = (motion.duration() * profile.rate_hz).floor() as usize;
    // Sample-time jitter: each read lands up to ± `time_jitter` off its nominal time.
    for i in 0..=steps {
        let nominal = motion_start + i as f64 / profile.rate_hz;
        let off = if i > 0 { reader.jitter() } else { 0.0 };
        times.push((nominal + off, Phase::Run));
    }

    for (t, phase) in times {
        let mut truth = motion.truth((t - motion_start).max(0.0));
        truth.t = t;
        if tremor.is_active() {
            truth = tremor.shake_from(&truth, motion_start + onset);
        }
        samples.push(reader.read(&truth, phase));
        truths.push(truth);
    }
    SyntheticSession {
        profile: profile.clone(),
        samples,
        truth: truths,
        motion_start,
        errors: reader.errors().clone(),
    }
}

/// For unit tests elsewhere: a 20 cm reach along x over 2 s from rest, noise seed 1.
#[cfg(test)]
pub(crate) fn reach_session(profile: &SensorProfile) -> SyntheticSession {
    let mut reach = HandKeyframe::at_start(2.0, "reach");
    reach.position = [0.2, 0.0, 0.0];
    let motion = HandMotion {
        name: "reach".into(),
        keyframes: vec![HandKeyframe::at_start(0.0, "rest"), reach],
    };
    let options = SyntheticOptions {
        seed: 1,
        noise: true,
        quantise: true,
    };
    generate(&motion, profile, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glove::G;
    use nalgebra::Vector3;

    fn motion() -> HandMotion {
        let k = |t: f64, x: f64, yaw: f64, pitch: f64, roll: f64| HandKeyframe {
            t,
            position: [x, 0.5 * x, -0.2 * x],
            yaw_deg: yaw,
            pitch_deg: pitch,
            roll_deg: roll,
            grip: 0.0,
            clutch: false,
            label: String::new(),
            overlay: Default::default(),
        };
        HandMotion {
            name: "t".into(),
            keyframes: vec![
                k(0.0, 0.0, 0.0, 0.0, 0.0),
                k(1.0, 0.2, 45.0, 20.0, -15.0),
                k(2.0, 0.1, -30.0, 5.0, 10.0),
            ],
        }
    }

    #[test]
    fn derivatives_agree_with_finite_differences() {
        let m = motion();
        let h = 1e-6;
        for &t in &[0.3, 0.77, 1.4] {
            let (a, b) = (m.truth(t - h), m.truth(t + h));
            let here = m.truth(t);
            assert!(((b.position - a.position) / (2.0 * h) - here.velocity).norm() < 1e-6);
            assert!(((b.velocity - a.velocity) / (2.0 * h) - here.acceleration).norm() < 1e-5);
            let omega = (a.orientation.inverse() * b.orientation).scaled_axis() / (2.0 * h);
            assert!(
                (omega - here.angular_velocity).norm() < 1e-5,
                "t {t}: {omega:?} vs {:?}",
                here.angular_velocity
            );
        }
    }

    #[test]
    fn at_rest_the_accelerometer_reads_one_g_up_and_sessions_are_deterministic() {
        let m = HandMotion {
            name: "rest".into(),
            keyframes: vec![HandKeyframe::at_start(1.0, "rest")],
        };
        let s = generate(
            &m,
            &SensorProfile::imu6(),
            SyntheticOptions {
                seed: 1,
                noise: false,
                quantise: false,
            },
        );
        assert!(
            s.samples
                .iter()
                .all(|x| (x.accel - Vector3::new(0.0, 0.0, G)).norm() < 1e-12
                    && x.gyro.norm() < 1e-12)
        );
        let a = generate(
            &motion(),
            &SensorProfile::seed2010(),
            SyntheticOptions {
                seed: 9,
                ..Default::default()
            },
        );
        let b = generate(
            &motion(),
            &SensorProfile::seed2010(),
            SyntheticOptions {
                seed: 9,
                ..Default::default()
            },
        );
        assert_eq!(a.samples, b.samples);
        let c = generate(
            &motion(),
            &SensorProfile::seed2010(),
            SyntheticOptions {
                seed: 10,
                ..Default::default()
            },
        );
        assert_ne!(a.samples, c.samples);
        assert_eq!(
            a.samples
                .iter()
                .filter(|s| s.raw.phase == Phase::Calibration)
                .count(),
            500
        );
    }

    #[test]
    fn the_datasheet_glove_errs_as_its_datasheet_says() {
        let profile = SensorProfile::imu6_datasheet();
        // A 2 s turn about the body x axis at 90 °/s, after 1 s at rest.
        let mut turn = HandKeyframe::at_start(3.0, "turn");
        turn.roll_deg = 180.0;
        let motion = HandMotion {
            name: "turn".into(),
            keyframes: vec![HandKeyframe::at_start(1.0, "rest"), turn],
        };
        let (mut bias_sq, mut cross_sq, mut n) = (0.0, 0.0, 0.0);
        for seed in 0..40 {
            let s = generate(
                &motion,
                &profile,
                SyntheticOptions {
                    seed,
                    noise: true,
                    quantise: false,
                },
            );
            // Jitter: reads off the 5 ms grid by up to 0.3 ms, never out of order.
            let steps: Vec<f64> = s.samples.windows(2).map(|w| w[1].t - w[0].t).collect();
            assert!(
                steps.iter().all(|&d| (0.0044..=0.0056).contains(&d)),
                "{steps:?}"
            );
            assert!(steps.iter().any(|&d| (d - 0.005).abs() > 1e-4));
            // Turn-on bias at rest, and what the y/z gyro reads of a pure x rotation.
            let rest: Vec<&GloveSample> = s.samples.iter().filter(|x| x.t < 0.9).collect();
            let bias = rest.iter().map(|x| x.gyro).sum::<Vector3<f64>>() / rest.len() as f64;
            bias_sq += bias.norm_squared() / 3.0;
            let mid = s.samples.iter().find(|x| x.t >= 2.0).unwrap();
            let truth = motion.truth(mid.t);
            let rate = truth.angular_velocity.x;
            let leak = (mid.gyro.y - bias.y) / rate;
            cross_sq += leak * leak;
            n += 1.0;
        }
        let bias_sigma = (bias_sq / n).sqrt().to_degrees();
        let cross_sigma = (cross_sq / n).sqrt();
        assert!(
            (0.15..0.35).contains(&bias_sigma),
            "gyro bias σ {bias_sigma:.3} °/s"
        );
        assert!(
            (0.005..0.015).contains(&cross_sigma),
            "cross-axis σ {cross_sigma:.4}"
        );
    }
}
