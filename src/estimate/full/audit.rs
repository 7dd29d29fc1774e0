//! Rests audited: a rest that was a slow motion after all.
//!
//! A slow reach reads as a rest. A 20 cm reach in 3 s accelerates by 0.13 m/s² at most, which
//! is gravity tilted by 0.7°: its force changes too slowly to unsettle a stillness window, a
//! sideways push barely changes |f|, and while the hand rests its tilt is levelled toward the
//! force, so the push is taken for tilt. The estimate stayed at rest through the whole reach
//! (125 mm RMS off on the evaluation set's reaches slowed 2.5×), and the slow and weak user
//! never grasped in position mode.
//!
//! What tells the two apart is the gyro. Over a few seconds the orientation the gyro alone
//! carries from a rest is good to a few hundredths of a degree, so gravity's direction stays
//! known without levelling, and whatever the force says beyond it is acceleration. The audit is
//! that strapdown: from a rest, on the gyro alone, against gravity as the rest read it, run
//! beside the estimate through rests and motions alike. A hand that rests leaves it at
//! millimetres; a slow reach moves it by a centimetre within its first second.
//!
//! - **A rest the audit says moved** (displacement over [`BREAK_M`] and velocity over
//!   [`BREAK_SPEED`]) is a motion from where the audit began: the estimate takes the audit's
//!   orientation, velocity and displacement, and what it corrected since is undone.
//! - **That motion is slow, and its velocity is the hand's, not drift:** it is integrated
//!   against the audit's gravity; no rest ends it while the velocity is over
//!   [`SLOW_REST_SPEED`] (a rest found halfway zeroed the reach's velocity, and the deceleration
//!   then read as a reach back), unless quiet for [`SLOW_TRUST_S`]; its shown position is not
//!   held as a hand that seems stopped is; its tilt is not pulled to the force as a long
//!   motion's is; and the rest that ends it corrects nothing, since what velocity is left is
//!   the hand still gliding.
//! - **Where it starts:** at the start rest, and at a rest after a motion once that has lasted
//!   [`START_AFTER_S`] (its first window may hold the last of the deceleration, which would
//!   read as gravity: a false motion at 2 cm/s). An audit carried through a motion into a rest
//!   is renewed once the rest has lasted [`START_AFTER_S`], and a clean one every [`RENEW_S`]
//!   of rest: its gravity is moved by the mean acceleration it read (from the window's mean
//!   instead, a reach that had begun in the window pulled gravity with it: 7 cm off in 3 s).
//! - **How long it is trusted:** [`HORIZON_S`] from where it started, and while the hand turns
//!   less than [`MAX_TURN_RAD`]: the gyro's leftover bias and its scale and cross-axis errors
//!   tilt the audit by their integrals. Past a turn the motion is an ordinary one again.
//!
//! Only gloves with a full gyro are audited, and its thresholds grow with the square root of
//! how much noisier than its profile the glove read at rest: on BROAD's real IMU (6.4–7.3×)
//! it never breaks a rest. Measured (2026-12-24, datasheet glove, seeds 0–3, RMS over the
//! session): the evaluation set's `reach-20cm` and `reach-diagonal` slowed 2–2.5× (reaches of
//! 2.4–3.75 s) are followed to 2.4–15 mm, against up to 138 mm before; 3× slower the 20 cm
//! reach to 6–15 mm and the diagonal only partly (51–201 mm); 4× slower both still fail; at
//! their own pace nothing changes (docs/teleop.md, "Slow and weak").

use nalgebra::{UnitQuaternion, Vector3};

use super::FullEstimator;

/// Displacement (m) and velocity (m/s) the audit must both pass for a rest to be a motion:
/// on a datasheet glove's rests it stays under a few millimetres and millimetres a second.
pub const BREAK_M: f64 = 0.01;
/// …and the velocity (m/s).
pub const BREAK_SPEED: f64 = 0.02;
/// How old an audit may be with its thresholds as they are (s); see `allowance`.
pub const BREAK_AGE_S: f64 = 2.0;
/// How long a rest must have lasted, the audit clean, for it to start afresh there (s).
pub const RENEW_S: f64 = 1.0;
/// How long an audit is trusted from where it started (s): the gyro's leftover bias tilts its
/// gravity by its integral, and the leak grows with time squared…
pub const HORIZON_S: f64 = 6.0;
/// …and how far the hand may turn from there (rad): the gyro's scale and cross-axis errors
/// tilt it by a share of each turn.
pub const MAX_TURN_RAD: f64 = 0.087_266_462_599_716_48;
/// A rest after a motion is audited from this long after it began (s): its first window may
/// hold the motion's last deceleration, which would read as gravity.
pub const START_AFTER_S: f64 = 0.5;
/// A slow motion the audit found rests only under this integrated speed (m/s)…
pub const SLOW_REST_SPEED: f64 = 0.015;
/// …or once quiet this long (s).
pub const SLOW_TRUST_S: f64 = 4.0;

