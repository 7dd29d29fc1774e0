//! Rests under a tremor: a hand that has stopped moving on purpose while it still shakes at
//! 4–12 Hz.
//!
//! The rest detector looks for a window in which the rate is near zero and the force steady.
//! Under a 1 cm, 8 Hz tremor the hand accelerates by 25 m/s² and turns at 150 °/s at rest, so
//! no window is ever still: the motion that began when the tremor set in never ended, its
//! position σ passed its limit within seconds (7.3 s in the demo) and the target held for the
//! rest of the session. No tremor user grasped in position mode (0 of 100 per cell).
//!
//! **What says the hand has stopped** is what a tremor leaves alone, the low frequencies.
//! The start-frame linear acceleration and the orientation go through an 8th-order
//! Butterworth low-pass at [`CORNER_HZ`], which takes 51 dB off a 4.2 Hz shake (the slow end
//! of a parkinsonian tremor). A hand holds where its tremor-band acceleration or turn is above
//! [`TREMOR_RMS`] or [`TREMOR_TURN_RMS`] and its low-passed acceleration stays steady and its
//! low-passed orientation still for [`HOLD_S`]. Two choices there:
//!
//! - The orientation's rate, not the gyro's: a tremor that rolls and pitches out of phase
//!   cones, and a coning rotation's body rate has a mean of ½ α₁ α₂ ω (2–4 °/s for these
//!   tremors) while the hand goes nowhere. Through the gyro, no hold was ever found.
//! - Steady, not small: a tilt error leaks a constant acceleration in, which the hold then
//!   levels out. Required to be small, a hand whose estimate leaked 0.08 m/s² was never found
//!   calm again and ran off 0.4 m.
//!
//! **A held hand keeps its tremor's velocity** (0.5 m/s at 1 cm and 8 Hz), so it is not given
//! zero velocity as a rest is: that would start the next motion that far off. The strapdown
//! goes on at the full rate (low-passing the sensors first would rectify the tremor's rotation
//! against its acceleration into a bias of about 0.5 m/s²), and what a hold corrects is only
//! what a held hand has not got:
//!
//! - the velocity's low-frequency part, taken off: the velocity becomes the integrated one
//!   less its low-pass, with no step in position;
//! - the position that velocity error built up since the motion began, taken as grown evenly,
//!   taken back as a correction is (spread, at most [`MAX_CORRECTION_SPEED`]);
//! - the low-passed force's tilt and vertical offset, trimmed (see [`Trim`]).
//!
//! **The low-pass lags**, by about 0.4 s: a hold is found about 1 s after the hand stopped
//! and ends about 0.35 s after it moved on. What the hold's last moments took off the hand, from
//! the last sample its low-passed force was quiet on, is given back when it ends; a hold is
//! not looked for again until the low-pass has forgotten the last one (as after a rest). A
//! hold shorter than that never comes, so a pause of under about a second is a motion.
//!
//! Measured (2026-12-24, `demo` with the datasheet glove and the canceller, a campaign of 10
//! places × 10 noise seeds with two other balls, places and seeds held out of the tuning):
//! essential tremor grasps 100 of 100 alone and assisted; parkinsonian 90 of 100 alone, 100 of
//! 100 assisted (docs/teleop.md). A glove without a tremor, or slower than [`MIN_RATE_HZ`],
//! estimates bit for bit as before. The trade-offs: a voluntary glide steadier than the calm
//! threshold for [`HOLD_S`] is taken for a hold and its velocity taken off; a hold is not a
//! rest to the estimate's consumers (it does not say `still`: what moves in it is the hand's), so
//! the arm carries what the canceller leaves of the tremor while the hand holds; and a held hand's
//! absolute position is known to a centimetre or so, a rest's to millimetres (20 cm reaches
//! under a tremor ended 2.5–11.5 mm off).

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

#[cfg(doc)]
use super::MAX_CORRECTION_SPEED;
use super::{FullEstimator, ZUPT_SPREAD_S};
use crate::signal::Butterworth;

