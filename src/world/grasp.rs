//! Grasp detection: turns per-step observations of the ball and fingers into grasp events.
//!
//! A grasp counts when the ball is lifted at least [`GraspCriteria::lift`] above its resting
//! height and stays there for [`GraspCriteria::hold`] with every finger touching it. Losing
//! contact with a lifted ball while the gripper is still closed is a drop; lowering it while
//! holding is not; opening the gripper is a release.

use serde::{Deserialize, Serialize};

/// What counts as a successful grasp: a lift at least this high, held at least this long.
#[derive(Clone, Copy, Debug)]
pub struct GraspCriteria {
    /// Minimum lift above the resting height (m).
    pub lift: f64,
    /// Minimum time held lifted with all fingers in contact (s).
    pub hold: f64,
}

impl Default for GraspCriteria {
    fn default() -> Self {
        Self {
            lift: 0.05,
            hold: 1.0,
        }
    }
}

/// What happened, as recorded on `/grasp` (lowercase names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum GraspEventKind {
    /// The gripper was commanded closed.
    Closed,
    /// Every finger touches the ball.
    Contact,
    /// The ball, in contact with every finger, rose past the lift threshold.
    Lifted,
    /// …and stayed there for the hold time: a successful grasp.
    Held,
    /// A lifted ball was lost while the gripper was still closed.
    Dropped,
    /// The gripper was commanded open.
    Released,
}

/// One grasp event: the `glovetwin.GraspEvent` message on `/grasp`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GraspEvent {
    /// Session time (s).
    pub t: f64,
    /// What happened.
    pub kind: GraspEventKind,
    /// Ball height above its resting height at that moment (m).
    pub lift: f64,
    /// Ball centre in the world at that moment (m).
    pub ball: [f64; 3],
}

/// One observation, at one physics step.
#[derive(Clone, Copy, Debug)]
pub struct GraspObservation {
    /// Session time of the step (s).
    pub t: f64,
    /// The gripper is commanded closed (the command, not the fingers' actual position).
    pub gripper_closed: bool,
    /// Every finger touches the ball.
    pub all_fingers_in_contact: bool,
    /// Ball centre height above its resting height (m).
    pub lift: f64,
    /// Ball centre in the world (m).
    pub ball: [f64; 3],
}

/// A session's grasp outcome, as the monitor accumulated it (and the session report shows it).
#[derive(Clone, Debug, Default, Serialize)]
pub struct GraspSummary {
    /// A `held` event happened: the criteria were met at least once.
    pub success: bool,
    /// Time of the first successful grasp (`held` event), s.
    pub time_to_grasp: Option<f64>,
    /// Highest lift reached while grasped (m).
    pub max_lift: f64,
    /// Longest continuous time lifted with all fingers in contact (s).
    pub max_hold: f64,
    /// Number of `dropped` events.
    pub drops: usize,
    /// Every event, in time order.
    pub events: Vec<GraspEvent>,
}

/// Turns one [`GraspObservation`] per physics step into [`GraspEvent`]s and a running
/// [`GraspSummary`], by the rules in the module docs.
#[derive(Clone, Debug, Default)]
pub struct GraspMonitor {
    criteria: GraspCriteria,
    closed: bool,
    in_contact: bool,
    lifted_since: Option<f64>,
    held: bool,
    summary: GraspSummary,
}

impl GraspMonitor {
    /// A monitor judging by `criteria`, starting with the gripper open and no events.
    pub fn new(criteria: GraspCriteria) -> Self {
        Self {
            criteria,
            ..Self::default()
        }
    }

    fn emit(&mut self, o: &GraspObservation, kind: GraspEventKind) {
        self.summary.events.push(GraspEvent {
            t: o.t,
            kind,
            lift: o.lift,
            ball: o.ball,
        });
    }

