//! One glove's sensor errors, drawn per seed, and how they bend what its sensors read.

use nalgebra::{Matrix3, Vector3};
use rand::rngs::SmallRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::glove::NoiseModel;

struct AxisErrors {
    scale: Vector3<f64>,
    bias: Vector3<f64>,
}

/// Time constant of the gyro's warm-up drift (s): a glove's IMU settles a few degrees
/// warmer over the first minutes.
const WARMUP_TAU_S: f64 = 60.0;

/// One glove's sensor errors, drawn per seed: per-axis scale, turn-on bias and its random walk,
/// and — where the noise model has them — cross-axis sensitivity, warm-up drift of the gyro
/// bias. The cross-axis and warm-up draws come from their own generator, so that profiles
/// without them give the same streams as before they existed.
pub(super) struct SensorErrors {
    n: NoiseModel,
    gyro: AxisErrors,
    accel: AxisErrors,
    /// `sensor_from_body` mixing: identity plus the cross-axis terms.
    gyro_cross: Matrix3<f64>,
    accel_cross: Matrix3<f64>,
    warmup: Vector3<f64>,
}

/// The errors a synthetic glove was given, as drawn at power-up (bias random walk and warm-up
/// move the offsets on from there): what a calibration should recover. Each sensor reads
/// `scale ∘ (cross · true) + bias`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InjectedErrors {
    /// Gyro scale per axis (1 = exact).
    pub gyro_scale: Vector3<f64>,
    /// Gyro turn-on offset (rad/s).
    pub gyro_bias: Vector3<f64>,
    /// Gyro `sensor_from_body` cross-axis mixing (identity plus the cross terms).
    pub gyro_cross: Matrix3<f64>,
    /// Gyro offset reached at the end of the warm-up (rad/s), on top of `gyro_bias`.
    pub gyro_warmup: Vector3<f64>,
    /// Accelerometer scale per axis.
    pub accel_scale: Vector3<f64>,
    /// Accelerometer offset (m/s²).
    pub accel_bias: Vector3<f64>,
    /// Accelerometer cross-axis mixing.
    pub accel_cross: Matrix3<f64>,
}

impl InjectedErrors {
    /// `scale ∘ cross`: the matrix the accelerometer multiplies the true force by.
    pub fn accel_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.accel_scale) * self.accel_cross
    }

    /// The same for the gyro.
    pub fn gyro_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.gyro_scale) * self.gyro_cross
    }
}

impl SensorErrors {
    /// The errors as drawn, before any drift.
    pub(super) fn injected(&self) -> InjectedErrors {
        InjectedErrors {
            gyro_scale: self.gyro.scale,
            gyro_bias: self.gyro.bias,
            gyro_cross: self.gyro_cross,
            gyro_warmup: self.warmup,
            accel_scale: self.accel.scale,
            accel_bias: self.accel.bias,
            accel_cross: self.accel_cross,
        }
    }

    pub(super) fn draw(n: NoiseModel, rng: &mut SmallRng, extra: &mut SmallRng) -> Self {
        let gyro = AxisErrors {
            scale: Vector3::repeat(1.0) + draw3(rng, n.scale_error),
            bias: draw3(rng, n.gyro_bias),
        };
        let accel = AxisErrors {
            scale: Vector3::repeat(1.0) + draw3(rng, n.scale_error),
            bias: draw3(rng, n.accel_bias),
        };
        let cross = |rng: &mut SmallRng| {
            let mut m = Matrix3::identity();
            if n.cross_axis > 0.0 {
                for (r, c) in [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)] {
                    m[(r, c)] = normal(n.cross_axis).sample(rng);
                }
            }
            m
        };
        let gyro_cross = cross(extra);
        let accel_cross = cross(extra);
        let warmup = if n.gyro_warmup > 0.0 {
            draw3(extra, 1.0)
                .try_normalize(1e-9)
                .unwrap_or_else(Vector3::x)
                * n.gyro_warmup
        } else {
            Vector3::zeros()
        };
        Self {
            n,
            gyro,
            accel,
            gyro_cross,
            accel_cross,
            warmup,
        }
    }

    /// What the gyro and the accelerometer read at `t` (s since power-up), `dt` after the last
    /// read, for a body rate and a specific force.
    pub(super) fn read(
        &mut self,
        rng: &mut SmallRng,
        t: f64,
        dt: f64,
        rate: &Vector3<f64>,
        specific_force: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.n;
        self.gyro.bias += draw3(rng, n.gyro_bias_walk * dt.sqrt());
        self.accel.bias += draw3(rng, n.accel_bias_walk * dt.sqrt());
        let warm = self.warmup * (1.0 - (-t / WARMUP_TAU_S).exp());
        let gyro = self.gyro.scale.component_mul(&(self.gyro_cross * rate))
            + self.gyro.bias
            + warm
            + draw3(rng, n.gyro_noise);
        let accel = self
            .accel
            .scale
            .component_mul(&(self.accel_cross * specific_force))
            + self.accel.bias
            + draw3(rng, n.accel_noise);
        (gyro, accel)
    }
}

pub(super) fn normal(sigma: f64) -> Normal<f64> {
    Normal::new(0.0, sigma.max(0.0)).unwrap_or_else(|_| unreachable!("σ ≥ 0 is valid"))
}

pub(super) fn draw3(rng: &mut SmallRng, sigma: f64) -> Vector3<f64> {
    let d = normal(sigma);
    Vector3::new(d.sample(rng), d.sample(rng), d.sample(rng))
}
