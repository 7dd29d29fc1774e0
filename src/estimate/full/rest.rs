//! Rests: finding them (stillness over a window, the rest reference adapting, the hand that
//! seems stopped before a window can say so) and what they correct (the motion's error model,
//! the leak of the quiet window, the accelerometer offset learnt over motions, the spread of a
//! correction).

use nalgebra::{UnitQuaternion, Vector3};

/// How much one motion's revealed acceleration error weighs against those before it.
const OBSERVED_WEIGHT: f64 = 0.5;

use super::{
    FullEstimator, MAX_CORRECTION_SPEED, MAX_CORRECTION_STEP_M, MAX_REST_SHIFT, REST_ADAPT_S,
    ZUPT_SPREAD_S,
};
use crate::estimate::zupt::MotionDrift;
use crate::glove::{G, GloveSample};

impl FullEstimator {
    /// Applies the next piece of the pending ZUPT correction.
    pub(super) fn apply_pending(&mut self, dt: f64) {
        let left = self.pending.norm();
        if left == 0.0 {
            return;
        }
        let cap = (MAX_CORRECTION_SPEED * dt).min(MAX_CORRECTION_STEP_M);
        let step = (self.pending_rate * dt).min(cap).min(left);
        let piece = self.pending * (step / left);
        self.p += piece;
        self.pending -= piece;
        if step >= left {
            self.pending = Vector3::zeros();
        }
    }

    /// The mean specific force (body) over the stillness window; zero while it is empty.
    pub(super) fn window_force_mean(&self) -> Vector3<f64> {
        let n = self.window.len().max(1) as f64;
        self.window.iter().map(|w| w.1).sum::<Vector3<f64>>() / n
    }

    /// Whether the hand is still at `s`, judged over the window `s` joins, not the orientation.
    pub(super) fn detect_still(
        &mut self,
        s: &GloveSample,
        f: Vector3<f64>,
        omega: Vector3<f64>,
        dt: f64,
    ) -> bool {
        // Still, over a short window: the rate is near zero, the specific force does not change
        // (a horizontal acceleration changes its direction even where it barely changes its
        // norm) and its norm is 1 g. None of this depends on the orientation estimate, so an
        // orientation error cannot hide stillness and feed on itself.
        let linear = self.q * f - Vector3::new(0.0, 0.0, self.g_ref) - self.accel_bias;
        self.window
            .push_back((s.t, f, omega.norm() < self.o.still_gyro, linear));
        while self
            .window
            .front()
            .is_some_and(|w| s.t - w.0 > self.o.still_window)
        {
            self.window.pop_front();
        }
        let span = self.window.front().map(|w| s.t - w.0).unwrap_or(0.0);
        let mean = self.window_force_mean();
        let steady = self
            .window
            .iter()
            .all(|w| w.2 && (w.1 - mean).norm() < self.o.still_accel);
        // A rest goes on while every sample since it began is steady: only a new rest needs a
        // full window. (After the initial alignment the window starts empty, and the 2010
        // board's 0.67 s window took the last 0.6 s of the start rest for motion.)
        let full_window = span >= self.o.still_window * 0.9 || self.was_still;
        let off_norm = (mean.norm() - self.g_ref).abs();
        // Only a steady window pays for the angles turned since the last rest and since gravity's
        // magnitude was read.
        let (turned, turned_norm) = if full_window && steady {
            let angle = |from: &UnitQuaternion<f64>| 2.0 * (from.inverse() * self.q).imag().norm();
            (
                angle(&self.rest_orientation),
                angle(&self.g_ref_orientation),
            )
        } else {
            (0.0, 0.0)
        };
        let quiet =
            full_window && steady && off_norm < self.o.still_accel + self.o.norm_leak * turned_norm;
        // At the peak of a smooth horizontal acceleration the force is steady for a moment and
        // its norm is barely above 1 g; only its direction gives it away. So a quiet window must
        // also point where gravity is expected (within ~1° of tilt) — unless it stays quiet for
        // `trust_quiet`, which recovers from an orientation error instead of feeding it.
        let gravity_body = self.q.inverse() * Vector3::new(0.0, 0.0, self.g_ref);
        let upright =
            (mean - gravity_body).norm() < self.o.still_direction + self.o.turn_leak * turned;
        if quiet {
            self.quiet_since.get_or_insert(s.t);
        } else {
            self.quiet_since = None;
        }
        let long_quiet = self
            .quiet_since
            .is_some_and(|q| s.t - q > self.o.trust_quiet);
        let still = self.rest_allowed(s.t)
            && (self.steady_rest(s.t, full_window && steady, mean)
                || (quiet && (upright || long_quiet)));
        if still {
            self.noise.add_rest(&(f - mean), &omega, dt);
            self.update_thresholds();
        }
        still
    }

