//! Tremor cancelling on the hand path: an adaptive canceller that takes a 4–12 Hz tremor out of
//! the hand's pose without delaying the voluntary motion under it.
//!
//! A low-pass cannot do this. Today's smoothing (a first-order low-pass, τ = 30 ms) takes
//! 2.7 dB off a 5 Hz tremor and already delays a 1 Hz reach by 27 ms; one that takes 20 dB off
//! at 5 Hz (τ ≈ 0.32 s) delays the same reach by 174 ms (both measured in the tests), which a
//! user feels as a sluggish arm. A canceller instead *models* the tremor and subtracts the
//! model, so the voluntary motion passes through unfiltered.
//!
//! The model is a Fourier linear combiner locked onto the tremor, after Riviere's WFLC (used
//! in the Micron hand-held instrument): one oscillator for all six signals (the hand's three
//! position axes and its small rotation), a sine and cosine weight per signal. Three choices
//! make it fit a hand path:
//!
//! - **Fitted on the tremor alone, applied to the whole signal.** Each signal is high-passed
//!   (4th-order Butterworth at 0.6 × the band's low edge), so a reach, with most of its energy
//!   under 1.5 Hz, hardly moves the fit. The fitted phasor is then divided by the high-pass's
//!   response at the oscillator's frequency, which turns it back into the raw signal's:
//!   subtracting it adds no lag.
//! - **Least squares over a short memory (0.1 s), not LMS.** The fit follows a swelling
//!   tremor within a cycle, and its phasor's turning against the oscillator says how far off
//!   the oscillator's frequency is: the frequency follows it (a phase-locked loop). Fixed
//!   frequency grids (BMFLC, with LMS or least squares) were tried first and lost to a tremor
//!   whose frequency wanders by 1.5 Hz over seconds: 2–18 dB.
//! - **Orientation as a small rotation** from a reference that follows it through two slow
//!   stages, so what tremor the reference keeps (2 % at 8 Hz) goes back in small.
//!
//! Measured (the tests): 27 dB less tremor at 8 ± 1.5 Hz and 22 dB at 5 ± 0.8 Hz while the
//! hand reaches, voluntary motion up to 1.5 Hz through within 0.6 dB and 10 ms. The
//! trade-offs: it needs about half a second to lock on after a start or a reset; a voluntary
//! motion with energy in the band (a fast flick) is partly taken for tremor; and it assumes
//! samples at about the rate it was built for (the glove's; under 2.5 samples per cycle of the
//! band's top it is not built at all).

use std::f64::consts::PI;

use nalgebra::{Complex, Matrix2, UnitQuaternion, Vector2, Vector3};

use crate::signal::Butterworth;
use serde::{Deserialize, Serialize};

/// Whether and in which band the hand path's tremor is cancelled (TOML `"off"` or
/// `{ band = [4.0, 12.0] }`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TremorFilter {
    /// No cancelling.
    #[default]
    Off,
    /// Cancel a tremor between these frequencies (Hz).
    Band([f64; 2]),
}

impl TremorFilter {
    /// Essential and parkinsonian tremor together: 4–12 Hz.
    pub const TREMOR_BAND: Self = Self::Band([4.0, 12.0]);

    /// Why this filter cannot be built, if it cannot: a band within 2–20 Hz, low below high.
    pub fn check(&self) -> Result<(), super::MappingError> {
        match self {
            Self::Off => Ok(()),
            Self::Band([lo, hi])
                if lo.is_finite() && hi.is_finite() && 2.0 <= *lo && lo < hi && *hi <= 20.0 =>
            {
                Ok(())
            }
            Self::Band(b) => Err(super::MappingError::TremorBand(*b)),
        }
    }
}

/// How long the fit remembers (s): shorter follows a swelling tremor faster, longer is
/// steadier and lets less of a reach through.
const MEMORY_S: f64 = 0.1;
/// How much of the measured phase drift the frequency takes each sample.
const FREQUENCY_GAIN: f64 = 0.3;
/// The high-pass's corner as a share of the band's low edge.
const CORNER_SHARE: f64 = 0.6;
/// Time constant of the orientation's slowly following reference (s).
const SLOW_TAU_S: f64 = 0.3;
/// Ridge on the 2 × 2 fit, relative to its scale.
const RIDGE: f64 = 1e-6;

/// One signal's canceller: its high-pass, its part of the fit and its tremor's phasor.
#[derive(Clone, Debug)]
struct Channel {
    /// A 4th-order Butterworth high-pass.
    high_pass: Butterworth<2>,
    started: bool,
    /// Correlation of the high-passed signal with the filtered references.
    cross: Vector2<f64>,
    /// The fitted weights of `sin φ̂` and `cos φ̂`.
    weights: Vector2<f64>,
}

impl Channel {
    /// The high-passed `x`; the first sample settles the filter on it.
    fn high_pass(&mut self, x: f64) -> f64 {
        if !self.started {
            self.high_pass.settle(x);
            self.started = true;
        }
        self.high_pass.step(x)
    }

    /// The phase of this channel's tremor relative to the oscillator (rad).
    fn phase(&self) -> f64 {
        self.weights.y.atan2(self.weights.x)
    }
}

