//! Attitude for gloves with a full 3-axis gyro: VQF (Laidig & Seel, *Information Fusion* 91,
//! 2023) through the `vqf-rs` port, in its 6D (magnetometer-free) form.
//!
//! Why VQF and not our own complementary filter: on a real recorded IMU (BROAD, 30 trials) our
//! Mahony-style filter, which trusted the accelerometer only at rest and after 2 s of motion
//! within 0.5 % of 1 g, read the inclination 3.00° RMS off against VQF's 0.73°, and 15.3°
//! against 1.72° on the fast combined trial: VQF low-pass filters the specific force in an
//! almost-inertial frame (τ = 3 s), so linear accelerations average out instead of being
//! gated, and it estimates the gyro bias in motion as well as at rest. The `vqf-rs` port is
//! checked sample for sample against the Python reference (`vqf` on PyPI) in the tests.
//!
//! What stays ours: the start frame (yaw of the hand at the start, the initial tilt from the
//! mean force of the start rest), the gyro offset of the start rest (VQF sees the rate with it
//! taken off, so a part whose offset exceeds VQF's 2 °/s bias clip, an MPU-6050's ±20 °/s,
//! still finds rests and learns what is left), and the navigation orientation position is
//! integrated with (see [`super::FullEstimator`]).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use vqf_rs::VQF;

/// VQF with the start rest's gyro offset taken off its input, in the start frame.
pub(super) struct Attitude {
    vqf: VQF,
    /// The gyro offset measured in the start rest (rad/s), taken off before VQF sees the rate.
    start_bias: Vector3<f64>,
}

impl Attitude {
    /// A filter starting where the start rest ended: the hand at `start_from_hand`, the gyro
    /// offset `bias` (rad/s), samples `sample_time` seconds apart. The period is the stream's
    /// own, measured over the start rest, not the profile's: VQF's filters are designed for
    /// it, and a BROAD trial (285.7 Hz) read through the 200 Hz `imu6` profile ran its 3 s
    /// force filter at 2.1 s.
    pub(super) fn new(
        sample_time: f64,
        bias: Vector3<f64>,
        start_from_hand: &UnitQuaternion<f64>,
        rest_force: &Vector3<f64>,
    ) -> Self {
        let mut vqf = VQF::new(sample_time, None, None, None);
        // VQF's strapdown quaternion starts at the start pose, so its earth frame is the start
        // frame (its force correction turns about horizontal axes only: the heading stays).
        let q = start_from_hand.quaternion();
        let (b, a) = (vqf.coeffs().acc_lp_b, vqf.coeffs().acc_lp_a);
        let state = vqf.state_mut();
        state.gyr_quat = [q.w, q.i, q.j, q.k].into();
        // Its force filter starts as if it had read the start rest's mean force for ever:
        // left to itself it averages its first 3 s, and a reach begun within them pulled the
        // tilt 0.29° off on a noise-free stream.
        let f = start_from_hand * rest_force;
        for (i, x0) in [f.x, f.y, f.z].into_iter().enumerate() {
            state.acc_lp_state[i] = [x0 * (1.0 - b[0]), x0 * (b[2] - a[1])];
            state.last_acc_lp[i] = x0;
        }
        Self {
            vqf,
            start_bias: bias,
        }
    }

    /// One sample: body rate (rad/s, with its offset) and specific force (m/s²) over `dt`.
    pub(super) fn update(&mut self, gyro: &Vector3<f64>, accel: &Vector3<f64>, dt: f64) {
        let w = gyro - self.start_bias;
        self.vqf.update_gyr_with_ts([w.x, w.y, w.z], dt);
        self.vqf.update_acc([accel.x, accel.y, accel.z]);
    }

    /// `start_from_hand` as VQF has it.
    pub(super) fn start_from_hand(&self) -> UnitQuaternion<f64> {
        let q = self.vqf.quat_6d();
        UnitQuaternion::from_quaternion(Quaternion::new(q.0, q.1, q.2, q.3))
    }

    /// The gyro bias: the start rest's and what VQF learnt since (rad/s).
    pub(super) fn bias(&self) -> Vector3<f64> {
        let (b, _) = self.vqf.bias_estimate();
        self.start_bias + Vector3::new(b[0], b[1], b[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_the_start_pose_holds_and_a_residual_offset_is_learnt() {
        let bias = Vector3::new(0.01, -0.02, 0.005);
        let residual = Vector3::new(0.002, 0.0, -0.001);
        let tilted = UnitQuaternion::from_euler_angles(0.3, 0.1, 0.7);
        // Specific force of a hand held still at that tilt: gravity's reaction, body frame.
        let f = tilted.inverse() * Vector3::new(0.0, 0.0, 9.81);
        let mut a = Attitude::new(0.005, bias, &tilted, &f);
        assert!(a.start_from_hand().angle_to(&tilted) < 1e-9);
        for _ in 0..6000 {
            a.update(&(bias + residual), &f, 0.005);
        }
        // Tilt held by the force; heading drifted by what VQF had not learnt yet.
        let q = a.start_from_hand();
        let up = |q: &UnitQuaternion<f64>| q.inverse() * Vector3::z();
        assert!(
            up(&q).angle(&up(&tilted)) < 1e-3,
            "{}",
            up(&q).angle(&up(&tilted))
        );
        assert!(
            (a.bias() - (bias + residual)).norm() < 3e-4,
            "{:?}",
            a.bias()
        );
        assert!(
            a.vqf.rest_detected(),
            "30 s without motion is a rest to VQF"
        );
    }
}
