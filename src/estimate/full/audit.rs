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
//!   Renewing assumes the hand rests, so it waits until the audit's velocity has held, for
//!   [`START_AFTER_S`], within [`FLAT_SPEED`] of the drift it has read at since it started; a
//!   break in the window's rest shorter than [`FLICKER_S`] does not restart that wait.
//! - **Where the hand settled:** an audit carried into a rest marks the first point where its
//!   velocity has held for [`SETTLED_S`], and keeps the mark until it is renewed, through the
//!   motions after it. Its velocity there is drift; what changes it since is the hand. So a
//!   carried audit also breaks a rest by what it read since the mark, as an audit renewed there
//!   would, and the motion it finds starts at the mark. Aged, its own thresholds
//!   had grown past a 6 cm descent at 5 cm/s, which the window took for a rest where its speed
//!   was steady: in the slow and weak user's campaign that was most of the assisted misses.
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

use std::collections::VecDeque;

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
/// A rest the window breaks for no longer than this goes on for the audit (s): a datasheet
/// glove's window drops out of a rest for a sample or two now and then (three times in 0.9 s
/// of one traced rest), and each drop restarted the wait before a renewal, until the renewal
/// fell into the next motion.
pub const FLICKER_S: f64 = 0.05;
/// How far an audit's velocity may stray over [`START_AFTER_S`] of rest from the drift it has
/// read at since it started, for it to be renewed there (m/s): a resting hand's noise and
/// leftover bias move it by a millimetre a second or so, a slow reach beginning by
/// centimetres. Renewed while a 6 cm descent began, an audit took the descent's speed for
/// drift, and read its end as a motion up. (Against no drift at all, BROAD's audits, which
/// drift steadily at up to 3 cm/s², were never renewed, and broke its rests.)
pub const FLAT_SPEED: f64 = 0.003;
/// How long a carried audit's velocity must have held as [`FLAT_SPEED`] says for the hand to be
/// marked as settled there (s): the first of a rest may hold a slow motion's last
/// deceleration.
pub const SETTLED_S: f64 = 0.2;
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
    /// Where, carried into a rest, it first read the hand settle since it started: kept
    /// through the motions after it, so that a rest the window finds inside a slow motion is
    /// judged against it.
    settled: Option<RestMark>,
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
            settled: None,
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
        self.settled = None;
    }

    /// Marks where it is at `t` as where the hand settled, the estimate settling at `at`.
    fn settle(&mut self, t: f64, at: Vector3<f64>) {
        self.settled = Some(RestMark {
            t,
            v: self.v,
            p: self.p,
            at,
            q: self.q,
        });
    }

    /// What it would read at `t` had it been renewed where the hand settled: the gravity
    /// error its velocity there says it read with (m/s²), and the velocity and displacement
    /// since, that error taken off.
    fn since_settled(&self, mark: &RestMark, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let drift = mark.v / (mark.t - self.since).max(1e-3);
        let dt = t - mark.t;
        let v = self.v - mark.v - drift * dt;
        let p = self.p - mark.p - mark.v * dt - drift * (0.5 * dt * dt);
        (drift, v, p)
    }

    /// Starts afresh from where the hand settled, as if renewed there, at `t`: gravity moved
    /// by the mean acceleration it read until then, and what it read since kept as the hand's.
    fn renew_from_settled(&mut self, t: f64) {
        let Some(mark) = self.settled.take() else {
            return;
        };
        let (drift, v, p) = self.since_settled(&mark, t);
        self.gravity += drift;
        self.v = v;
        self.p = p;
        self.last_accel -= drift;
        self.since = mark.t;
        self.at = mark.at;
        self.q0 = mark.q;
    }

    /// Whether what it integrated since the hand settled says the hand moved by `t`, by the
    /// thresholds of an audit renewed there (`scale` times the datasheet's).
    fn moved_since_settled(&self, t: f64, scale: f64) -> bool {
        let Some(mark) = &self.settled else {
            return false;
        };
        let (_, v, p) = self.since_settled(mark, t);
        p.norm() > BREAK_M * scale && v.norm() > BREAK_SPEED * scale * allowance(t - mark.t)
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

/// A carried audit where a rest began, once its velocity had settled.
#[derive(Clone, Copy, Debug)]
struct RestMark {
    t: f64,
    v: Vector3<f64>,
    p: Vector3<f64>,
    /// Where the estimate was to end up then (m).
    at: Vector3<f64>,
    q: UnitQuaternion<f64>,
}

/// What the audit keeps: the audit running, since when the slow motion it found goes on, and
/// since when the hand rests.
#[derive(Clone, Debug, Default)]
pub(super) struct Audit {
    running: Option<RestAudit>,
    pub(super) slow: Option<SlowMotion>,
    rest_since: Option<f64>,
    /// Since when the window has not called the hand still, in a rest that goes on.
    broken_since: Option<f64>,
    /// The running audit's velocity over the rest's last [`START_AFTER_S`].
    recent: VecDeque<(f64, Vector3<f64>)>,
    /// The hand has moved since the start rest.
    moved: bool,
}

impl Audit {
    /// The window does not call the hand still at `t`: the rest ends once that has lasted
    /// [`FLICKER_S`].
    fn unsteady(&mut self, t: f64) {
        self.moved = true;
        let since = *self.broken_since.get_or_insert(t);
        if t - since >= FLICKER_S {
            self.rest_since = None;
            self.recent.clear();
        }
    }

    /// Records the running audit's velocity at the rest's sample `t` (the rest began at
    /// `rest_since`, the estimate settling at `at`); an audit carried into the rest whose
    /// velocity has held (see [`FLAT_SPEED`]) for [`SETTLED_S`] is settled there, if it was not
    /// before. Whether its velocity has held over the last [`START_AFTER_S`].
    fn track(&mut self, t: f64, rest_since: f64, at: Vector3<f64>, scale: f64) -> bool {
        let Some(a) = &mut self.running else {
            return true;
        };
        let recent = &mut self.recent;
        recent.push_back((t, a.v));
        while recent.get(1).is_some_and(|w| t - w.0 >= START_AFTER_S) {
            recent.pop_front();
        }
        // Held: changed since `w` by no more than the drift it has read at on the mean since it
        // started (a gravity misread grows its velocity steadily; on BROAD's IMU at 3 cm/s²).
        let (v, rate) = (a.v, a.v / (t - a.since).max(1e-3));
        let held =
            |w: &(f64, Vector3<f64>)| ((v - w.1) - rate * (t - w.0)).norm() < FLAT_SPEED * scale;
        // Looked for only while there is none: the search runs back over the recent samples.
        if a.settled.is_none()
            && a.since < rest_since
            && recent
                .iter()
                .rev()
                .find(|w| t - w.0 >= SETTLED_S)
                .is_some_and(held)
        {
            a.settle(t, at);
        }
        recent
            .front()
            .is_some_and(|w| t - w.0 >= 0.95 * START_AFTER_S && held(w))
    }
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
            self.audit.unsteady(t);
            return false;
        }
        self.audit.broken_since = None;
        let rest_since = *self.audit.rest_since.get_or_insert(t);
        let scale = self.audit_scale();
        let lasted = t - rest_since;
        let at = self.p - self.hidden + self.pending;
        let flat = self.audit.track(t, rest_since, at, scale);
        match &mut self.audit.running {
            None if lasted >= START_AFTER_S || !self.audit.moved => self.start_audit(t),
            None => {}
            Some(a) if a.moved(t, scale) => return self.take_audit(t),
            // An audit carried into the rest is also judged by what it read since the hand
            // last settled, by the thresholds of an audit started there: aged, its own had grown
            // past a 6 cm descent that began in a rest.
            Some(a) if a.since < rest_since && a.moved_since_settled(t, scale) => {
                a.renew_from_settled(t);
                return self.take_audit(t);
            }
            // Once the hand has rested a while, an audit carried from before this rest (through
            // the motion it ended) starts afresh, its gravity corrected by the mean acceleration
            // it read. Left to age, its thresholds grown, it missed the next slow reach (a 6 cm
            // descent); started from the window instead, it took a reach that had begun in the
            // window for gravity, and broke the rest the wrong way. In a rest it started in, a
            // clean audit is renewed every so often; one that is not clean may be seeing a slow
            // reach begin, and goes on. Either way only once its velocity has held.
            Some(a)
                if flat
                    && ((a.since < rest_since && lasted >= START_AFTER_S)
                        || (lasted >= RENEW_S
                            && t - a.since >= RENEW_S
                            && a.v.norm() < BREAK_SPEED * scale / 2.0)) =>
            {
                self.audit.recent.clear();
                a.renew(t, at)
            }
            Some(_) => {}
        }
        false
    }

    /// The rest was a motion from the audit's start: its orientation, velocity and
    /// displacement are the estimate's, and what the estimate corrected since is undone.
    fn take_audit(&mut self, t: f64) -> bool {
        let Some(mut audit) = self.audit.running.take() else {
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
        // From here the audit reads a motion: where the hand settles is to be found anew.
        audit.settled = None;
        // Carried on: the rest that ends the slow motion is audited against the same gravity.
        self.audit = Audit {
            slow: Some(SlowMotion {
                since: t,
                anchored: audit.since,
                gravity: audit.gravity,
            }),
            running: Some(audit),
            moved: true,
            ..Audit::default()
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