/// The low-pass's corner (Hz): above a reach's content, far enough under 4 Hz to take a
/// tremor off by 50 dB at eighth order.
pub const CORNER_HZ: f64 = 2.0;
/// Tremor-band RMS of the linear acceleration (m/s²) above which the hand has a tremor: a
/// 5 mm, 5 Hz tremor reads 3.5, a reach's content above 3 Hz well under 0.5.
pub const TREMOR_RMS: f64 = 1.0;
/// …or tremor-band RMS of the orientation (rad) above which it has one: a wrist that shakes
/// by 1° reads 0.012, a hand that turns on purpose well under 0.002.
pub const TREMOR_TURN_RMS: f64 = 0.005;
/// How long the low-passed motion must stay calm for a hold (s): a 3 s reach's acceleration
/// is under [`HOLD_ACCEL`] for 0.36 s around its middle.
pub const HOLD_S: f64 = 0.3;
/// Largest low-passed linear acceleration of a held hand (m/s²): a parkinsonian 1.5 cm,
/// 4.2 Hz tremor leaves 0.03 through the low-pass.
pub const HOLD_ACCEL: f64 = 0.08;
/// Low-passed speed (m/s) above which a calm hand is still taken to be moving (see `holds`),
/// unless the estimator's own velocity σ is larger: in the tremor demos the holds at the ends
/// of motions read 0.003–0.08 m/s, those a short reach gave mid-way 0.15.
pub const HOLD_SPEED: f64 = 0.1;
/// How long a hand must stay calm for a hold whatever its low-passed speed (s).
pub const HOLD_TRUST_S: f64 = 1.0;
/// Largest low-passed rate of a held hand (rad/s): that tremor's 4° leave 0.3 °/s.
pub const HOLD_RATE: f64 = 0.017_453_292_519_943_295;
/// How fast the reference a held hand's low-passed acceleration stays near follows it (s):
/// as fast as the levelling moves it.
const STEADY_TAU_S: f64 = 0.5;
/// The largest low-passed acceleration of a held hand, in calm thresholds: a tilt error of
/// 1.9°, beyond which a steady force is a steady push…
const MAX_LEAK: f64 = 4.0;
/// …and of one a hold begins on: 0.9°.
const MAX_ONSET_LEAK: f64 = 2.0;
/// The slowest glove a tremor is looked for on (Hz): 2.5 samples per cycle of the band's top,
/// 12 Hz. (The 2010 board's 15 Hz would alias motion into the band.)
pub const MIN_RATE_HZ: f64 = 30.0;
/// The tremor band's lower edge for its RMS (Hz), and that RMS's time constant (s).
const BAND_HZ: f64 = 3.0;
const BAND_TAU_S: f64 = 1.0;
/// The most of a hold's end that is taken back (s): the low-pass's delay and then some.
const REVERT_S: f64 = 0.8;
/// How fast a hold trims toward the low-passed force (1/s): slow against the low-pass's
/// delay, so the loop does not ring.
const LEVEL_GAIN: f64 = 1.0;
/// The turn past which the orientation is measured from afresh (rad).
const MAX_TURN_RAD: f64 = 0.5;

/// Three axes of one low-pass.
#[derive(Clone, Copy, Debug)]
struct Axes<const N: usize>([Butterworth<N>; 3]);

impl<const N: usize> Axes<N> {
    fn step(&mut self, x: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.0[i].step(x[i]))
    }

    fn settle(&mut self, x: &Vector3<f64>) {
        for (f, &v) in self.0.iter_mut().zip(x.iter()) {
            f.settle(v);
        }
    }
}

/// What one sample in motion found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct HoldStep {
    /// The hand holds (its velocity was corrected). The estimate does not say `still` then:
    /// a held hand under a tremor still moves, by the user's slow corrections and, since a hold
    /// ends about 0.35 s after the hand moves on, by the start of the next motion, and a
    /// consumer that holds at a rest would swallow both (see `docs/teleop.md`, "What a shown
    /// hold swallowed").
    pub holding: bool,
    /// …and how the strapdown is trimmed toward the low-passed force: what is left of the
    /// low-passed acceleration of a held hand is error.
    pub trim: Trim,
    /// A hold began with this sample, and the displacement (m) the velocity error it found
    /// added since the motion began, taken as grown evenly from nothing then…
    pub onset: Option<Vector3<f64>>,
    /// …or ended with it, giving back what it took off the hand since its low-passed force
    /// was last quiet ([`REVERT_S`] at most): the low-pass lags, and a hold ends after the hand
    /// has moved on.
    pub ended: Option<Reverted>,
}

