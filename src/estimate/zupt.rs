//! What a zero-velocity update reveals about the motion before it.
//!
//! At rest onset two things are measured: the velocity the integration was left with
//! (`v_err`, the integral of the motion's acceleration error) and the acceleration error
//! itself (the specific force at rest, minus gravity: true linear acceleration is zero).
//! Where the position error went during the motion depends on how the acceleration error grew,
//! and three causes dominate on a datasheet-grade glove, each with its own shape:
//!
//! - a **constant** start-frame error `b` (the tilt left at the last rest, a wrong gravity
//!   magnitude): `a(t) = b`;
//! - a **ramp** `r·t/T` (gyro-bias walk and warm-up tilting the estimate with time);
//! - the **body-frame accelerometer offset** `x` turning with the hand: the rest before the
//!   motion absorbed `R₀·x` into the tilt, so the leak is `(R(t) − R₀)·x`. Scale and cross-axis
//!   errors of the gyro tilt the estimate in proportion to the rotation too, and look alike.
//!
//! The offset is the one cause that outlives its motion: its posterior is handed on, and `full`
//! fuses it over motions and takes it off the readings (see `FullEstimator::learn_offset`).
//!
//! Nine unknowns against six measurements: the estimate is the Bayesian one (Gaussian priors
//! on each cause, a small measurement noise), which needs one 6×6 solve per rest. Modelled
//! as a constant error alone (`v_err·T/2`, the classic correction), a 30° turn during a 20 cm
//! reach left 2.2 cm on calibrated sensors: the error had grown at the end of the motion, when
//! the turn was done, and the correction pushed the estimate the wrong way.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The integrals of a motion's rotation the error model needs, accumulated sample by sample.
#[derive(Clone, Copy, Debug)]
pub struct MotionShape {
    /// The orientation at the motion's start (`start_from_body`).
    start: Matrix3<f64>,
    /// `R(t) − R₀` at the last sample.
    last: Matrix3<f64>,
    /// `∫(R − R₀) dt`.
    int1: Matrix3<f64>,
    /// `∫∫(R − R₀) dt²`.
    int2: Matrix3<f64>,
}

impl Default for MotionShape {
    fn default() -> Self {
        Self::new(Matrix3::identity())
    }
}

/// Prior sizes (1σ) of the three causes, and of the measurements (SI units).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ErrorPriors {
    /// Constant start-frame acceleration error (m/s²).
    pub constant: f64,
    /// Ramp: the error it adds by the end of the motion (m/s²).
    pub ramp: f64,
    /// Body-frame accelerometer offset (m/s²).
    pub body_offset: f64,
    /// Noise of the measured velocity error (m/s)…
    pub velocity_noise: f64,
    /// …and of the acceleration error at rest (m/s²).
    pub accel_noise: f64,
}

impl ErrorPriors {
    /// Sizes for an accelerometer whose offset is `accel_bias` (1σ, m/s²) and whose resolution
    /// is `accel_step` (m/s²). Tuned on the accuracy set over 14 seeds of the datasheet glove
    /// (as shipped and calibrated) and the 0.1 % glove (priors tuned on seeds 1–6, checked on
    /// 7–14). The measurement noises stand for model error more than sensor noise: at 0.005
    /// m/s² for the rest reading (the sensor's own), the calibrated glove drifted 2.4 cm/min in
    /// mixed motion on seeds 1–6, at 0.05 m/s² 1.5.
    pub fn for_sensor(accel_bias: f64, accel_step: f64) -> Self {
        Self {
            constant: 0.08,
            ramp: 0.15,
            body_offset: accel_bias.max(0.01),
            velocity_noise: 0.02,
            accel_noise: accel_step.max(0.05),
        }
    }
}

