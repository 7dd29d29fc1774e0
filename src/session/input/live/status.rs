//! What a live session shows and reports about itself: the status line's state (the glove,
//! the estimator, the grip, the grasp and the safety layer's limits acting now) and how
//! promptly it acted on its input.

use serde::Serialize;

use crate::serial::LiveCounters;

use crate::session::stats::percentile;
use crate::teleop::{Intervention, InterventionKind, TeleopMode};

/// How promptly a live session acted on its input.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveTiming {
    /// From a line's arrival on the host to the motor targets it led to (µs): updates made as
    /// input arrives, between physics ticks.
    pub latency_p50_us: f64,
    /// 99th percentile of that latency (µs).
    pub latency_p99_us: f64,
    /// Largest latency (µs).
    pub latency_max_us: f64,
    /// Updates made between ticks.
    pub updates: usize,
    /// How late control ticks started against the wall clock (µs).
    pub tick_late_p50_us: f64,
    /// 99th percentile of the lateness (µs).
    pub tick_late_p99_us: f64,
    /// Largest lateness (µs).
    pub tick_late_max_us: f64,
    /// Control ticks that started more than a whole control period late: the step before ran
    /// past its slot, and the loop ran steps back to back to catch up.
    pub tick_overruns: usize,
    /// Control ticks measured.
    pub ticks: usize,
}

impl LiveTiming {
    /// Whether a tick `late_us` late overran: started more than one control period,
    /// `period_us`, late.
    pub fn overran(late_us: f64, period_us: f64) -> bool {
        late_us > period_us
    }

    /// The figures of the measured latencies and lateness (µs), sorted in place; a tick later
    /// than `period_us` (one control period on the wall clock) is an overrun.
    pub fn from_samples(latency_us: &mut [f64], late_us: &mut [f64], period_us: f64) -> Self {
        Self {
            tick_overruns: late_us
                .iter()
                .filter(|l| Self::overran(**l, period_us))
                .count(),
            ticks: late_us.len(),
            latency_p50_us: percentile(latency_us, 50.0),
            latency_p99_us: percentile(latency_us, 99.0),
            latency_max_us: percentile(latency_us, 100.0),
            updates: latency_us.len(),
            tick_late_p50_us: percentile(late_us, 50.0),
            tick_late_p99_us: percentile(late_us, 99.0),
            tick_late_max_us: percentile(late_us, 100.0),
        }
    }
}

/// The live session's state, for a status line.
#[derive(Clone, Debug, Serialize)]
pub struct LiveStatus {
    /// Session time (s).
    pub t: f64,
    /// The port is open.
    pub connected: bool,
    /// No sample for longer than `stale_after`: the arm holds.
    pub stale: bool,
    /// The estimator has calibrated (the hand was held still).
    pub calibrated: bool,
    /// Samples per second over the last second.
    pub rate: f64,
    /// What came over the link.
    pub counters: LiveCounters,
    /// The hand's estimated position (m).
    pub hand: [f64; 3],
    /// The estimator's position and heading uncertainty (m, °; 1σ), where it has a model.
    pub sigma: Option<(f64, f64)>,
    /// The grip (0 open – 1 closed).
    pub grip: f64,
    /// The clutch gesture is held.
    pub clutched: bool,
    /// The mapping's mode.
    pub mode: TeleopMode,
    /// The newest grasp event, or `no grasp`.
    pub grasp: String,
    /// Control-loop work of the last tick (µs).
    pub loop_us: f64,
    /// Control ticks so far that started more than a whole control period late.
    pub overruns: usize,
    /// During grip calibration: what the user should do.
    pub prompt: Option<String>,
    /// Seconds since the first sample (calibration progress).
    pub since_first_sample: f64,
    /// The safety layer's limits acting now, most severe kind first.
    pub limits: Vec<Intervention>,
}

impl LiveStatus {
    /// One line for a terminal.
    pub fn line(&self) -> String {
        let owned: String;
        let state = if let Some(p) = self.prompt.as_deref() {
            p
        } else if !self.connected {
            "GLOVE LOST: holding"
        } else if self.stale {
            "no data: holding"
        } else if !self.calibrated {
            owned = format!("calibrating {:.1} s: hold still", self.since_first_sample);
            &owned
        } else if self.clutched {
            "clutch"
        } else if let Some(limit) = self.limits.iter().find(|l| {
            !matches!(
                l.kind,
                InterventionKind::StaleGlove | InterventionKind::Clutch
            )
        }) {
            owned = limit.label();
            &owned
        } else {
            match self.mode {
                TeleopMode::Position => "live",
                TeleopMode::Rate => "live: rate mode",
            }
        };
        let overran = match self.overruns {
            0 => String::new(),
            n => format!(", {n} ticks overran"),
        };
        let sigma = self
            .sigma
            .map(|(p, h)| format!(" ±{:.1} cm {:.1}°", p * 100.0, h))
            .unwrap_or_default();
        format!(
            "{:7.1} s  {state:<22} {:5.1} /s  bad {:<4} lost {:<4} hand {:+.2} {:+.2} {:+.2} m{sigma}  grip {:.2}  {}  loop {:.0} µs{overran}",
            self.t,
            self.rate,
            self.counters.bad_lines(),
            self.counters.lost_samples,
            self.hand[0],
            self.hand[1],
            self.hand[2],
            self.grip,
            self.grasp,
            self.loop_us
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_later_than_a_whole_period_is_an_overrun() {
        let mut latency = vec![300.0, 100.0, 200.0];
        let mut late = vec![0.0, 10_000.0, 10_001.0, 25_000.0, 40.0];
        let t = LiveTiming::from_samples(&mut latency, &mut late, 10_000.0);
        assert_eq!((t.tick_overruns, t.ticks, t.updates), (2, 5, 3));
        assert_eq!(t.tick_late_max_us, 25_000.0);
        assert_eq!(t.latency_max_us, 300.0);
    }

    #[test]
    fn the_status_line_says_when_ticks_overran() {
        let mut status = LiveStatus {
            t: 12.0,
            connected: true,
            stale: false,
            calibrated: true,
            rate: 200.0,
            counters: LiveCounters::default(),
            hand: [0.1, 0.0, 0.2],
            sigma: None,
            grip: 0.0,
            clutched: false,
            mode: TeleopMode::Position,
            grasp: "no grasp".into(),
            loop_us: 40.0,
            overruns: 0,
            prompt: None,
            since_first_sample: 12.0,
            limits: Vec::new(),
        };
        assert!(!status.line().contains("overran"), "{}", status.line());
        assert!(!status.line().contains("rate mode"), "{}", status.line());
        status.mode = TeleopMode::Rate;
        assert!(
            status.line().contains("live: rate mode"),
            "{}",
            status.line()
        );
        status.overruns = 3;
        assert!(
            status.line().ends_with("loop 40 µs, 3 ticks overran"),
            "{}",
            status.line()
        );
    }
}