/// How many times its thresholds an audit's velocity may be off `age` s after its gravity was
/// read: the gyro's leftover bias (0.01 °/s) tilts it by its integral, so the velocity error
/// grows with the time squared (2 cm/s in 4.5 s on a datasheet glove, where a false motion
/// then ran off 14 cm).
fn allowance(age: f64) -> f64 {
    (age / BREAK_AGE_S).powi(2).max(1.0)
}

/// The audit: a strapdown from a rest on the gyro alone, against gravity as that rest read it.
#[derive(Clone, Debug)]
pub(super) struct RestAudit {
    since: f64,
    /// Where the estimate was to end up, its corrections done, when it started (m).
    at: Vector3<f64>,
    q0: UnitQuaternion<f64>,
    q: UnitQuaternion<f64>,
    gravity: Vector3<f64>,
    last_accel: Vector3<f64>,
    last_omega: Option<Vector3<f64>>,
    v: Vector3<f64>,
    p: Vector3<f64>,
}

impl RestAudit {
    /// An audit from `t`, at orientation `q`, against `gravity` (start frame), the estimate
    /// settling at `at`.
    fn new(t: f64, at: Vector3<f64>, q: UnitQuaternion<f64>, gravity: Vector3<f64>) -> Self {
        Self {
            since: t,
            at,
            q0: q,
            q,
            gravity,
            last_accel: Vector3::zeros(),
            last_omega: None,
            v: Vector3::zeros(),
            p: Vector3::zeros(),
        }
    }

    /// One sample `dt` after the last: the bias-corrected rate and the specific force (body).
    fn step(&mut self, omega: &Vector3<f64>, f: &Vector3<f64>, dt: f64) {
        let w = (omega + self.last_omega.unwrap_or(*omega)) * 0.5;
        self.last_omega = Some(*omega);
        self.q *= UnitQuaternion::from_scaled_axis(w * dt);
        let accel = self.q * f - self.gravity;
        let v = self.v + (self.last_accel + accel) * 0.5 * dt;
        self.p += (self.v + v) * 0.5 * dt;
        self.v = v;
        self.last_accel = accel;
    }

    /// Starts afresh at `t` from a clean rest, the estimate settling at `at`: gravity moved by
    /// the mean acceleration it read since it started. (From the window's mean instead, a reach
    /// that had begun in the window pulled gravity with it: 0.015 m/s² off, 7 cm in 3 s.)
    fn renew(&mut self, t: f64, at: Vector3<f64>) {
        self.gravity += self.v / (t - self.since).max(1e-3);
        self.since = t;
        self.at = at;
        self.q0 = self.q;
        self.v = Vector3::zeros();
        self.p = Vector3::zeros();
        self.last_accel = Vector3::zeros();
    }

    /// Whether what it integrated by `t` says the hand moved, its thresholds `scale` times
    /// the datasheet's.
    fn moved(&self, t: f64, scale: f64) -> bool {
        self.p.norm() > BREAK_M * scale
            && self.v.norm() > BREAK_SPEED * scale * allowance(t - self.since)
    }

    /// Whether it is still to be trusted at `t`.
    fn trusted(&self, t: f64) -> bool {
        t - self.since <= HORIZON_S && self.turned() <= MAX_TURN_RAD
    }

    /// How far the hand turned since it started (rad).
    fn turned(&self) -> f64 {
        self.q0.angle_to(&self.q)
    }
}

/// What the audit keeps: the audit running, since when the slow motion it found goes on, and
/// since when the hand rests.
#[derive(Clone, Debug, Default)]
pub(super) struct Audit {
    running: Option<RestAudit>,
    pub(super) slow: Option<SlowMotion>,
    rest_since: Option<f64>,
    /// The hand has moved since the start rest.
    moved: bool,
}

/// A slow motion an audit found: since when, and the gravity (start frame) it is integrated
/// against, the audit's.
#[derive(Clone, Copy, Debug)]
pub(super) struct SlowMotion {
    since: f64,
    /// When the gravity it is integrated against was read.
    anchored: f64,
    pub(super) gravity: Vector3<f64>,
}