impl ErrorPriors {
    /// For a glove without a full gyro (the 2010 board): a constant error and a ramp, no
    /// turning offset — its turns are yaw only, its tilt between rests unobserved, and its
    /// accelerometer steps by 0.057 m/s². With the offset in the model, offline reaches on the
    /// accuracy set got worse (42 against 31 cm); with a constant error alone (`v_err·T/2`) the
    /// committed 2010 fixture ended 11.9 cm off offline and 22.3 live, with the ramp 7.5 and
    /// 14.2. The ramp weighs as much as the constant: a tilt the gyro cannot see grows with the
    /// motion that makes it (a lift that tilts the hand). At 0.3 against 1.0, the synthetic 2010
    /// board on `reach-turn-lift` ended 8.8 cm off live and 4.6 offline, mean of 14 gloves; at
    /// 1.0, 4.4 and 2.2.
    pub fn without_full_gyro() -> Self {
        Self {
            constant: 1.0,
            ramp: 1.0,
            body_offset: 0.0,
            velocity_noise: 0.02,
            accel_noise: 0.1,
        }
    }
}

/// The motion's error (its drift) as the model explains it.
#[derive(Clone, Copy, Debug)]
pub struct MotionDrift {
    /// The position error the motion left (m, start frame): subtract it.
    pub position: Vector3<f64>,
    /// The constant part of the acceleration error (m/s², start frame).
    pub constant: Vector3<f64>,
    /// The ramp: what the error grew by over the motion, linearly in time (m/s²).
    pub ramp: Vector3<f64>,
    /// The body-frame accelerometer offset the turns revealed (m/s²)…
    pub body_offset: Vector3<f64>,
    /// …and its posterior covariance ((m/s²)²): the prior's where the motion did not turn.
    pub body_offset_cov: Matrix3<f64>,
}

impl MotionDrift {
    /// The classic correction, a constant acceleration error: where the model cannot be solved.
    fn constant_only(t: f64, v_err: Vector3<f64>) -> Self {
        Self {
            position: v_err * (t / 2.0),
            constant: v_err / t,
            ramp: Vector3::zeros(),
            body_offset: Vector3::zeros(),
            body_offset_cov: Matrix3::zeros(),
        }
    }

    /// The velocity error `t` seconds into a motion of `duration` seconds, given the shape's
    /// state at that time (m/s).
    pub fn velocity_at(&self, t: f64, duration: f64, shape: &MotionShape) -> Vector3<f64> {
        self.constant * t
            + self.ramp * (t * t / (2.0 * duration.max(1e-9)))
            + shape.int1 * self.body_offset
    }
}

impl MotionShape {
    /// A motion starting at orientation `start_from_body`.
    pub fn new(start: Matrix3<f64>) -> Self {
        Self {
            start,
            last: Matrix3::zeros(),
            int1: Matrix3::zeros(),
            int2: Matrix3::zeros(),
        }
    }

    /// Adds a sample `dt` after the last one, at orientation `start_from_body` (trapezoidal).
    #[inline]
    pub fn add(&mut self, start_from_body: &Matrix3<f64>, dt: f64) {
        let m = start_from_body - self.start;
        let int1 = self.int1 + (self.last + m) * (0.5 * dt);
        self.int2 += (self.int1 + int1) * (0.5 * dt);
        self.int1 = int1;
        self.last = m;
    }

    /// The shape `held` seconds before now, where the orientation has held since (a rest's
    /// quiet window): `R − R₀` was `last` throughout.
    pub fn held_back(&self, held: f64) -> Self {
        let held = held.max(0.0);
        let int1 = self.int1 - self.last * held;
        Self {
            start: self.start,
            last: self.last,
            int1,
            int2: self.int2 - int1 * held - self.last * (held * held / 2.0),
        }
    }

