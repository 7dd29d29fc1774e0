//! A hand read through a glove's sensors one sample at a time: the sensor errors drawn for a
//! seed, the noise generators, and what one true hand pose reads as. A scripted motion reads
//! every sample up front (`generate`); a user who watches the arm reads each as it goes.

use nalgebra::Vector3;
use rand::{SeedableRng, rngs::SmallRng};
use rand_distr::{Distribution, Normal, Uniform};

use super::sensor_errors::{SensorErrors, normal};
use super::{HandTruth, InjectedErrors, SyntheticOptions};
use crate::glove::{G, GloveSample, NoiseModel, Phase, RawSample, SensorProfile};

/// One glove's sensors, drawn for a seed.
pub struct GloveReader {
    profile: SensorProfile,
    errors: SensorErrors,
    injected: InjectedErrors,
    /// The sensor noise and drift.
    rng: SmallRng,
    /// Sample-time jitter (and, at power-up, the cross-axis and warm-up draws): its own
    /// generator, so a profile without jitter reads the same noise as before jitter existed.
    extra: SmallRng,
    flex_noise: Normal<f64>,
    jitter: Option<Uniform<f64>>,
    quantise: bool,
    last_t: Option<f64>,
}

impl GloveReader {
    /// The glove `profile` with the errors drawn for `options.seed` (none with noise off).
    pub fn new(profile: &SensorProfile, options: SyntheticOptions) -> Self {
        let mut rng = SmallRng::seed_from_u64(options.seed);
        let mut extra = SmallRng::seed_from_u64(options.seed ^ 0x5EED_DA7A_5EED_DA7A);
        let n = if options.noise {
            profile.noise
        } else {
            NoiseModel::NONE
        };
        let errors = SensorErrors::draw(n, &mut rng, &mut extra);
        let jitter = (n.time_jitter > 0.0).then(|| {
            Uniform::new_inclusive(-n.time_jitter, n.time_jitter)
                .unwrap_or_else(|_| unreachable!("a jitter range with min ≤ max is valid"))
        });
        Self {
            profile: profile.clone(),
            injected: errors.injected(),
            errors,
            rng,
            extra,
            flex_noise: normal(n.flex_noise),
            jitter,
            quantise: options.quantise,
            last_t: None,
        }
    }

    /// The profile read through.
    pub fn profile(&self) -> &SensorProfile {
        &self.profile
    }

    /// The errors this glove was given at power-up.
    pub fn errors(&self) -> &InjectedErrors {
        &self.injected
    }

    /// How far the next read lands off its nominal time (s): up to ± the profile's
    /// `time_jitter`, 0 without.
    pub fn jitter(&mut self) -> f64 {
        self.jitter
            .as_ref()
            .map_or(0.0, |j| j.sample(&mut self.extra))
    }

    /// What the glove reads for the hand `truth` at its time `truth.t` (s since power-up):
    /// body rate and specific force through the sensor errors, clipped and quantised to
    /// counts, and the flex sensors' counts for the fingers' bend.
    pub fn read(&mut self, truth: &HandTruth, phase: Phase) -> GloveSample {
        let t = truth.t;
        let dt = self.last_t.map_or(0.0, |l| t - l);
        self.last_t = Some(t);
        let gravity = Vector3::new(0.0, 0.0, -G);
        let specific_force = truth.orientation.inverse() * (truth.acceleration - gravity);
        let (gyro, accel) = self.errors.read(
            &mut self.rng,
            t,
            dt,
            &truth.angular_velocity,
            &specific_force,
        );
        let (gyro_counts, accel_counts) = self.profile.quantise(&gyro, &accel);
        // Channel 0 is the index, 1 the thumb (a third channel would bend with the thumb).
        let p = &self.profile;
        let flex: Vec<i32> = p
            .flex_open
            .iter()
            .zip(&p.flex_closed)
            .enumerate()
            .map(|(i, (&o, &c))| {
                let bend = truth.fingers[i.min(1)];
                (o + (c - o) * bend + self.flex_noise.sample(&mut self.rng)).round() as i32
            })
            .collect();
        let raw = RawSample {
            t,
            clock_ms: Some((t * 1000.0).floor() as u32),
            phase,
            gyro: gyro_counts,
            accel: accel_counts,
            flex,
        };
        let mut sample = p.to_si(&raw);
        if !self.quantise {
            let axes = p.gyro_axes();
            sample.gyro = Vector3::from_fn(|i, _| if axes[i] { gyro[i] } else { 0.0 });
            sample.accel = accel;
        }
        sample
    }
}