impl FullEstimator {
    /// Steps the audit (see the module docs) with the bias-corrected rate and force at `t`,
    /// `still` as the window found it. True when it finds the rest was a motion, which then is
    /// one.
    pub(super) fn audit_rest(
        &mut self,
        t: f64,
        (f, omega): (Vector3<f64>, Vector3<f64>),
        still: bool,
        dt: f64,
    ) -> bool {
        if self.attitude.is_none() {
            return false;
        }
        if let Some(a) = &mut self.audit.running {
            a.step(&omega, &f, dt);
            if !a.trusted(t) {
                // A turn ends what the audit assumed: the motion is no longer a slow translation.
                if a.turned() > MAX_TURN_RAD {
                    self.audit.slow = None;
                }
                self.audit.running = None;
            }
        }
        if !still {
            self.audit.rest_since = None;
            self.audit.moved = true;
            return false;
        }
        let rest_since = *self.audit.rest_since.get_or_insert(t);
        let scale = self.audit_scale();
        let lasted = t - rest_since;
        let at = self.p - self.hidden + self.pending;
        match &mut self.audit.running {
            None if lasted >= START_AFTER_S || !self.audit.moved => self.start_audit(t),
            None => {}
            Some(a) if a.moved(t, scale) => return self.take_audit(t),
            // Once the hand has rested a while, an audit carried from before this rest (through
            // the motion it ended) starts afresh, its gravity corrected by the mean acceleration
            // it read. Left to age, its thresholds grown, it missed the next slow reach (a 6 cm
            // descent); started from the window instead, it took a reach that had begun in the
            // window for gravity, and broke the rest the wrong way.
            Some(a) if a.since < rest_since && lasted >= START_AFTER_S => a.renew(t, at),
            // In a rest it started in, a clean audit is renewed every so often; one that is not
            // clean may be seeing a slow reach begin, and goes on.
            Some(a)
                if lasted >= RENEW_S
                    && t - a.since >= RENEW_S
                    && a.v.norm() < BREAK_SPEED * scale / 2.0 =>
            {
                a.renew(t, at)
            }
            Some(_) => {}
        }
        false
    }

    /// The rest was a motion from the audit's start: its orientation, velocity and
    /// displacement are the estimate's, and what the estimate corrected since is undone.
    fn take_audit(&mut self, t: f64) -> bool {
        let Some(audit) = self.audit.running.take() else {
            return false;
        };
        self.q = audit.q;
        self.v = audit.v;
        self.last_accel = audit.last_accel;
        self.p = audit.at + audit.p;
        self.pending = Vector3::zeros();
        self.hidden = Vector3::zeros();
        self.moving_since = audit.since;
        self.motion_start = audit.at;
        self.start_error_model(audit.since);
        self.was_still = false;
        // Carried on: the rest that ends the slow motion is audited against the same gravity.
        self.audit = Audit {
            slow: Some(SlowMotion {
                since: t,
                anchored: audit.since,
                gravity: audit.gravity,
            }),
            running: Some(audit),
            rest_since: None,
            moved: true,
        };
        true
    }

    /// Starts an audit at `t` from the window's mean force. (A single sample's noise, 7 mm/s²
    /// on a datasheet part, integrates to a centimetre in a second, so the window must be
    /// full.)
    fn start_audit(&mut self, t: f64) {
        let span = self.window.front().map_or(0.0, |w| t - w.0);
        if span < 0.9 * self.o.still_window {
            return;
        }
        let mean = self.window_force_mean();
        let at = self.p - self.hidden + self.pending;
        self.audit.running = Some(RestAudit::new(t, at, self.q, self.q * mean));
    }

    /// How many times the datasheet's the audit's thresholds are: the square root of how much
    /// noisier than its profile the glove read at the start rest. (BROAD's real IMU reads
    /// 6.4–7.3 times noisier than `imu6`, and its audits drifted 1.4–2 cm/s in 1.5 s of
    /// rest: at the datasheet's thresholds, 92 % of its rest samples recognised became 35 %.)
    fn audit_scale(&self) -> f64 {
        self.noise_ratio.sqrt().max(1.0)
    }

    /// Whether a rest may begin now: not in a slow motion the audit found while its velocity
    /// is the hand's (see the module docs), unless quiet for [`SLOW_TRUST_S`].
    pub(super) fn rest_allowed(&self, t: f64) -> bool {
        let Some(SlowMotion {
            since, anchored, ..
        }) = self.audit.slow
        else {
            return true;
        };
        self.v.norm() < SLOW_REST_SPEED * self.audit_scale() * allowance(t - anchored)
            || self
                .quiet_since
                .is_some_and(|q| t - q.max(since) > SLOW_TRUST_S)
    }
}

#[cfg(test)]
mod tests;