    /// A hand that rests where scale and cross-axis errors read gravity a little off its first
    /// value (0.042 m/s² was enough) is steady but never "quiet": once steady for
    /// [`REST_ADAPT_S`] it is a rest, and the reference moves to what gravity reads there.
    /// Before, the velocity then grew without bound (42–75 cm by the end of a stream).
    pub(super) fn steady_rest(&mut self, t: f64, steady: bool, mean: Vector3<f64>) -> bool {
        if steady {
            self.steady_since.get_or_insert(t);
        } else {
            self.steady_since = None;
        }
        let long_steady = self.steady_since.is_some_and(|q| t - q > REST_ADAPT_S);
        if long_steady && (mean.norm() - self.g_ref).abs() < MAX_REST_SHIFT * G {
            self.g_ref += (mean.norm() - self.g_ref) * 0.1;
            self.g_ref_orientation = self.q;
            return true;
        }
        false
    }

    /// Rest onset: removes the position error the leftover velocity implies, learns accel bias.
    ///
    /// The window that found the rest was quiet from its first sample, so the motion ended
    /// there: what the integration added since is gravity leaking in through the motion's
    /// tilt error, known sample by sample and taken back exactly; the error model explains
    /// the motion up to the window. (Explaining the window with the motion, the 2010 board's
    /// 0.67 s window left the 2010 fixture 14.2 cm off live at the end.)
    pub(super) fn zupt_onset(&mut self, t: f64, dt: f64, v_before: Vector3<f64>) {
        // A slow motion's velocity was the hand's, carried against gravity as a rest read it:
        // what is left of it at the stop is the hand still gliding, not error.
        if self.audit.slow.take().is_some() {
            return;
        }
        let (t_quiet, v_err, leaked) = self.quiet_since_window(t, dt, v_before);
        let t_move = (t_quiet - self.error_since).max(dt);
        let n = self.window.len().max(1) as f64;
        let a_end = self.window.iter().map(|w| w.3).sum::<Vector3<f64>>() / n;
        let shape = self.shape.held_back(t - dt - t_quiet);
        let error = shape.explain(t_move, v_err, a_end, &self.o.zupt_priors);
        let seen = v_err.norm() / t_move;
        let ms = self.observed_accel_error.powi(2);
        self.observed_accel_error = (ms + (seen * seen - ms) * OBSERVED_WEIGHT).sqrt();
        // What the output hid is already off it: take it off the state at once, the rest of
        // the correction spread.
        self.p -= self.hidden;
        self.pending -= error.position + leaked - self.hidden;
        self.hidden = Vector3::zeros();
        if !self.offset_fixed {
            self.learn_offset(&error);
        }
        self.pending_rate = self.pending.norm() / ZUPT_SPREAD_S;
        self.accel_bias += error.constant * self.o.accel_bias_gain;
    }