/// A trim of the strapdown toward what a held hand's low-passed force says.
///
/// Its horizontal part is a tilt error leaking gravity in, and is levelled. Its vertical part
/// is rectified tremor: a gyro's scale and cross-axis errors turn the estimate back and forth
/// with the shake, in phase with the shake's acceleration, and the product has a mean
/// (0.005 m/s² on a datasheet glove under the essential tremor: 2 cm in 3 s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Trim {
    /// The turn (start frame, rad) that levels the tilt.
    pub turn: Vector3<f64>,
    /// The vertical acceleration offset (m/s²) added to the start-frame bias.
    pub lift: f64,
}

/// What a hold's end gives back.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Reverted {
    /// The displacement its corrections took off (m).
    pub displacement: Vector3<f64>,
    /// The trim that undoes its trims.
    pub trim: Trim,
}

/// What the rest detector and the error model know that a hold needs: the detector's
/// thresholds (force in m/s², rate in rad/s), under which a hold's never are, gravity as the
/// accelerometer reads it, and the velocity's σ.
#[derive(Clone, Copy, Debug)]
pub(super) struct RestReference {
    pub accel: f64,
    pub rate: f64,
    pub gravity: f64,
    /// The estimator's own velocity σ (m/s) since the last rest or hold: a low-passed velocity
    /// within it is no evidence that the hand still moves.
    pub velocity_sigma: f64,
}

impl RestReference {
    /// The largest low-passed acceleration of a calm hand (m/s²).
    fn calm_accel(&self) -> f64 {
        HOLD_ACCEL.max(2.0 * self.accel)
    }
}

/// One sample of a hold: its time step, the velocity correction then, the trim.
#[derive(Clone, Copy, Debug)]
struct Held {
    dt: f64,
    correction: Vector3<f64>,
    trim: Trim,
    /// The low-passed acceleration was under half the calm threshold: the hand had not begun
    /// to move on.
    quiet: bool,
}

/// The low-passed signals of one sample.
struct Slow {
    accel: Vector3<f64>,
    rate: Vector3<f64>,
    velocity: Vector3<f64>,
}

/// The hold detector and the velocity correction it applies; see the module docs.
#[derive(Clone, Debug)]
pub(super) struct TremorRests {
    accel: Axes<4>,
    /// The low-passed turn from `turn_from`, and its value at `last_turn`'s time.
    turn: Axes<4>,
    turn_from: UnitQuaternion<f64>,
    last_turn: Option<(f64, Vector3<f64>)>,
    velocity: Axes<4>,
    /// The tremor band of the linear acceleration and of the turn, and their mean squares.
    band: Axes<2>,
    band_power: f64,
    turn_band: Axes<2>,
    turn_power: f64,
    rate_hz: f64,
    /// The low-pass's delay at low frequencies (s).
    delay: f64,
    /// When the filters started from a settled state (after a rest or a gap).
    started: Option<f64>,
    calm_since: Option<f64>,
    /// When the motion the next hold ends began: the filters' start, or the last hold's end.
    moved_on: Option<f64>,
    /// The reference the low-passed acceleration of a calm hand stays near (m/s²), and how
    /// many samples it is the mean of.
    steady: Option<(Vector3<f64>, f64)>,
    holding: bool,
    /// The low-frequency velocity taken off the integrated one (m/s), and its values over the
    /// hold's last [`REVERT_S`] with their time steps.
    correction: Vector3<f64>,
    recent: VecDeque<Held>,
    recent_s: f64,
}