    /// Takes the next step's observation (times must not go back) and emits the events it
    /// causes.
    pub fn observe(&mut self, o: &GraspObservation) {
        if o.gripper_closed != self.closed {
            self.closed = o.gripper_closed;
            let kind = if o.gripper_closed {
                GraspEventKind::Closed
            } else {
                GraspEventKind::Released
            };
            self.emit(o, kind);
            if !o.gripper_closed {
                // An opened gripper ends any grasp without it counting as a drop.
                self.lifted_since = None;
                self.held = false;
            }
        }
        let contact = self.closed && o.all_fingers_in_contact;
        if contact && !self.in_contact {
            self.emit(o, GraspEventKind::Contact);
        }
        self.in_contact = contact;

        let grasped_high = contact && o.lift >= self.criteria.lift;
        match (self.lifted_since, grasped_high) {
            (None, true) => {
                self.lifted_since = Some(o.t);
                self.emit(o, GraspEventKind::Lifted);
            }
            (Some(since), true) => {
                let held_for = o.t - since;
                self.summary.max_hold = self.summary.max_hold.max(held_for);
                if !self.held && held_for >= self.criteria.hold {
                    self.held = true;
                    self.summary.success = true;
                    self.summary.time_to_grasp.get_or_insert(o.t);
                    self.emit(o, GraspEventKind::Held);
                }
            }
            (Some(_), false) if !contact => {
                // Still closed (opening was handled above), yet the fingers lost the ball.
                self.lifted_since = None;
                self.held = false;
                self.summary.drops += 1;
                self.emit(o, GraspEventKind::Dropped);
            }
            (Some(_), false) => {
                // Lowered below the threshold while still held: the lift is over, no drop.
                self.lifted_since = None;
                self.held = false;
            }
            (None, false) => {}
        }
        if contact {
            self.summary.max_lift = self.summary.max_lift.max(o.lift);
        }
    }

    /// The ball is lifted past the threshold with every finger on it right now.
    pub fn is_lifted(&self) -> bool {
        self.lifted_since.is_some()
    }

    /// The outcome so far, with every event emitted.
    pub fn summary(&self) -> &GraspSummary {
        &self.summary
    }

    /// The final outcome, at the end of the session.
    pub fn into_summary(self) -> GraspSummary {
        self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(samples: &[(f64, bool, bool, f64)]) -> GraspSummary {
        let mut m = GraspMonitor::new(GraspCriteria::default());
        for &(t, closed, contact, lift) in samples {
            m.observe(&GraspObservation {
                t,
                gripper_closed: closed,
                all_fingers_in_contact: contact,
                lift,
                ball: [0.0; 3],
            });
        }
        m.into_summary()
    }

    fn kinds(s: &GraspSummary) -> Vec<GraspEventKind> {
        s.events.iter().map(|e| e.kind).collect()
    }

    #[test]
    fn lift_and_hold_is_a_grasp() {
        let mut samples = vec![
            (0.0, false, false, 0.0),
            (1.0, true, false, 0.0),
            (1.2, true, true, 0.0),
        ];
        for i in 0..=150 {
            samples.push((2.0 + i as f64 * 0.01, true, true, 0.08));
        }
        samples.push((3.6, false, false, 0.08));
        let s = run(&samples);
        use GraspEventKind::*;
        assert_eq!(kinds(&s), vec![Closed, Contact, Lifted, Held, Released]);
        assert!(s.success);
        assert_eq!(s.drops, 0);
        assert!((s.time_to_grasp.unwrap_or(0.0) - 3.0).abs() < 1e-9);
        assert!((s.max_lift - 0.08).abs() < 1e-12);
    }

    #[test]
    fn too_short_a_hold_or_too_low_a_lift_is_no_grasp() {
        let short: Vec<_> = (0..90)
            .map(|i| (i as f64 * 0.01, true, true, 0.1))
            .collect();
        assert!(!run(&short).success);
        let low: Vec<_> = (0..300)
            .map(|i| (i as f64 * 0.01, true, true, 0.049))
            .collect();
        let s = run(&low);
        assert!(!s.success);
        assert!(!kinds(&s).contains(&GraspEventKind::Lifted));
    }

    #[test]
    fn losing_the_ball_while_closed_is_a_drop() {
        let mut samples: Vec<_> = (0..=120)
            .map(|i| (i as f64 * 0.01, true, true, 0.1))
            .collect();
        samples.push((1.3, true, false, 0.02));
        let s = run(&samples);
        assert!(s.success, "held for 1.2 s before the drop");
        assert_eq!(s.drops, 1);
        assert_eq!(
            s.events.last().map(|e| e.kind),
            Some(GraspEventKind::Dropped)
        );
    }

    #[test]
    fn lowering_a_held_ball_is_not_a_drop() {
        let mut samples: Vec<_> = (0..=120)
            .map(|i| (i as f64 * 0.01, true, true, 0.1))
            .collect();
        samples.push((1.3, true, true, 0.01));
        samples.push((1.4, false, false, 0.0));
        let s = run(&samples);
        assert!(s.success);
        assert_eq!(s.drops, 0);
        assert_eq!(
            s.events.last().map(|e| e.kind),
            Some(GraspEventKind::Released)
        );
    }

    #[test]
    fn contact_without_closing_does_not_count() {
        let s = run(&(0..300)
            .map(|i| (i as f64 * 0.01, false, true, 0.1))
            .collect::<Vec<_>>());
        assert!(!s.success);
        assert!(s.events.is_empty());
    }
}
