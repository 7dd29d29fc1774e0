//! A hand that steers by tilting, moved sample by sample toward what its user asks of it: the
//! hand of a user who drives the arm in rate mode and watches where it goes, so its motion
//! cannot be scripted ahead.
//!
//! - **Orientation** is a rotation vector θ from the neutral pose (start-frame axes, the way
//!   rate mode reads the turn), each component following its command as a critically damped
//!   second-order system: a wrist's tilt settles smoothly, without overshoot, in about
//!   4/ω seconds. A step command is a human's ballistic wrist turn; its rate stays continuous,
//!   so the gyro reads no impulse.
//! - **Body rate** is `J_r(θ) θ̇` (the right Jacobian of the rotation vector), exact, so the gyro
//!   reads what the orientation does.
//! - **Position** stays where the hand began: the sensor is taken to sit on the wrist's
//!   centre of rotation. A real hand's sensor sits a few centimetres out, so tilting 20° moves
//!   it about 1.5 cm, which rate mode never reads; what it adds to the accelerometer
//!   (ω²r ≲ 0.01 m/s² at these rates) is below the part's noise.
//! - **Fingers** bend toward their command with a first-order lag.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::HandTruth;

/// How fast the fingers follow their command (s, first-order time constant).
const FINGER_TAU_S: f64 = 0.15;

/// The hand's tilt and fingers, as they are.
#[derive(Clone, Debug)]
pub struct TiltHand {
    /// Rotation vector from the neutral pose (rad, start-frame axes).
    theta: Vector3<f64>,
    /// Its rate of change (rad/s).
    theta_rate: Vector3<f64>,
    /// Flexion of the index and the thumb (0 straight, 1 flexed).
    fingers: [f64; 2],
    /// Natural frequency of the tilt's response (rad/s).
    omega: f64,
}

impl TiltHand {
    /// A hand at its neutral pose, fingers straight, whose tilt settles at natural frequency
    /// `omega` (rad/s; a healthy wrist's deliberate turn settles in a third of a second at 12).
    pub fn at_neutral(omega: f64) -> Self {
        Self {
            theta: Vector3::zeros(),
            theta_rate: Vector3::zeros(),
            fingers: [0.0; 2],
            omega: omega.max(1e-3),
        }
    }

    /// The tilt from neutral (rotation vector, rad).
    pub fn tilt(&self) -> Vector3<f64> {
        self.theta
    }

    /// Moves the hand `dt` seconds on toward the tilt `command` (rotation vector from neutral,
    /// rad) and the fingers' `fingers`, each held over the step: the exact solution of the
    /// critically damped response, so the step size changes nothing.
    pub fn advance(&mut self, dt: f64, command: &Vector3<f64>, fingers: [f64; 2]) {
        if dt <= 0.0 || !dt.is_finite() {
            return;
        }
        let w = self.omega;
        let decay = (-w * dt).exp();
        let y0 = self.theta - command;
        let c = self.theta_rate + y0 * w;
        self.theta = command + (y0 + c * dt) * decay;
        self.theta_rate = (self.theta_rate - c * (w * dt)) * decay;
        let k = 1.0 - (-dt / FINGER_TAU_S).exp();
        for (f, target) in self.fingers.iter_mut().zip(fingers) {
            *f += (target.clamp(0.0, 1.0) - *f) * k;
        }
    }

    /// The hand as the glove's truth at time `t` (s).
    pub fn truth(&self, t: f64, label: &str) -> HandTruth {
        HandTruth {
            t,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            orientation: UnitQuaternion::from_scaled_axis(self.theta),
            angular_velocity: right_jacobian(&self.theta) * self.theta_rate,
            grip: 0.5 * (self.fingers[0] + self.fingers[1]),
            fingers: self.fingers,
            label: label.to_string(),
        }
    }
}

/// `J_r(θ)`: `Exp(θ + δ) ≈ Exp(θ) Exp(J_r(θ) δ)`, so the body rate of `Exp(θ(t))` is `J_r θ̇`.
fn right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let phi = theta.norm();
    let k = theta.cross_matrix();
    if phi < 1e-6 {
        return Matrix3::identity() - k * 0.5;
    }
    Matrix3::identity() - k * ((1.0 - phi.cos()) / (phi * phi))
        + k * k * ((phi - phi.sin()) / (phi * phi * phi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gyro_rate_is_the_orientation_s_and_the_tilt_settles_without_overshoot() {
        let mut hand = TiltHand::at_neutral(12.0);
        let command = Vector3::new(0.2, -0.3, 0.15);
        let dt = 0.005;
        let mut most = 0.0f64;
        for i in 0..200 {
            let before = hand.truth(i as f64 * dt, "");
            let mut probe = hand.clone();
            let h = 1e-6;
            probe.advance(h, &command, [1.0, 1.0]);
            let after = probe.truth(i as f64 * dt + h, "");
            let omega = (before.orientation.inverse() * after.orientation).scaled_axis() / h;
            assert!(
                (omega - before.angular_velocity).norm() < 1e-4 * (1.0 + omega.norm()),
                "step {i}: {omega} vs {}",
                before.angular_velocity
            );
            hand.advance(dt, &command, [1.0, 1.0]);
            for axis in 0..3 {
                most = most.max(hand.tilt()[axis] / command[axis]);
            }
        }
        // Critically damped: it never passes the command, and after 1 s (12 time constants)
        // it is there.
        assert!(most <= 1.0 + 1e-9, "{most}");
        assert!((hand.tilt() - command).norm() < 1e-4, "{}", hand.tilt());
        assert!(hand.truth(1.0, "").fingers[0] > 0.99);
    }

    #[test]
    fn the_step_size_changes_nothing() {
        let command = Vector3::new(0.0, 0.25, 0.0);
        let (mut fine, mut coarse) = (TiltHand::at_neutral(10.0), TiltHand::at_neutral(10.0));
        for _ in 0..100 {
            fine.advance(0.001, &command, [0.0; 2]);
        }
        coarse.advance(0.1, &command, [0.0; 2]);
        assert!((fine.tilt() - coarse.tilt()).norm() < 1e-12);
        assert!((fine.theta_rate - coarse.theta_rate).norm() < 1e-10);
    }
}