impl TremorRests {
    /// A detector for samples at about `rate_hz`; `None` under [`MIN_RATE_HZ`].
    pub fn for_rate(rate_hz: f64) -> Option<Self> {
        (rate_hz.is_finite() && rate_hz >= MIN_RATE_HZ).then(|| Self::new(rate_hz))
    }

    fn new(rate_hz: f64) -> Self {
        let low = Butterworth::<4>::low_pass(CORNER_HZ, rate_hz);
        let high = Butterworth::high_pass(BAND_HZ, rate_hz);
        // The group delay at a tenth of the corner, from the phase's slope.
        let w = 2.0 * std::f64::consts::PI * CORNER_HZ / rate_hz * 0.1;
        let delay = -low.response(w).arg() / w / rate_hz;
        Self {
            accel: Axes([low; 3]),
            turn: Axes([low; 3]),
            turn_from: UnitQuaternion::identity(),
            last_turn: None,
            velocity: Axes([low; 3]),
            band: Axes([high; 3]),
            band_power: 0.0,
            turn_band: Axes([high; 3]),
            turn_power: 0.0,
            rate_hz,
            delay,
            started: None,
            calm_since: None,
            moved_on: None,
            steady: None,
            holding: false,
            correction: Vector3::zeros(),
            recent: VecDeque::new(),
            recent_s: 0.0,
        }
    }

    /// A rest, or a gap: the velocity is the estimator's again and the filters start afresh.
    pub fn restart(&mut self) {
        if self.started.is_some() {
            *self = Self::new(self.rate_hz);
        }
    }

    /// One sample at `t` (`dt` after the last) in motion: the start-frame linear
    /// acceleration, the orientation, and the integrated velocity, which a hold corrects.
    pub fn update(
        &mut self,
        (t, dt): (f64, f64),
        linear: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
        velocity: &mut Vector3<f64>,
        rest: &RestReference,
    ) -> HoldStep {
        let integrated = *velocity + self.correction;
        let slow = self.low_passed(t, linear, orientation, &integrated);
        let was = self.holding;
        self.holding = self.holds(t, &slow, rest);
        let mut step = HoldStep {
            holding: self.holding,
            ..HoldStep::default()
        };
        if self.holding && !was {
            let moving = self.moved_on.map_or(0.0, |m| t - m);
            step.onset = Some((slow.velocity - self.correction) * (0.5 * moving));
        }
        if self.holding {
            step.trim = self.hold(
                dt,
                &slow,
                (rest.calm_accel(), rest.gravity),
                (&integrated, velocity),
            );
        } else if was {
            step.ended = Some(self.revert(velocity, &integrated));
            // As after a rest, the low-pass reads the hold for a while.
            self.started = Some(t);
            self.moved_on = Some(t);
        }
        step
    }

    /// One sample of a hold: the velocity less its low-frequency part; the trim.
    fn hold(
        &mut self,
        dt: f64,
        slow: &Slow,
        (calm_accel, gravity): (f64, f64),
        (integrated, velocity): (&Vector3<f64>, &mut Vector3<f64>),
    ) -> Trim {
        if self.recent.is_empty() {
            // What a short hold takes back: all of it.
            self.recent.push_back(Held {
                dt: 0.0,
                correction: self.correction,
                trim: Trim::default(),
                quiet: false,
            });
        }
        self.correction = slow.velocity;
        *velocity = integrated - self.correction;
        let measured = (slow.accel + Vector3::new(0.0, 0.0, gravity)).normalize();
        let trim = Trim {
            turn: measured.cross(&Vector3::z()) * (LEVEL_GAIN * dt),
            lift: slow.accel.z * LEVEL_GAIN * dt,
        };
        self.recent.push_back(Held {
            dt,
            correction: self.correction,
            trim,
            quiet: slow.accel.norm() < 0.5 * calm_accel,
        });
        self.recent_s += dt;
        while self.recent.len() > 1 && self.recent_s > REVERT_S {
            if let Some(old) = self.recent.pop_front() {
                self.recent_s -= old.dt;
            }
        }
        trim
    }

