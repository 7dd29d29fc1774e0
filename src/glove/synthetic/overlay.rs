//! Continuous motions laid over a keyframe segment, so that the evaluation set has motions that
//! minimum-jerk keyframes cannot make: a hand circling without a pause, a wrist shaking while
//! the hand moves. Both start and end at rest relative to the segment, so keyframes still
//! mean "the hand is here".

use std::f64::consts::PI;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What a segment adds to the minimum-jerk path towards its keyframe.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentOverlay {
    /// Whole turns of a horizontal circle the hand also makes on the way (0: none), starting
    /// and ending where the segment does: at a steady speed, reached and left over
    /// `CIRCLE_RAMP_S` (0.6 s) each, so the hand never stops in between.
    #[serde(default)]
    pub circle_turns: u32,
    /// The circle's radius (m).
    #[serde(default)]
    pub circle_radius_m: f64,
    /// Wrist shaking (roll) on the way (Hz; 0: none)…
    #[serde(default)]
    pub shake_hz: f64,
    /// …of this amplitude (°), eased in and out over the segment (sin²).
    #[serde(default)]
    pub shake_deg: f64,
}

/// How long a circle takes to get up to speed and to stop (s), at most a quarter of its
/// segment. A hand starts circling within about half a second; a minimum-jerk ramp over the
/// whole segment (2 s to speed on an 8 s circle) accelerates so gently that a noise-free
/// glove reads as still for its first 2 s.
pub const CIRCLE_RAMP_S: f64 = 0.6;

/// Angle, rate and angular acceleration of a circle of `total` radians over `span` seconds at
/// time `t`: a steady rate with smooth (minimum-jerk) ramps at both ends.
fn circle_angle(
    total: f64,
    span: f64,
    t: f64,
    min_jerk: fn(f64) -> (f64, f64, f64),
) -> (f64, f64, f64) {
    let ramp = CIRCLE_RAMP_S.min(span / 4.0);
    let rate = total / (span - ramp);
    // ∫₀ˣ s(u) du of the minimum-jerk s(u) = 10u³ − 15u⁴ + 6u⁵.
    let area = |x: f64| x.powi(4) * (2.5 - 3.0 * x + x * x);
    if t < ramp {
        let (s, ds, _) = min_jerk(t / ramp);
        (rate * ramp * area(t / ramp), rate * s, rate * ds / ramp)
    } else if t > span - ramp {
        let x = (span - t) / ramp;
        let (s, ds, _) = min_jerk(x);
        (total - rate * ramp * area(x), rate * s, -rate * ds / ramp)
    } else {
        (rate * (ramp / 2.0 + t - ramp), rate, 0.0)
    }
}

/// The overlay's contribution at fraction `u` of a segment lasting `span` seconds: position,
/// velocity and acceleration (m, m/s, m/s²), and roll and roll rate (rad, rad/s).
pub(super) struct OverlayState {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub roll: f64,
    pub roll_rate: f64,
}

impl SegmentOverlay {
    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        [self.circle_radius_m, self.shake_hz, self.shake_deg]
            .iter()
            .all(|v| v.is_finite())
    }

    pub(super) fn at(
        &self,
        u: f64,
        span: f64,
        min_jerk: fn(f64) -> (f64, f64, f64),
    ) -> OverlayState {
        let mut out = OverlayState {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            roll: 0.0,
            roll_rate: 0.0,
        };
        if !(span > 0.0 && (0.0..=1.0).contains(&u)) {
            return out;
        }
        if self.circle_turns > 0 && self.circle_radius_m != 0.0 {
            let total = 2.0 * PI * f64::from(self.circle_turns);
            let (phi, dphi, ddphi) = circle_angle(total, span, u * span, min_jerk);
            let r = self.circle_radius_m;
            let (sin, cos) = phi.sin_cos();
            out.position = Vector3::new(r * (cos - 1.0), r * sin, 0.0);
            out.velocity = Vector3::new(-r * sin, r * cos, 0.0) * dphi;
            out.acceleration = Vector3::new(-r * sin, r * cos, 0.0) * ddphi
                + Vector3::new(-r * cos, -r * sin, 0.0) * (dphi * dphi);
        }
        if self.shake_hz > 0.0 && self.shake_deg != 0.0 {
            let a = self.shake_deg.to_radians();
            let w = 2.0 * PI * self.shake_hz;
            let tau = u * span;
            let envelope = (PI * u).sin().powi(2);
            let d_envelope = PI * (2.0 * PI * u).sin() / span;
            out.roll = a * (w * tau).sin() * envelope;
            out.roll_rate = a * (w * (w * tau).cos() * envelope + (w * tau).sin() * d_envelope);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_jerk(u: f64) -> (f64, f64, f64) {
        super::super::motion::min_jerk(u)
    }

    #[test]
    fn derivatives_match_finite_differences_and_the_ends_are_at_rest() {
        let o = SegmentOverlay {
            circle_turns: 2,
            circle_radius_m: 0.05,
            shake_hz: 1.5,
            shake_deg: 10.0,
        };
        let span = 6.0;
        let h = 1e-5;
        for i in 1..60 {
            let u = i as f64 / 60.0;
            let (a, b, c) = (
                o.at(u - h / span, span, min_jerk),
                o.at(u, span, min_jerk),
                o.at(u + h / span, span, min_jerk),
            );
            let v = (c.position - a.position) / (2.0 * h);
            let acc = (c.velocity - a.velocity) / (2.0 * h);
            assert!((v - b.velocity).norm() < 1e-6, "u {u}");
            assert!((acc - b.acceleration).norm() < 1e-5, "u {u}");
            assert!(
                ((c.roll - a.roll) / (2.0 * h) - b.roll_rate).abs() < 1e-6,
                "u {u}"
            );
        }
        for u in [0.0, 1.0] {
            let s = o.at(u, span, min_jerk);
            assert!(s.position.norm() < 1e-12 && s.velocity.norm() < 1e-12);
            assert!(s.roll.abs() < 1e-12 && s.roll_rate.abs() < 1e-9);
        }
    }
}
