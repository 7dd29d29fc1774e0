//! The estimator's own uncertainty (position and heading σ, grown from the profile's error
//! sizes and from what the rests revealed) and what follows from it: whether the position can
//! be followed at all.

use nalgebra::Vector3;

use super::{FullEstimator, MAX_CORRECTION_SPEED, MAX_CORRECTION_STEP_M};

/// What fraction of a motion's position uncertainty a zero-velocity update leaves: the error
/// model removes a constant error, a ramp and a turning offset, not what varied otherwise.
/// (0.3 with the constant error alone; kept at 0.3 with the model, the median σ was 7.9× the
/// median error on six datasheet sessions; at 0.1, 3.1×, the error within 3σ in 98.2 %.)
const ZUPT_RESIDUAL: f64 = 0.1;

/// The estimator's own uncertainty (1σ), grown from the profile's error sizes.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Sigma {
    /// Heading drift (rad): grows always; nothing in the sensors corrects yaw.
    heading: f64,
    /// Velocity (m/s) since the last rest (or hold under a tremor).
    pub(super) velocity: f64,
    /// Position (m) grown since the last rest…
    motion: f64,
    /// …and left over by the rests before it.
    floor: f64,
}

impl FullEstimator {
    /// Grows the uncertainty over a sample; a rest onset keeps part of the motion's.
    pub(super) fn grow_sigma(&mut self, still: bool, zupt: bool, dt: f64) {
        let s = &mut self.sigma;
        s.heading += self.o.heading_rate_sigma * dt;
        if still {
            if zupt {
                s.floor = s.floor.hypot(ZUPT_RESIDUAL * s.motion);
            }
            s.velocity = 0.0;
            s.motion = 0.0;
        } else {
            let accel = (self.o.accel_sigma * self.noise_ratio).max(self.observed_accel_error);
            s.velocity += accel * dt;
            s.motion += s.velocity * dt;
        }
    }

    /// Position reliability: a motion whose σ grew past `max_motion_sigma` holds the shown
    /// position where it then was (no step while the hand moves); the rest that ends the motion
    /// re-anchors the estimate where the motion began, dropping all it integrated, and the shown
    /// position goes back there as a correction does (at most [`MAX_CORRECTION_SPEED`] and
    /// [`MAX_CORRECTION_STEP_M`] a sample), still unreliable, so teleop holds until it is there
    /// and re-anchors after: the arm never follows the return. Where the motion began is bounded
    /// by what the hand can reach from there; where the integration had got to is not, since σ
    /// comes from the profile and a real glove is worse: re-anchored there, BROAD's breaks ended
    /// a median 91 cm from the hand, at the motion's start 0.2 cm (BROAD's IMU goes back to
    /// where it started). σ keeps the motion's share on its floor: where the hand is from the
    /// start is no longer known, though its motion from here on is. Without any of this,
    /// BROAD's breaks ended a median 673 m from the hand.
    ///
    /// The motion the re-anchoring dropped is over for the error model too: a hold under a
    /// tremor re-anchors while the estimator's motion goes on, and the rest that ends it must
    /// explain only what was integrated since. (Spanning the dropped 90 s, a rest after a
    /// phone-vibration hold on BROAD read a leftover acceleration of millimetres per s² as
    /// metres of error, and played them out at correction speed: 545 and 743 cm RMS.)
    pub(super) fn check_reliable(&mut self, zupt: bool, (t, dt): (f64, f64)) {
        let Some(held) = self.held else {
            if self.sigma.motion > self.o.max_motion_sigma {
                self.held = Some(self.p - self.hidden);
            }
            return;
        };
        if zupt && !self.returning {
            self.p = self.motion_start;
            self.pending = Vector3::zeros();
            self.hidden = Vector3::zeros();
            self.returning = true;
            self.start_error_model(t);
            let s = &mut self.sigma;
            s.floor = s.floor.hypot(s.motion);
            s.motion = 0.0;
        }
        if self.returning {
            let to = self.p - self.hidden - held;
            let cap = (MAX_CORRECTION_SPEED * dt).min(MAX_CORRECTION_STEP_M);
            if to.norm() <= cap {
                self.held = None;
                self.returning = false;
            } else {
                self.held = Some(held + to * (cap / to.norm()));
            }
        }
    }

    /// Heading σ (rad): the drift, and scale and cross-axis errors over the rotation from the
    /// start pose (they undo themselves when the hand turns back, so they scale with where it
    /// is, not with how much it turned on the way).
    ///
    /// Per sample, so without trigonometry: the angle turned is taken as its chord
    /// `2 sin(θ/2)` (1.41 for 90°), and roots of sums instead of `hypot` (whose overflow guard
    /// these magnitudes never need). With `angle_to` and `hypot` the live estimator ran 44 %
    /// slower (4.47 against 7.92 M samples/s).
    pub(super) fn heading_sigma(&self) -> f64 {
        let turned = 2.0 * (self.aligned_from_start * self.q).imag().norm();
        let t = self.o.turn_sigma * turned;
        (self.sigma.heading * self.sigma.heading + t * t).sqrt()
    }

    /// Position σ (m): what grew since the last rest, what rests left, and the heading error
    /// swinging the whole displacement from the start.
    pub(super) fn position_sigma(&self) -> f64 {
        let s = &self.sigma;
        let swing = self.p.norm() * self.heading_sigma().min(std::f64::consts::PI);
        (s.floor * s.floor + s.motion * s.motion + swing * swing).sqrt()
    }
}
