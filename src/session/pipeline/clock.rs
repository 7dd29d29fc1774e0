//! The one clock of a session's driver. A session's step sees session time only (physics
//! steps / rate); what drives it decides when each step runs. A batch driver (`demo`,
//! `replay --resim`, campaigns) runs the steps back to back, or at a chosen pace for
//! watching; a live link's driver runs them on the wall clock, one physics step when it is
//! due, and times how late each control tick starts. Nothing but the wait itself depends on
//! which: the same input gives the same steps either way, which is what lets a live session
//! re-run from its recording.

use std::time::{Duration, Instant};

/// When a session's physics steps run.
#[derive(Clone, Copy, Debug)]
pub(super) enum Clock {
    /// Back to back, as fast as the machine goes.
    Free,
    /// At `pace` times real time from `start`; `live` for a live link, whose ticks are timed.
    Wall {
        start: Instant,
        pace: f64,
        live: bool,
    },
}

impl Clock {
    /// The clock for a session started at `start`: a live link's wall clock (real time), else
    /// `pace` when one is given, else none.
    pub(super) fn new(start: Instant, pace: Option<f64>, live: bool) -> Self {
        let pace = if live { Some(1.0) } else { pace };
        match pace.filter(|p| *p > 0.0 && p.is_finite()) {
            Some(pace) => Self::Wall { start, pace, live },
            None => Self::Free,
        }
    }

    /// Whether ticks are timed against the wall clock (a live link).
    pub(super) fn is_live(&self) -> bool {
        matches!(self, Self::Wall { live: true, .. })
    }

    /// Waits until the physics step at session time `t` is due; on a live link's clock,
    /// returns how late it is (µs).
    pub(super) fn wait_until(&self, t: f64) -> Option<f64> {
        let Self::Wall { start, pace, live } = *self else {
            return None;
        };
        let due = Duration::from_secs_f64(t / pace);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        live.then(|| start.elapsed().saturating_sub(due).as_secs_f64() * 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_live_link_runs_in_real_time_and_a_batch_only_at_a_pace_asked_for() {
        let start = Instant::now();
        assert!(matches!(Clock::new(start, None, false), Clock::Free));
        assert!(matches!(Clock::new(start, Some(0.0), false), Clock::Free));
        assert!(matches!(
            Clock::new(start, Some(f64::NAN), false),
            Clock::Free
        ));
        let live = Clock::new(start, Some(1e6), true);
        assert!(live.is_live());
        assert!(matches!(live, Clock::Wall { pace, .. } if pace == 1.0));
        assert!(!Clock::new(start, Some(2.0), false).is_live());
        // A free clock never waits nor times; a live one waits for the step's time.
        assert_eq!(Clock::Free.wait_until(1e9), None);
        let late = live.wait_until(0.02).unwrap();
        assert!(start.elapsed() >= Duration::from_millis(20));
        assert!(late >= 0.0);
        // A paced batch waits but is not timed.
        let paced = Clock::new(Instant::now(), Some(10.0), false);
        assert_eq!(paced.wait_until(0.1), None);
    }
}
