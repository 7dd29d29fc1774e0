//! The latency of a live glove traced per stage: for each new glove sample, when its line
//! arrived on the host (the link thread's clock), was parsed, estimated, mapped to a tool
//! target, solved by IK, set as motor targets, first stepped by the physics and recorded. One
//! `/latency` message per sample; `eval` gives each stage's p50 and p99.
//!
//! Why per stage and not only the total: the total of a live session is dominated by the wait
//! between a line's arrival and the control loop taking it (the loop sleeps until the next
//! tick or line); without the split a slow estimator or IK would hide in that wait.

use std::time::Instant;

use crate::record::LatencyMsg;

/// When the input's stages handled its newest sample (wall clock).
#[derive(Clone, Copy, Debug)]
pub struct StageTimes {
    /// The line's arrival on the host.
    pub arrival: Instant,
    /// Parsed (the line feed polled).
    pub parsed: Instant,
    /// Through the estimator.
    pub estimated: Instant,
    /// Mapped to the tool target (the command built).
    pub target: Instant,
}

struct Pending {
    stages: StageTimes,
    ik: Instant,
    motors: Instant,
}

/// Traces waiting for the physics step that first uses their motor targets.
#[derive(Default)]
pub struct LatencyTracker {
    pending: Vec<Pending>,
}

fn us(from: Instant, to: Instant) -> f64 {
    to.saturating_duration_since(from).as_secs_f64() * 1e6
}

impl LatencyTracker {
    /// A sample's stages, IK solved at `ik` and motor targets set at `motors`.
    pub fn commanded(&mut self, stages: StageTimes, ik: Instant, motors: Instant) {
        self.pending.push(Pending { stages, ik, motors });
    }

    /// The tick at session time `t` recorded at `recorded` (if it recorded) and stepped the
    /// physics first at `physics`: every pending trace is complete.
    pub fn stepped(
        &mut self,
        t: f64,
        recorded: Option<Instant>,
        physics: Instant,
    ) -> Vec<LatencyMsg> {
        self.pending
            .drain(..)
            .map(|p| {
                let s = p.stages;
                LatencyMsg {
                    t,
                    queued_us: us(s.arrival, s.parsed),
                    estimate_us: us(s.parsed, s.estimated),
                    map_us: us(s.estimated, s.target),
                    ik_us: us(s.target, p.ik),
                    motors_us: us(p.ik, p.motors),
                    physics_us: us(p.motors, physics),
                    total_us: us(s.arrival, physics),
                    recorded_us: recorded.map(|r| us(s.arrival, r)),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_stages_add_up_to_the_total() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let mut tracker = LatencyTracker::default();
        let stages = StageTimes {
            arrival: at(0),
            parsed: at(2),
            estimated: at(3),
            target: at(5),
        };
        tracker.commanded(stages, at(6), at(7));
        let msgs = tracker.stepped(1.0, Some(at(8)), at(10));
        assert_eq!(msgs.len(), 1);
        let m = &msgs[0];
        let sum = m.queued_us + m.estimate_us + m.map_us + m.ik_us + m.motors_us + m.physics_us;
        assert!((sum - m.total_us).abs() < 1e-6 && (m.total_us - 10_000.0).abs() < 1e-6);
        assert_eq!(m.recorded_us, Some(8000.0));
        assert!(tracker.stepped(1.01, None, at(20)).is_empty());
    }
}
