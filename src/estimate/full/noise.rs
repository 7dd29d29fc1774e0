//! What rest looks like for this glove: the spread of its specific force and rate while it is
//! still, measured in the start rest and kept up to date at every rest since, and the stillness
//! thresholds that follow from it.
//!
//! Why: a threshold written for the profile's nominal noise finds no rest on a real part. On
//! BROAD's recorded IMU (0.04–0.06 m/s² of accelerometer noise per axis at rest, where the
//! `imu6` profile assumes 0.007) the window test took 0.01 % of the rest samples for rest: no
//! zero-velocity update, no bias relearnt, position kilometres off within a minute. An
//! MPU-6050 is as noisy. The thresholds are now the larger of the profile's and a multiple of
//! what the glove shows at rest; the profile's stay the floor, so a glove quieter than its
//! datasheet is judged as before.

use nalgebra::Vector3;

/// A threshold is this many times the measured root-sum-square spread (all three axes
/// together) of a still glove: 5.2 σ per axis for Gaussian noise, which a still sample
/// breaks about once in 10⁵ (the test is on the three axes' norm), so a 0.25 s window of a
/// still hand holds. At 4 the 2010 board's threshold rose past its profile's (its ADC's
/// quantisation is most of its spread) and its lifted hand was held 0.9 cm later than before.
const SPREAD_MULTIPLE: f64 = 3.0;

/// How long the spread measured at rests remembers (s of rest): long against a window, short
/// against a session, so a glove that grows noisier (warming up, a new wearer) is followed.
const MEMORY_S: f64 = 30.0;

/// Running second moments of the still glove's force and rate.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RestNoise {
    /// Samples of the start rest so far, and their sums (force, rate) and sums of squares.
    n: f64,
    sum_f: Vector3<f64>,
    sum_ff: Vector3<f64>,
    sum_w: Vector3<f64>,
    sum_ww: Vector3<f64>,
    /// Mean square deviation of the force from its window mean, and of the bias-corrected rate
    /// from zero, at rest (m²/s⁴, rad²/s²); `None` until the start rest ends.
    accel_ms: Option<f64>,
    gyro_ms: Option<f64>,
}

impl RestNoise {
    /// One sample of the start rest.
    pub(super) fn add_start(&mut self, f: &Vector3<f64>, w: &Vector3<f64>) {
        self.n += 1.0;
        self.sum_f += f;
        self.sum_ff += f.component_mul(f);
        self.sum_w += w;
        self.sum_ww += w.component_mul(w);
    }

    /// The start rest's sample count, mean force (m/s²) and mean rate (rad/s).
    pub(super) fn start_means(&self) -> (usize, Vector3<f64>, Vector3<f64>) {
        let n = self.n.max(1.0);
        (self.n as usize, self.sum_f / n, self.sum_w / n)
    }

    /// Ends the start rest: its spread becomes the first measure of rest.
    pub(super) fn end_start(&mut self) {
        self.accel_ms = Some(variance(self.n, &self.sum_f, &self.sum_ff).sum());
        self.gyro_ms = Some(variance(self.n, &self.sum_w, &self.sum_ww).sum());
    }

    /// One sample judged still: its force's deviation from the window mean (m/s²) and its
    /// bias-corrected rate (rad/s), over `dt`.
    pub(super) fn add_rest(&mut self, deviation: &Vector3<f64>, omega: &Vector3<f64>, dt: f64) {
        let k = (dt / MEMORY_S).min(1.0);
        for (ms, v) in [
            (&mut self.accel_ms, deviation.norm_squared()),
            (&mut self.gyro_ms, omega.norm_squared()),
        ] {
            if let Some(ms) = ms {
                *ms += (v - *ms) * k;
            }
        }
    }

    /// The force threshold (m/s²): the profile's `floor`, or the measured spread's multiple.
    pub(super) fn accel_threshold(&self, floor: f64) -> f64 {
        self.accel_ms
            .map_or(floor, |ms| floor.max(SPREAD_MULTIPLE * ms.sqrt()))
    }

    /// How many times the profile's force threshold `floor` the measured one is (≥ 1).
    pub(super) fn accel_ratio(&self, floor: f64) -> f64 {
        self.accel_threshold(floor) / floor
    }

    /// The rate threshold (rad/s), the same way.
    pub(super) fn gyro_threshold(&self, floor: f64) -> f64 {
        self.gyro_ms
            .map_or(floor, |ms| floor.max(SPREAD_MULTIPLE * ms.sqrt()))
    }
}

/// Per-axis variance from a count, sums and sums of squares (0 for fewer than two samples).
fn variance(n: f64, sum: &Vector3<f64>, sum_sq: &Vector3<f64>) -> Vector3<f64> {
    if n < 2.0 {
        return Vector3::zeros();
    }
    let mean = sum / n;
    (sum_sq / n - mean.component_mul(&mean)).map(|v| v.max(0.0) * n / (n - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;

    #[test]
    fn a_noisy_start_rest_raises_the_thresholds_and_a_quiet_one_keeps_the_floor() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let mut noisy = RestNoise::default();
        let mut quiet = RestNoise::default();
        let g = Vector3::new(0.0, 0.0, 9.81);
        for _ in 0..2000 {
            let n = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal));
            noisy.add_start(&(g + n * 0.05), &(n * 0.002));
            quiet.add_start(&(g + n * 0.001), &(n * 0.0001));
        }
        noisy.end_start();
        quiet.end_start();
        // 3 × √3 × 0.05 = 0.26 m/s².
        let t = noisy.accel_threshold(0.042);
        assert!((t - 0.260).abs() < 0.015, "{t}");
        assert_eq!(quiet.accel_threshold(0.042), 0.042);
        assert_eq!(quiet.gyro_threshold(0.01), 0.01);
        // 3 × √3 × 0.002 rad/s.
        let g = noisy.gyro_threshold(0.001);
        assert!((g - 0.0104).abs() < 6e-4, "{g}");
    }

    #[test]
    fn rests_follow_a_glove_that_grows_noisier() {
        let mut r = RestNoise::default();
        for _ in 0..10 {
            r.add_start(&Vector3::zeros(), &Vector3::zeros());
        }
        r.end_start();
        let before = r.accel_threshold(0.01);
        for _ in 0..(60.0 / 0.005) as usize {
            r.add_rest(&Vector3::new(0.1, 0.0, 0.0), &Vector3::zeros(), 0.005);
        }
        let after = r.accel_threshold(0.01);
        assert_eq!(before, 0.01);
        // 3 × 0.1 × √(1 − e⁻²): the memory is 30 s.
        assert!((after - 0.279).abs() < 0.01, "{after}");
    }
}
