//! The session's view of the safety layer: each tick's interventions, from the input (clutch,
//! workspace, stale glove, tool speed) and the controller (collision margin, singularity, joint
//! limit, joint speed), turned into episodes — one start and one end per intervention, not one
//! message per tick — for `/safety`, `/log`, the status line and the report.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::record::{MarkerState, SafetyEdge, SafetyMsg};
use crate::teleop::{Intervention, InterventionKind};

/// An intervention that has not acted for this long (s) has ended. At 100 Hz a damper at the
/// edge of its range acts on some ticks and not others; without the wait each flicker would be
/// an episode of its own (a press into the table counted 40 collision episodes in 2 s, one
/// with it).
pub const END_AFTER: f64 = 0.1;

/// Adds `i` to `worst`, which holds the worst (least `scale`) intervention of each kind.
pub fn keep_worst(worst: &mut Vec<Intervention>, i: &Intervention) {
    match worst.iter_mut().find(|w| w.kind == i.kind) {
        Some(w) if i.scale < w.scale => *w = i.clone(),
        Some(_) => {}
        None => worst.push(i.clone()),
    }
}

/// Interventions of one kind over a session.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct KindTotals {
    /// How many times it started.
    pub episodes: usize,
    /// How long it acted in all (s).
    pub seconds: f64,
    /// The least share of the motion it let through (1 untouched, 0 held).
    pub least_scale: f64,
}

struct Episode {
    start: f64,
    last: f64,
    least: f64,
    worst_cause: String,
}

/// Turns each tick's interventions into starts and ends (see the module's doc).
#[derive(Default)]
pub struct InterventionTracker {
    open: BTreeMap<InterventionKind, Episode>,
    totals: BTreeMap<InterventionKind, KindTotals>,
    active: Vec<Intervention>,
}

impl InterventionTracker {
    /// Takes the tick at `t` with its interventions; the starts and ends they make, for
    /// `/safety`.
    pub fn observe(&mut self, t: f64, now: &[Intervention]) -> Vec<SafetyMsg> {
        let mut out = Vec::new();
        self.active.clear();
        for i in now {
            keep_worst(&mut self.active, i);
        }
        self.active.sort_by_key(|a| a.kind);
        for a in &self.active {
            match self.open.get_mut(&a.kind) {
                Some(e) => {
                    e.last = t;
                    if a.scale < e.least {
                        e.least = a.scale;
                        e.worst_cause.clone_from(&a.cause);
                    }
                }
                None => {
                    out.push(SafetyMsg {
                        t,
                        kind: a.kind,
                        edge: SafetyEdge::Start,
                        cause: a.cause.clone(),
                        scale: a.scale,
                        duration: 0.0,
                    });
                    self.open.insert(
                        a.kind,
                        Episode {
                            start: t,
                            last: t,
                            least: a.scale,
                            worst_cause: a.cause.clone(),
                        },
                    );
                }
            }
        }
        let ended: Vec<InterventionKind> = self
            .open
            .iter()
            .filter(|(_, e)| t - e.last >= END_AFTER)
            .map(|(k, _)| *k)
            .collect();
        for k in ended {
            out.extend(self.close(k));
        }
        out
    }

    /// Ends every open intervention at session time `t` (the session's end).
    pub fn finish(&mut self, t: f64) -> Vec<SafetyMsg> {
        let kinds: Vec<InterventionKind> = self.open.keys().copied().collect();
        let _ = t;
        kinds.into_iter().filter_map(|k| self.close(k)).collect()
    }

    fn close(&mut self, kind: InterventionKind) -> Option<SafetyMsg> {
        let e = self.open.remove(&kind)?;
        let duration = e.last - e.start;
        let totals = self.totals.entry(kind).or_insert(KindTotals {
            least_scale: 1.0,
            ..KindTotals::default()
        });
        totals.episodes += 1;
        totals.seconds += duration;
        totals.least_scale = totals.least_scale.min(e.least);
        Some(SafetyMsg {
            t: e.last,
            kind,
            edge: SafetyEdge::End,
            cause: e.worst_cause,
            scale: e.least,
            duration,
        })
    }

    /// This tick's interventions, the worst of each kind, most severe kind first.
    pub fn active(&self) -> &[Intervention] {
        &self.active
    }

    /// How the tool target is drawn this tick.
    pub fn marker(&self) -> MarkerState {
        match self.active.iter().map(|a| a.scale).reduce(f64::min) {
            None => MarkerState::Free,
            Some(s) if s <= 0.0 => MarkerState::Held,
            Some(_) => MarkerState::Slowed,
        }
    }

    /// The totals per kind of the interventions that have ended (call [`Self::finish`] first).
    pub fn totals(&self) -> BTreeMap<String, KindTotals> {
        self.totals
            .iter()
            .map(|(k, v)| (k.name().to_string(), v.clone()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slowed(scale: f64) -> Vec<Intervention> {
        vec![Intervention::new(
            InterventionKind::Collision,
            scale,
            format!("at {scale}"),
        )]
    }

    #[test]
    fn a_flickering_limit_is_one_episode_with_its_worst_share() {
        let mut t = InterventionTracker::default();
        let mut msgs = Vec::new();
        for i in 0..100 {
            let now = if i % 3 == 0 {
                slowed(0.5 - i as f64 * 0.001)
            } else {
                Vec::new()
            };
            msgs.extend(t.observe(i as f64 * 0.01, &now));
        }
        for i in 100..150 {
            msgs.extend(t.observe(i as f64 * 0.01, &[]));
        }
        assert_eq!(msgs.len(), 2, "{msgs:?}");
        assert_eq!(msgs[0].edge, SafetyEdge::Start);
        assert_eq!(msgs[1].edge, SafetyEdge::End);
        assert!((msgs[1].duration - 0.99).abs() < 1e-9);
        assert!((msgs[1].scale - 0.401).abs() < 1e-9);
        assert_eq!(msgs[1].cause, "at 0.401");
        let totals = t.totals();
        assert_eq!(totals["collision"].episodes, 1);
    }

    #[test]
    fn kinds_are_tracked_apart_and_closed_at_the_end() {
        let mut t = InterventionTracker::default();
        let both = [
            Intervention::hold(InterventionKind::Workspace, "clamped"),
            Intervention::new(InterventionKind::SpeedLimit, 0.7, "fast"),
        ];
        assert_eq!(t.observe(0.0, &both).len(), 2);
        assert_eq!(t.marker(), MarkerState::Held);
        assert_eq!(t.active()[0].kind, InterventionKind::SpeedLimit);
        t.observe(0.01, &both[1..]);
        assert_eq!(t.marker(), MarkerState::Slowed);
        let ends = t.finish(0.5);
        assert_eq!(ends.len(), 2);
        assert!(ends.iter().all(|m| m.edge == SafetyEdge::End));
        assert_eq!(t.totals().len(), 2);
        t.observe(0.6, &[]);
        assert_eq!(t.marker(), MarkerState::Free);
    }
}