/// The canceller for a hand's position and orientation; see the module docs.
#[derive(Clone, Debug)]
pub struct TremorCanceller {
    band: [f64; 2],
    rate: f64,
    channels: [Channel; 6],
    /// The oscillator: its phase (rad) and frequency (rad/s), and the last sample's time.
    phase: f64,
    omega: f64,
    last_t: Option<f64>,
    /// The fit's correlation of the filtered references (shared by the channels).
    r: Matrix2<f64>,
    forget: f64,
    /// The orientation's slowly following reference: its time, first and second stage.
    slow: Option<(f64, UnitQuaternion<f64>, UnitQuaternion<f64>)>,
}

impl TremorCanceller {
    /// A canceller for `band` (Hz) on samples at about `rate` Hz; `None` when the rate cannot
    /// carry the band (under 2.5 samples per cycle of its top).
    pub fn new(band: [f64; 2], rate: f64) -> Option<Self> {
        let [lo, hi] = band;
        if !(rate.is_finite() && rate >= 2.5 * hi && lo < hi) {
            return None;
        }
        let channel = Channel {
            high_pass: Butterworth::high_pass(CORNER_SHARE * lo, rate),
            started: false,
            cross: Vector2::zeros(),
            weights: Vector2::zeros(),
        };
        Some(Self {
            band,
            rate,
            channels: std::array::from_fn(|_| channel.clone()),
            phase: 0.0,
            omega: PI * (lo + hi),
            last_t: None,
            r: Matrix2::zeros(),
            forget: 1.0 - 1.0 / (MEMORY_S * rate),
            slow: None,
        })
    }

    /// Forgets the tremor (after a gap or a re-start of the estimate).
    pub fn reset(&mut self) {
        if let Some(fresh) = Self::new(self.band, self.rate) {
            *self = fresh;
        }
    }

    /// The hand's pose at `t` (s) with the tremor taken out.
    pub fn update(
        &mut self,
        t: f64,
        position: &Vector3<f64>,
        orientation: &UnitQuaternion<f64>,
    ) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let dt = self.last_t.map_or(0.0, |l| (t - l).clamp(0.0, 0.1));
        self.last_t = Some(t);
        self.phase = (self.phase + self.omega * dt) % (2.0 * PI);
        // The fit is to the high-passed signal on the oscillator's own sinusoids; the high-pass's
        // response at the oscillator's frequency then turns each fitted phasor back into the
        // raw signal's. (Fitting on references shifted by that response instead fed every
        // change of frequency back as a slip of phase, and the loop ran away.)
        let response = self.channels[0].high_pass.response(self.omega / self.rate);
        let refs = Vector2::new(self.phase.sin(), self.phase.cos());
        let oscillator = Complex::from_polar(1.0, self.phase);
        self.r = self.r * self.forget + refs * refs.transpose();
        let ridge = Matrix2::identity() * (RIDGE * self.r.trace() + 1e-15);
        let inverse = (self.r + ridge).try_inverse();
        let mut signal = [0.0; 6];
        signal[..3].copy_from_slice(position.as_slice());
        // The orientation as a small rotation (world axes) from a reference that follows it
        // slowly; that rotation's tremor is taken out and the reference put back. The
        // reference follows through two first-order stages: what tremor it keeps is put back
        // with it (one stage kept 13 % of an 8 Hz shake, two keep 2 %).
        let follow = |from: UnitQuaternion<f64>, to: &UnitQuaternion<f64>, share: f64| {
            from.try_slerp(to, share, 1e-9).unwrap_or(*to)
        };
        let (first, slow) = match self.slow {
            Some((t0, q1, q2)) => {
                let share = ((t - t0).max(0.0) / SLOW_TAU_S).min(1.0);
                let q1 = follow(q1, orientation, share);
                (q1, follow(q2, &q1, share))
            }
            None => (*orientation, *orientation),
        };
        self.slow = Some((t, first, slow));
        let offset = (orientation * slow.inverse()).scaled_axis();
        signal[3..].copy_from_slice(offset.as_slice());
        let mut fitted = [0.0; 6];
        let (mut drift, mut weight) = (0.0, 0.0);
        for (i, c) in self.channels.iter_mut().enumerate() {
            let high = c.high_pass(signal[i]);
            c.cross = c.cross * self.forget + refs * high;
            let before = c.phase();
            if let Some(inv) = &inverse {
                c.weights = inv * c.cross;
            }
            // w₁ sin φ + w₂ cos φ = Im((w₁ + i w₂) e^{iφ}); the raw tremor's phasor is the
            // fitted one over the high-pass's response.
            let phasor = Complex::new(c.weights.x, c.weights.y) / response;
            fitted[i] = (phasor * oscillator).im;
            // How far this channel's tremor slipped against the oscillator, weighted by its
            // power (rotation channels scaled to count like centimetres against radians).
            let power = c.weights.norm_squared();
            let slip = (c.phase() - before + PI).rem_euclid(2.0 * PI) - PI;
            let scale = if i < 3 { 1.0 } else { 0.01 };
            drift += power * scale * slip;
            weight += power * scale;
        }
        // The oscillator follows the tremor: a phase that keeps slipping is a frequency off.
        if weight > 0.0 && dt > 0.0 {
            let two_pi = 2.0 * PI;
            self.omega = (self.omega + FREQUENCY_GAIN * drift / weight / dt)
                .clamp(two_pi * self.band[0], two_pi * self.band[1]);
        }
        let out = position - Vector3::new(fitted[0], fitted[1], fitted[2]);
        let steady = offset - Vector3::new(fitted[3], fitted[4], fitted[5]);
        (out, UnitQuaternion::from_scaled_axis(steady) * slow)
    }
}

#[cfg(test)]
mod tests;