    /// Where the quiet window that found a rest at `t` began within the motion: its time, the
    /// velocity integrated by then (the motion's velocity error), and the displacement
    /// integrated since (m). The window's accelerations are integrated backwards from the
    /// velocity before this sample.
    pub(super) fn quiet_since_window(
        &self,
        t: f64,
        dt: f64,
        v_before: Vector3<f64>,
    ) -> (f64, Vector3<f64>, Vector3<f64>) {
        let mut v = v_before;
        let mut leaked = Vector3::zeros();
        let mut later: Option<(f64, Vector3<f64>)> = None;
        let mut t_quiet = t - dt;
        // The window's samples before this one, newest first, back to the motion's start.
        for &(tk, _, _, a) in self.window.iter().rev().skip(1) {
            if tk < self.error_since {
                break;
            }
            if let Some((tl, al)) = later {
                let v_earlier = v - (a + al) * 0.5 * (tl - tk);
                leaked += (v + v_earlier) * 0.5 * (tl - tk);
                v = v_earlier;
            }
            later = Some((tk, a));
            t_quiet = tk;
        }
        (t_quiet, v, leaked)
    }

    /// Holds the shown position while the hand seems to have stopped (quiet for
    /// `seems_stopped`) but no rest has been found: what the integration adds then is
    /// most likely gravity leaking through the motion's tilt error. If the motion goes on, the
    /// hidden displacement comes back spread like a correction. (The 2010 board's window is
    /// 0.67 s: on the 2010 fixture the estimate ran off at 41 cm/s, 3.8 cm per sample, while
    /// the lifted hand held still.)
    pub(super) fn hide_if_stopped(
        &mut self,
        t: f64,
        f: Vector3<f64>,
        omega: Vector3<f64>,
        still: bool,
        moved: Vector3<f64>,
    ) {
        let quiet = omega.norm() < self.o.still_gyro;
        let keeps = quiet
            && self
                .quiet_anchor
                .is_some_and(|(_, f0)| (f - f0).norm() < self.o.still_accel);
        if !keeps {
            self.quiet_anchor = quiet.then_some((t, f));
        }
        // A slow motion the audit found is quiet and going: its displacement is the hand's.
        if still || self.audit.slow.is_some() {
            return;
        }
        let stopped = self
            .quiet_anchor
            .is_some_and(|(t0, _)| t - t0 >= self.o.seems_stopped);
        if stopped {
            self.hidden += moved;
        } else if self.hidden != Vector3::zeros() {
            self.p -= self.hidden;
            self.pending += self.hidden;
            self.pending_rate = self.pending.norm() / ZUPT_SPREAD_S;
            self.hidden = Vector3::zeros();
        }
    }

    /// Fuses what a motion said of the accelerometer offset with what the motions before it
    /// said: its likelihood is its posterior less the prior, about the offset as it was then
    /// taken off.
    pub(super) fn learn_offset(&mut self, error: &MotionDrift) {
        let sigma = self.o.zupt_priors.body_offset;
        if sigma <= 0.0 {
            return;
        }
        let prior_info = nalgebra::Matrix3::identity() / (sigma * sigma);
        let Some(post_info) = error.body_offset_cov.try_inverse() else {
            return;
        };
        let likelihood = post_info - prior_info;
        self.offset_info += likelihood;
        self.offset_eta += post_info * error.body_offset + likelihood * self.accel_offset;
        if let Some(cov) = (prior_info + self.offset_info).try_inverse() {
            self.accel_offset = cov * self.offset_eta;
        }
    }

    /// Motion onset: integrates the window from rest, since the motion began with it.
    pub(super) fn motion_onset(&mut self, t_now: f64, accel_world: Vector3<f64>) {
        // Motion onset: the window's samples were the start of this motion (a smooth start
        // looks still for a moment), so integrate them instead of starting from rest now.
        self.moving_since = self.window.front().map(|w| w.0).unwrap_or(t_now);
        self.motion_start = self.p - self.hidden + self.pending;
        self.start_error_model(self.moving_since);
        self.rest_orientation = self.q;
        let (mut v, mut p) = (Vector3::zeros(), self.p);
        let mut prev: Option<(f64, Vector3<f64>)> = None;
        for &(t, _, _, a) in &self.window {
            if let Some((pt, pa)) = prev {
                let v_new = v + (pa + a) * 0.5 * (t - pt);
                p += (v + v_new) * 0.5 * (t - pt);
                v = v_new;
            }
            prev = Some((t, a));
        }
        self.v = v;
        self.p = p;
        self.last_accel = accel_world;
    }
}