    /// The position error of a motion of `t` seconds that ended with velocity `v_err` and an
    /// acceleration error `a_end` at rest.
    pub fn explain(
        &self,
        t: f64,
        v_err: Vector3<f64>,
        a_end: Vector3<f64>,
        priors: &ErrorPriors,
    ) -> MotionDrift {
        let i3 = Matrix3::identity();
        // Measurements z = A·y + noise, y = [constant, ramp, body offset].
        let mut a = SMatrix::<f64, 6, 9>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&(i3 * t));
        a.fixed_view_mut::<3, 3>(0, 3).copy_from(&(i3 * (t / 2.0)));
        a.fixed_view_mut::<3, 3>(0, 6).copy_from(&self.int1);
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&i3);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&i3);
        a.fixed_view_mut::<3, 3>(3, 6).copy_from(&self.last);
        // The position error of each cause: p = C·y.
        let mut c = SMatrix::<f64, 3, 9>::zeros();
        c.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(i3 * (t * t / 2.0)));
        c.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(i3 * (t * t / 6.0)));
        c.fixed_view_mut::<3, 3>(0, 6).copy_from(&self.int2);
        let prior = SVector::<f64, 9>::from_fn(|i, _| {
            match i / 3 {
                0 => priors.constant,
                1 => priors.ramp,
                _ => priors.body_offset,
            }
            .powi(2)
        });
        let noise = SVector::<f64, 6>::from_fn(|i, _| {
            if i < 3 {
                priors.velocity_noise.powi(2)
            } else {
                priors.accel_noise.powi(2)
            }
        });
        let pa_t = SMatrix::<f64, 9, 6>::from_fn(|i, j| prior[i] * a[(j, i)]);
        let s = a * pa_t + SMatrix::<f64, 6, 6>::from_diagonal(&noise);
        let z = SVector::<f64, 6>::new(v_err.x, v_err.y, v_err.z, a_end.x, a_end.y, a_end.z);
        let Some(ch) = s.cholesky() else {
            return MotionDrift::constant_only(t, v_err);
        };
        let y = pa_t * ch.solve(&z);
        // Posterior covariance of the offset: P − P·Aᵀ·S⁻¹·A·P, its last 3×3 block.
        let pa_t_x = pa_t.fixed_rows::<3>(6).into_owned();
        let gain = pa_t_x * ch.solve(&pa_t_x.transpose());
        let prior_x = Matrix3::identity() * priors.body_offset.powi(2);
        MotionDrift {
            position: c * y,
            constant: Vector3::new(y[0], y[1], y[2]),
            ramp: Vector3::new(y[3], y[4], y[5]),
            body_offset: Vector3::new(y[6], y[7], y[8]),
            body_offset_cov: prior_x - gain,
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Rotation3, Vector3};

    use super::*;

    const PRIORS: ErrorPriors = ErrorPriors {
        constant: 0.08,
        ramp: 0.15,
        body_offset: 0.2,
        velocity_noise: 0.02,
        accel_noise: 0.05,
    };

    /// Integrates a motion of `t` seconds whose acceleration error is `error(t, R(t) − R₀)` with
    /// the hand yawing by `yaw(t)`: the true velocity and position errors, the error at rest,
    /// and the shape the estimator would have accumulated.
    fn simulate(
        t: f64,
        yaw: impl Fn(f64) -> f64,
        error: impl Fn(f64, &Matrix3<f64>) -> Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, MotionShape) {
        let dt = 0.005;
        let r = |s: f64| Rotation3::from_euler_angles(0.0, 0.0, yaw(s)).into_inner();
        let r0 = r(0.0);
        let mut shape = MotionShape::new(r0);
        let (mut v, mut p) = (Vector3::zeros(), Vector3::zeros());
        let mut a_prev = error(0.0, &Matrix3::zeros());
        let n = (t / dt).round() as usize;
        for k in 1..=n {
            let s = k as f64 * dt;
            let a = error(s, &(r(s) - r0));
            let v_new = v + (a_prev + a) * (0.5 * dt);
            p += (v + v_new) * (0.5 * dt);
            v = v_new;
            a_prev = a;
            shape.add(&r(s), dt);
        }
        (v, p, a_prev, shape)
    }

    fn min_jerk(s: f64, t: f64, total: f64) -> f64 {
        let x = (s / t).clamp(0.0, 1.0);
        total * (10.0 * x.powi(3) - 15.0 * x.powi(4) + 6.0 * x.powi(5))
    }

    #[test]
    fn a_constant_error_is_the_classic_correction() {
        let b = Vector3::new(0.03, -0.02, 0.01);
        let (v, p, a_end, shape) = simulate(2.0, |_| 0.0, |_, _| b);
        let e = shape.explain(2.0, v, a_end, &PRIORS);
        // The priors weigh the other causes too: within 15 %, not exactly.
        assert!(
            (e.position - p).norm() < 0.15 * p.norm(),
            "{:?} vs {p:?}",
            e.position
        );
    }

    #[test]
    fn an_error_that_grew_late_is_not_pushed_the_wrong_way() {
        // A tilt error built up by the end of the motion: the classic correction, v·T/2, puts
        // 1.5× the true error; the model must be much closer (12 % with these priors).
        let r = Vector3::new(0.04, 0.0, 0.0);
        let t = 3.0;
        let (v, p, a_end, shape) = simulate(t, |_| 0.0, |s, _| r * (s / t));
        let e = shape.explain(t, v, a_end, &PRIORS);
        let classic = v * (t / 2.0);
        assert!((classic - p).norm() > 0.4 * p.norm());
        assert!(
            (e.position - p).norm() < 0.15 * p.norm(),
            "{:?} vs {p:?}",
            e.position
        );
    }

    #[test]
    fn an_offset_turning_with_the_hand_is_recognised() {
        // A 20 mg offset in the body frame, the hand yawing 60° while it moves: the leak is
        // (R(t) − R₀)·x, zero at the start and largest at the end.
        let x = Vector3::new(0.2, -0.1, 0.05);
        let t = 2.5;
        let yaw = |s: f64| min_jerk(s, t, 60f64.to_radians());
        let (v, p, a_end, shape) = simulate(t, yaw, |_, m| m * x);
        let e = shape.explain(t, v, a_end, &PRIORS);
        let classic = v * (t / 2.0);
        let (model_err, classic_err) = ((e.position - p).norm(), (classic - p).norm());
        assert!(
            model_err < 0.25 * classic_err,
            "model {model_err:.4} m, classic {classic_err:.4} m"
        );
    }

    #[test]
    fn an_out_and_back_turn_is_explained() {
        // The hand turns 45° and back: the offset's leak comes and goes and is gone at rest,
        // so the rest reading says nothing of it; the velocity error must carry the model.
        let x = Vector3::new(0.15, 0.15, 0.0);
        let t = 3.0;
        let yaw = |s: f64| {
            let half = t / 2.0;
            if s < half {
                min_jerk(s, half, 45f64.to_radians())
            } else {
                45f64.to_radians() - min_jerk(s - half, half, 45f64.to_radians())
            }
        };
        let (v, p, a_end, shape) = simulate(t, yaw, |_, m| m * x);
        let e = shape.explain(t, v, a_end, &PRIORS);
        assert!(a_end.norm() < 1e-9);
        let model_err = (e.position - p).norm();
        assert!(
            model_err < 0.05 * p.norm(),
            "model off by {model_err:.4} m of {:.4} m",
            p.norm()
        );
    }

    #[test]
    fn velocity_at_the_end_is_the_velocity_error_it_explains() {
        let b = Vector3::new(0.02, 0.01, 0.0);
        let t = 2.0;
        let (v, _, a_end, shape) = simulate(t, |s| 0.3 * s, |s, m| b * (s / t) + m * b);
        let e = shape.explain(t, v, a_end, &PRIORS);
        assert!((e.velocity_at(t, t, &shape) - v).norm() < 0.1 * v.norm());
    }
}
