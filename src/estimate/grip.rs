//! Grip: flex counts → a grip value in [0, 1] and a close/open decision.
//!
//! Each channel is normalised between the user's open-hand and fist readings, the channels are
//! averaged and smoothed (first-order low-pass), and the gripper decision has hysteresis: it
//! closes above `close_at` and opens only below `open_at`, so sensor noise around one threshold
//! cannot chatter the gripper.

use serde::{Deserialize, Serialize};

/// A user's flex readings with the hand open and in a fist: grip 0 and 1 of each channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripCalibration {
    /// Readings with the hand open, per channel (counts).
    pub open: Vec<f64>,
    /// Readings with the hand in a fist, per channel.
    pub closed: Vec<f64>,
}

/// Why readings cannot calibrate the grip.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum GripCalibrationError {
    /// No readings of the open hand or of the fist.
    #[error("no {what} readings")]
    NoReadings {
        /// `open-hand` or `fist`.
        what: &'static str,
    },
    /// Readings with other channel counts or non-finite values.
    #[error("{what} readings must all have {channels} finite channels")]
    Channels {
        /// `open-hand` or `fist`.
        what: &'static str,
        /// Channels of the first reading.
        channels: usize,
    },
    /// Open hand and fist have different channel counts.
    #[error("open-hand and fist readings have different channel counts")]
    ChannelCounts,
    /// A channel reads the same both ways.
    #[error("a channel reads the same open and closed: it cannot measure grip")]
    Flat,
}

impl GripCalibration {
    /// From recorded readings of the open hand and the fist (the per-user calibration):
    /// the mean of each channel.
    pub fn from_readings(
        open: &[Vec<f64>],
        closed: &[Vec<f64>],
    ) -> Result<Self, GripCalibrationError> {
        let mean = |rows: &[Vec<f64>], what: &'static str| {
            let n = rows
                .first()
                .map(Vec::len)
                .ok_or(GripCalibrationError::NoReadings { what })?;
            if rows
                .iter()
                .any(|r| r.len() != n || r.iter().any(|v| !v.is_finite()))
            {
                return Err(GripCalibrationError::Channels { what, channels: n });
            }
            Ok((0..n)
                .map(|i| rows.iter().map(|r| r[i]).sum::<f64>() / rows.len() as f64)
                .collect())
        };
        let c = Self {
            open: mean(open, "open-hand")?,
            closed: mean(closed, "fist")?,
        };
        if c.open.len() != c.closed.len() {
            return Err(GripCalibrationError::ChannelCounts);
        }
        if c.open
            .iter()
            .zip(&c.closed)
            .any(|(o, f)| (f - o).abs() < 1.0)
        {
            return Err(GripCalibrationError::Flat);
        }
        Ok(c)
    }

    /// Per-channel grip in [0, 1].
    pub fn normalise(&self, flex: &[f64]) -> Vec<f64> {
        flex.iter()
            .zip(self.open.iter().zip(&self.closed))
            .map(|(&v, (&o, &c))| {
                if (c - o).abs() > 0.0 {
                    ((v - o) / (c - o)).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// The grip at one sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GripEstimate {
    /// Smoothed mean grip, 0 = open hand, 1 = fist.
    pub value: f64,
    /// Per-channel grip (unsmoothed).
    pub channels: Vec<f64>,
    /// The gripper decision.
    pub closed: bool,
}

/// Flex counts → smoothed grip and a gripper decision with hysteresis, one sample at a time.
#[derive(Clone, Debug)]
pub struct GripEstimator {
    calibration: GripCalibration,
    /// Smoothing time constant (s).
    pub tau: f64,
    /// Grip above which the gripper closes (0 … 1).
    pub close_at: f64,
    /// Grip below which a closed gripper opens again: below `close_at`, the gap is the hysteresis.
    pub open_at: f64,
    value: Option<f64>,
    closed: bool,
    last_t: Option<f64>,
}

impl GripEstimator {
    /// An estimator for `calibration`: 50 ms smoothing, closes above 0.6, opens below 0.4.
    pub fn new(calibration: GripCalibration) -> Self {
        Self {
            calibration,
            tau: 0.05,
            close_at: 0.6,
            open_at: 0.4,
            value: None,
            closed: false,
            last_t: None,
        }
    }

    /// The grip for the flex counts `flex` at time `t` (s). The first sample is taken as it is;
    /// a time that goes back counts as no time passing.
    pub fn update(&mut self, t: f64, flex: &[f64]) -> GripEstimate {
        let channels = self.calibration.normalise(flex);
        let raw = if channels.is_empty() {
            0.0
        } else {
            channels.iter().sum::<f64>() / channels.len() as f64
        };
        let dt = self.last_t.map(|l| (t - l).max(0.0)).unwrap_or(0.0);
        self.last_t = Some(t);
        let alpha = if self.tau > 0.0 {
            dt / (self.tau + dt)
        } else {
            1.0
        };
        let value = match self.value {
            Some(v) => v + (raw - v) * alpha,
            None => raw,
        };
        self.value = Some(value);
        if !self.closed && value > self.close_at {
            self.closed = true;
        } else if self.closed && value < self.open_at {
            self.closed = false;
        }
        GripEstimate {
            value,
            channels,
            closed: self.closed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal() -> GripCalibration {
        GripCalibration::from_readings(
            &[vec![330.0, 280.0], vec![332.0, 280.0]],
            &[vec![700.0, 600.0]],
        )
        .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn calibration_normalises_each_channel() {
        let c = cal();
        assert_eq!(c.open, vec![331.0, 280.0]);
        assert_eq!(c.normalise(&[331.0, 600.0]), vec![0.0, 1.0]);
        assert_eq!(c.normalise(&[1000.0, 0.0]), vec![1.0, 0.0]);
        assert!(GripCalibration::from_readings(&[vec![1.0]], &[vec![1.2]]).is_err());
        assert!(GripCalibration::from_readings(&[], &[vec![1.0]]).is_err());
    }

    #[test]
    fn hysteresis_stops_noise_from_chattering_the_gripper() {
        let mut g = GripEstimator::new(cal());
        g.tau = 0.0;
        let mut flips = 0;
        let mut last = false;
        // Noise of ±0.08 grip around 0.5, between the thresholds: never closes.
        for i in 0..1000 {
            let grip = 0.5 + if i % 2 == 0 { 0.08 } else { -0.08 };
            let counts = [331.0 + grip * 369.0, 280.0 + grip * 320.0];
            let e = g.update(i as f64 * 0.01, &counts);
            flips += usize::from(e.closed != last);
            last = e.closed;
        }
        assert_eq!(flips, 0);
        // A fist closes it; relaxing to 0.45 keeps it closed; opening to 0.3 opens it.
        for (grip, expect) in [(0.9, true), (0.45, true), (0.3, false), (0.55, false)] {
            let e = g.update(20.0, &[331.0 + grip * 369.0, 280.0 + grip * 320.0]);
            assert_eq!(e.closed, expect, "grip {grip}");
        }
    }

    #[test]
    fn smoothing_lags_a_step() {
        let mut g = GripEstimator::new(cal());
        g.update(0.0, &[331.0, 280.0]);
        let e = g.update(0.01, &[700.0, 600.0]);
        assert!(
            e.value > 0.0 && e.value < 0.3,
            "one 10 ms step into a 50 ms filter: {}",
            e.value
        );
    }
}
