//! What the user feels on the glove: the session's grasp events and the safety layer's
//! interventions as vibration patterns ([`Haptic`]), sent to a live glove that listens.
//!
//! Only the start of an episode buzzes (and, for a lost glove, its end): a pattern repeated at
//! the control rate would be a constant hum that hides the next one.

use crate::record::{SafetyEdge, SafetyMsg};
use crate::serial::Haptic;
use crate::teleop::InterventionKind;
use crate::world::{GraspEvent, GraspEventKind};

/// The patterns the interventions starting or ending in `edges` call for.
pub fn haptics_from_safety(edges: &[SafetyMsg]) -> Vec<Haptic> {
    edges
        .iter()
        .filter_map(|m| match (m.kind, m.edge) {
            (InterventionKind::StaleGlove, SafetyEdge::Start) => Some(Haptic::Lost),
            (InterventionKind::StaleGlove, SafetyEdge::End) => Some(Haptic::Regained),
            // The user's own gestures and waits: they know.
            (InterventionKind::Clutch | InterventionKind::Calibration, _) => None,
            (_, SafetyEdge::Start) => Some(Haptic::Limited),
            (_, SafetyEdge::End) => None,
        })
        .collect()
}

/// The patterns the grasp events in `events` call for: contact, held.
pub fn haptics_from_grasp(events: &[GraspEvent]) -> Vec<Haptic> {
    events
        .iter()
        .filter_map(|e| match e.kind {
            GraspEventKind::Contact => Some(Haptic::Contact),
            GraspEventKind::Held => Some(Haptic::Held),
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(kind: InterventionKind, edge: SafetyEdge) -> SafetyMsg {
        SafetyMsg {
            t: 0.0,
            kind,
            edge,
            cause: String::new(),
            scale: 0.0,
            duration: 0.0,
        }
    }

    #[test]
    fn starts_buzz_a_lost_glove_buzzes_both_ways_and_gestures_do_not() {
        let edges = [
            edge(InterventionKind::StaleGlove, SafetyEdge::Start),
            edge(InterventionKind::Collision, SafetyEdge::Start),
            edge(InterventionKind::Collision, SafetyEdge::End),
            edge(InterventionKind::Clutch, SafetyEdge::Start),
            edge(InterventionKind::StaleGlove, SafetyEdge::End),
        ];
        assert_eq!(
            haptics_from_safety(&edges),
            vec![Haptic::Lost, Haptic::Limited, Haptic::Regained]
        );
    }
}