    /// The hold's corrections since the low-passed acceleration last read quiet taken back,
    /// [`REVERT_S`] at most: the hand had begun to move on in them. (Taking back a fixed
    /// span cost one of two tremors: 0.8 s undid short holds, 0.25 s left the rise.)
    fn revert(&mut self, velocity: &mut Vector3<f64>, integrated: &Vector3<f64>) -> Reverted {
        let from = self.recent.iter().rposition(|h| h.quiet).unwrap_or(0);
        let Some(before) = self.recent.get(from).map(|h| h.correction) else {
            return Reverted::default();
        };
        let mut out = Reverted::default();
        for h in self.recent.iter().skip(from + 1) {
            out.displacement += (h.correction - before) * h.dt;
            out.trim.turn -= h.trim.turn;
            out.trim.lift -= h.trim.lift;
        }
        self.recent.clear();
        self.recent_s = 0.0;
        self.correction = before;
        *velocity = integrated - before;
        out
    }

    /// The low-passed acceleration, rate and velocity at `t`.
    ///
    /// The rate that says the hand has stopped turning is the low-passed orientation's, not
    /// the low-passed gyro's: a tremor that rolls and pitches out of phase cones, and a coning
    /// rotation's body rate has a mean of ½ α₁ α₂ ω (2–4 °/s for these tremors) while the
    /// hand's orientation goes nowhere.
    fn low_passed(
        &mut self,
        t: f64,
        linear: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
        integrated: &Vector3<f64>,
    ) -> Slow {
        if self.started.is_none() {
            self.accel.settle(&Vector3::zeros());
            self.turn_from = *orientation;
            self.turn.settle(&Vector3::zeros());
            self.velocity.settle(integrated);
            self.band.settle(linear);
            self.turn_band.settle(&Vector3::zeros());
            self.started = Some(t);
            self.moved_on = Some(t);
        }
        let mut turned = (self.turn_from.inverse() * orientation).scaled_axis();
        if turned.norm() > MAX_TURN_RAD {
            // Far from where the turn is measured from: measure from here (a motion, not a
            // hold, turns that far).
            self.turn_from = *orientation;
            self.turn.settle(&Vector3::zeros());
            self.turn_band.settle(&Vector3::zeros());
            self.last_turn = None;
            self.calm_since = None;
            turned = Vector3::zeros();
        }
        let slow_turn = self.turn.step(&turned);
        let rate = match self.last_turn.replace((t, slow_turn)) {
            Some((t0, r0)) if t > t0 => (slow_turn - r0) / (t - t0),
            _ => Vector3::zeros(),
        };
        let share = (1.0 / (BAND_TAU_S * self.rate_hz)).min(1.0);
        self.band_power += (self.band.step(linear).norm_squared() - self.band_power) * share;
        self.turn_power += (self.turn_band.step(&turned).norm_squared() - self.turn_power) * share;
        Slow {
            accel: self.accel.step(linear),
            rate,
            velocity: self.velocity.step(integrated),
        }
    }

