//! The latency of a live glove traced per stage: for each new glove sample, when its line
//! arrived on the host (the link thread's clock), was parsed, estimated, mapped to a tool
//! target, solved by IK, set as motor targets, first stepped by the physics, and recorded (the
//! tick whose `/joints` carry the targets it led to). One `/latency` message per sample;
//! `eval` gives each stage's p50 and p99.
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

/// Traces waiting for the physics step that first uses their motor targets, then for the
/// tick that records those targets.
#[derive(Default)]
pub struct LatencyTracker {
    pending: Vec<Pending>,
    stepped: Vec<(Pending, f64, Instant, Option<f64>)>,
    /// How late the current control tick started (µs), once one has.
    tick_late_us: Option<f64>,
}

fn us(from: Instant, to: Instant) -> f64 {
    to.saturating_duration_since(from).as_secs_f64() * 1e6
}

impl LatencyTracker {
    /// A control tick started `late_us` late: the traces stepped in it carry that.
    pub fn tick_started(&mut self, late_us: f64) {
        self.tick_late_us = Some(late_us);
    }

    /// A sample's stages, IK solved at `ik` and motor targets set at `motors`.
    pub fn commanded(&mut self, stages: StageTimes, ik: Instant, motors: Instant) {
        self.pending.push(Pending { stages, ik, motors });
    }

    /// A physics step ended at `physics` (session time `t`): the pending traces' targets were
    /// used. With `recorded` (the first step of a tick that recorded them, at that instant)
    /// they are complete; otherwise they wait for the next tick's record.
    pub fn stepped(
        &mut self,
        t: f64,
        physics: Instant,
        recorded: Option<Instant>,
    ) -> Vec<LatencyMsg> {
        let late = self.tick_late_us;
        let done: Vec<(Pending, f64, Instant, Option<f64>)> = self
            .pending
            .drain(..)
            .map(|p| (p, t, physics, late))
            .collect();
        match recorded {
            Some(at) => done.into_iter().map(|d| message(d, Some(at))).collect(),
            None => {
                self.stepped.extend(done);
                Vec::new()
            }
        }
    }

    /// A tick's messages were written at `at` (or, with `None`, nothing records): the traces
    /// whose targets it carries are complete.
    pub fn recorded(&mut self, at: Option<Instant>) -> Vec<LatencyMsg> {
        self.stepped.drain(..).map(|d| message(d, at)).collect()
    }
}

fn message(
    (p, t, physics, tick_late_us): (Pending, f64, Instant, Option<f64>),
    recorded: Option<Instant>,
) -> LatencyMsg {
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
        tick_late_us,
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
        // Used by a step within a tick: complete once the next tick records.
        assert!(tracker.stepped(1.0, at(10), None).is_empty());
        let msgs = tracker.recorded(Some(at(12)));
        assert_eq!(msgs.len(), 1);
        let m = &msgs[0];
        let sum = m.queued_us + m.estimate_us + m.map_us + m.ik_us + m.motors_us + m.physics_us;
        assert!((sum - m.total_us).abs() < 1e-6 && (m.total_us - 10_000.0).abs() < 1e-6);
        assert_eq!(m.recorded_us, Some(12_000.0));
        // No tick had started: no lateness to carry.
        assert_eq!(m.tick_late_us, None);
        assert!(tracker.recorded(Some(at(20))).is_empty());
        // Commanded at a tick, before its record: complete at its first step, carrying how
        // late the tick it was stepped in started.
        tracker.tick_started(15_000.0);
        tracker.commanded(stages, at(6), at(7));
        let msgs = tracker.stepped(1.0, at(10), Some(at(6)));
        assert_eq!(msgs[0].recorded_us, Some(6000.0));
        assert_eq!(msgs[0].tick_late_us, Some(15_000.0));
    }
}
