//! What a session's ticks gather for its report: the grasp monitor, the control figures,
//! slip and grip, the safety episodes, and a live link's timing.

use crate::world::{GraspCriteria, GraspMonitor};

use super::super::input::live::{LatencyTracker, LiveTiming};
use super::super::report::{ControlFigures, GripMeter, SlipMeter};
use super::super::safety::InterventionTracker;

/// What the ticks gather for the report.
pub(super) struct Ticks {
    pub(super) monitor: GraspMonitor,
    pub(super) events_recorded: usize,
    pub(super) figures: ControlFigures,
    pub(super) slip: SlipMeter,
    pub(super) grip: GripMeter,
    pub(super) max_penetration: f64,
    pub(super) max_mimic_error: f64,
    pub(super) sane: bool,
    pub(super) joint_names: Vec<String>,
    /// Live: line arrival → motor targets (µs), and how late ticks started (µs).
    pub(super) latency_us: Vec<f64>,
    pub(super) late_us: Vec<f64>,
    /// Live: ticks so far that started more than a control period late.
    pub(super) overruns: usize,
    /// The input is a live link: ticks and latencies are timed against the wall clock.
    pub(super) wall_clock: bool,
    pub(super) safety: InterventionTracker,
    pub(super) trace: LatencyTracker,
}

impl Ticks {
    pub(super) fn new(criteria: GraspCriteria, joint_names: Vec<String>, wall_clock: bool) -> Self {
        Self {
            monitor: GraspMonitor::new(criteria),
            events_recorded: 0,
            figures: ControlFigures::default(),
            slip: SlipMeter::default(),
            grip: GripMeter::default(),
            max_penetration: 0.0,
            max_mimic_error: 0.0,
            sane: true,
            joint_names,
            latency_us: Vec::new(),
            late_us: Vec::new(),
            overruns: 0,
            wall_clock,
            safety: InterventionTracker::default(),
            trace: LatencyTracker::default(),
        }
    }

    /// A live tick that started `late_us` after it was due, with control period `period_us`.
    pub(super) fn started_late(&mut self, late_us: f64, period_us: f64) {
        self.overruns += usize::from(LiveTiming::overran(late_us, period_us));
        self.trace.tick_started(late_us);
        self.late_us.push(late_us);
    }
}