    /// Whether the hand holds at `t`: calm now, and calm for [`HOLD_S`] with a tremor when
    /// it was not holding.
    fn holds(&mut self, t: f64, slow: &Slow, rest: &RestReference) -> bool {
        // Steady, not small: a tilt error leaks a constant acceleration in that the hold's
        // levelling then takes out (at 0.08 m/s² of it, a hand that had stopped was never
        // found calm and its estimate ran off 0.4 m). The reference follows the levelling.
        // While a hold is awaited, the mean since the hand went calm (the low-pass leaves a
        // tremor's residue, 0.03 m/s² of a parkinsonian one, which a single sample would
        // carry); while it holds, following the levelling.
        let share = (1.0 / (STEADY_TAU_S * self.rate_hz)).min(1.0);
        let (reference, n) = match self.steady {
            Some((r, _)) if self.holding => (r + (slow.accel - r) * share, 1.0),
            Some((r, n)) if self.calm_since.is_some() => {
                ((r * n + slow.accel) / (n + 1.0), n + 1.0)
            }
            _ => (slow.accel, 1.0),
        };
        self.steady = Some((reference, n));
        let leak = if self.holding {
            MAX_LEAK
        } else {
            MAX_ONSET_LEAK
        };
        let calm = (slow.accel - reference).norm() < rest.calm_accel()
            && slow.accel.norm() < leak * rest.calm_accel()
            && slow.rate.norm() < HOLD_RATE.max(2.0 * rest.rate);
        if calm {
            self.calm_since.get_or_insert(t);
        } else {
            self.calm_since = None;
            return false;
        }
        // What the low-pass says lags the hand: right after a rest it still reads the
        // rest, and a motion that starts slowly looks calm for a while.
        let settled = self
            .started
            .is_some_and(|s| t - s >= HOLD_S + 2.0 * self.delay);
        let long_calm = self.calm_since.is_some_and(|c| t - c >= HOLD_S);
        let tremor = self.band_power > TREMOR_RMS * TREMOR_RMS
            || self.turn_power > TREMOR_TURN_RMS * TREMOR_TURN_RMS;
        // A short reach's low-passed acceleration can read calm for a hold's 0.3 s around its
        // middle, where it crosses zero, and as it slows, with the hand still going at up to
        // 0.15 m/s: that low-passed velocity is the hand's, not drift, and taking it off as
        // drift threw the reach away (a parkinsonian hand's estimate ended 17 cm off at a ball
        // 0.37 m from the base). A hold waits for it to fall, unless calm so long that the
        // velocity must be drift, or the velocity is within what the estimator itself says its
        // velocity may be off by. (Without that, an estimate that had run past the speed while
        // the user's corrections broke every calm within the second was never corrected
        // again: it ran off 11 m in a campaign trial.)
        let coasting = (slow.velocity - self.correction).norm()
            > HOLD_SPEED.max(rest.velocity_sigma)
            && !self.calm_since.is_some_and(|c| t - c >= HOLD_TRUST_S);
        self.holding || (settled && long_calm && tremor && !coasting)
    }
}

impl FullEstimator {
    /// Whether the hand holds under a tremor at `t` (see the module docs); a rest (`still`)
    /// restarts the detector. A hold's onset corrects the position its velocity error built
    /// up, spread like a correction; while it holds the strapdown is trimmed; a hold that ends
    /// gives back what its end took off and starts a motion where the hand then is.
    pub(super) fn hold_under_tremor(
        &mut self,
        (t, dt): (f64, f64),
        f: Vector3<f64>,
        still: bool,
    ) -> HoldStep {
        let Some(tremor) = &mut self.tremor else {
            return HoldStep::default();
        };
        if still {
            tremor.restart();
            return HoldStep::default();
        }
        let linear = self.q * f - Vector3::new(0.0, 0.0, self.g_ref) - self.accel_bias;
        let rest = RestReference {
            accel: self.o.still_accel,
            rate: self.o.still_gyro,
            gravity: self.g_ref,
            velocity_sigma: self.sigma.velocity,
        };
        let step = tremor.update((t, dt), &linear, &self.q, &mut self.v, &rest);
        if let Some(error) = step.onset {
            self.pending -= error;
            self.pending_rate = self.pending.norm() / ZUPT_SPREAD_S;
        }
        if step.holding {
            self.trim(&step.trim);
        }
        if let Some(back) = step.ended {
            self.trim(&back.trim);
            self.pending += back.displacement;
            self.pending_rate = self.pending.norm() / ZUPT_SPREAD_S;
            self.motion_start = self.p - self.hidden + self.pending;
            // The hold took the drift before it: the next rest explains what came after.
            self.start_error_model(t);
        }
        step
    }

    fn trim(&mut self, trim: &Trim) {
        let turn = UnitQuaternion::from_scaled_axis(trim.turn);
        self.q = turn * self.q;
        self.accel_bias.z += trim.lift;
        // The trim is no turn of the hand's: the detector measures turns past it.
        if let Some(tremor) = &mut self.tremor {
            tremor.turn_from = turn * tremor.turn_from;
        }
    }
}

#[cfg(test)]
mod tests;
