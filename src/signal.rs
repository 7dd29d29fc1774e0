//! Fixed-rate digital filters shared by the stages: biquad sections (RBJ's cookbook, direct
//! form II transposed) and Butterworth cascades of them.
//!
//! Both users run them at the glove's nominal sample rate and accept that a jittered sample
//! is filtered as if it were on time: a jitter of a few per cent moves a corner by as much,
//! which neither the estimator's tremor rests nor the teleop's tremor canceller notice.

use std::f64::consts::PI;

use nalgebra::Complex;

/// A biquad section (direct form II transposed).
#[derive(Clone, Copy, Debug)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// A high-pass at `corner` Hz for samples at `rate` Hz with quality factor `q`.
    pub fn high_pass(corner: f64, rate: f64, q: f64) -> Self {
        let (cos, alpha) = Self::prewarp(corner, rate, q);
        Self::normalised(
            [(1.0 + cos) / 2.0, -(1.0 + cos), (1.0 + cos) / 2.0],
            cos,
            alpha,
        )
    }

    /// A low-pass at `corner` Hz for samples at `rate` Hz with quality factor `q`.
    pub fn low_pass(corner: f64, rate: f64, q: f64) -> Self {
        let (cos, alpha) = Self::prewarp(corner, rate, q);
        Self::normalised(
            [(1.0 - cos) / 2.0, 1.0 - cos, (1.0 - cos) / 2.0],
            cos,
            alpha,
        )
    }

    fn prewarp(corner: f64, rate: f64, q: f64) -> (f64, f64) {
        let w0 = 2.0 * PI * corner / rate;
        let (sin, cos) = w0.sin_cos();
        (cos, sin / (2.0 * q))
    }

    fn normalised(b: [f64; 3], cos: f64, alpha: f64) -> Self {
        let a0 = 1.0 + alpha;
        Self {
            b: b.map(|b| b / a0),
            a: [-2.0 * cos / a0, (1.0 - alpha) / a0],
            z: [0.0; 2],
        }
    }

    /// The next output for input `x`.
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// The gain at 0 Hz: 1 for a low-pass, 0 for a high-pass.
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// The response at `omega` rad/sample.
    pub fn response(&self, omega: f64) -> Complex<f64> {
        let z1 = Complex::from_polar(1.0, -omega);
        let z2 = z1 * z1;
        let num = Complex::from(self.b[0]) + z1 * self.b[1] + z2 * self.b[2];
        let den = Complex::from(1.0) + z1 * self.a[0] + z2 * self.a[1];
        num / den
    }

    /// Starts the section as if `x` had always been its input: its output is then its DC
    /// gain times `x` (0 for a high-pass, `x` for a low-pass).
    pub fn settle(&mut self, x: f64) {
        let y = self.dc_gain() * x;
        self.z[1] = self.b[2] * x - self.a[1] * y;
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
    }
}

/// The quality factors of an even-order Butterworth filter's biquad sections.
pub fn butterworth_q<const SECTIONS: usize>() -> [f64; SECTIONS] {
    let order = 2.0 * SECTIONS as f64;
    std::array::from_fn(|k| 1.0 / (2.0 * ((2 * k + 1) as f64 * PI / (2.0 * order)).cos()))
}

/// An even-order Butterworth filter as a cascade of `SECTIONS` biquads (order 2 × SECTIONS).
#[derive(Clone, Copy, Debug)]
pub struct Butterworth<const SECTIONS: usize> {
    sections: [Biquad; SECTIONS],
}

impl<const SECTIONS: usize> Butterworth<SECTIONS> {
    /// A low-pass at `corner` Hz for samples at `rate` Hz.
    pub fn low_pass(corner: f64, rate: f64) -> Self {
        Self {
            sections: butterworth_q::<SECTIONS>().map(|q| Biquad::low_pass(corner, rate, q)),
        }
    }

    /// A high-pass at `corner` Hz for samples at `rate` Hz.
    pub fn high_pass(corner: f64, rate: f64) -> Self {
        Self {
            sections: butterworth_q::<SECTIONS>().map(|q| Biquad::high_pass(corner, rate, q)),
        }
    }

    /// The next output for input `x`.
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// The response at `omega` rad/sample.
    pub fn response(&self, omega: f64) -> Complex<f64> {
        self.sections
            .iter()
            .fold(Complex::from(1.0), |r, s| r * s.response(omega))
    }

    /// Starts the filter as if `x` had always been its input.
    pub fn settle(&mut self, x: f64) {
        let mut v = x;
        for s in &mut self.sections {
            s.settle(v);
            v *= s.dc_gain();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain_db(f: &Butterworth<4>, hz: f64, rate: f64) -> f64 {
        20.0 * f.response(2.0 * PI * hz / rate).norm().log10()
    }

    #[test]
    fn butterworth_q_matches_the_textbook_fourth_order() {
        let [a, b] = butterworth_q::<2>();
        assert!((a - 0.541_196_1).abs() < 1e-6 && (b - 1.306_563).abs() < 1e-6);
    }

    #[test]
    fn an_eighth_order_low_pass_is_3_db_down_at_its_corner_and_falls_48_db_an_octave() {
        let rate = 200.0;
        let f = Butterworth::<4>::low_pass(2.0, rate);
        assert!(gain_db(&f, 0.01, rate).abs() < 0.01);
        assert!((gain_db(&f, 2.0, rate) + 3.01).abs() < 0.05);
        // Well below Nyquist the bilinear transform barely bends the slope.
        let octave = gain_db(&f, 8.0, rate) - gain_db(&f, 16.0, rate);
        assert!((octave - 48.0).abs() < 2.0, "{octave} dB an octave");
    }

    #[test]
    fn a_stepped_filter_follows_its_response_and_a_settled_one_starts_steady() {
        let rate = 100.0;
        let mut f = Butterworth::<2>::high_pass(3.0, rate);
        let w = 2.0 * PI * 6.0 / rate;
        let (mut peak, n) = (0.0f64, 2000);
        for i in 0..n {
            let y = f.step((w * i as f64).sin());
            if i > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - f.response(w).norm()).abs() < 1e-3, "{peak}");
        let mut low = Butterworth::<4>::low_pass(2.0, rate);
        low.settle(3.5);
        for _ in 0..50 {
            assert!((low.step(3.5) - 3.5).abs() < 1e-9);
        }
        let mut high = Butterworth::<2>::high_pass(3.0, rate);
        high.settle(3.5);
        assert!(high.step(3.5).abs() < 1e-9);
    }
}
