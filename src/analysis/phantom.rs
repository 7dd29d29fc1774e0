//! Phantom motion: tool-target motion the true hand did not make, where a synthetic glove
//! recorded its truth. It is what an estimator's bookkeeping plays out on the arm: drift, a
//! correction at a rest taken back at speed, a tremor passed through.
//!
//! The figures, all from `/tool/target` (what the arm is told, before its own lag) against
//! `/glove/truth` mapped by the session's translation scale — or, for a session that starts
//! in rate mode, against where the true hand's turns ask the tool to go (rate mode's law over
//! the true hand's turn from its first pose, integrated: [`RateTrack`]), so that a tremor's
//! shake inside the dead band is not counted as motion the hand made:
//!
//! - **phantom path**: the target's path length less what the hand explains, tick by tick
//!   (`Σ |Δtarget − scale·Δhand|`);
//! - **still drift**: the farthest the target moves from where it was while the true hand
//!   stays still (slower than [`STILL_SPEED`] for at least [`MIN_REST_S`]), over every such rest;
//! - **motion match**: from the end of one rest to the end of the next — a reach as the user
//!   sees it, the correction at its end included — how far the target's displacement is from
//!   the hand's (mapped), against an allowance of [`MOTION_SHARE`] of the hand's plus
//!   [`MOTION_SLACK`];
//! - **largest correction**: the farthest the target moves in any [`CORRECTION_WINDOW_S`]
//!   beyond what the hand explains (`|Δtarget − scale·Δhand|` over the window), rest or
//!   motion: a rest's correction played out, a held one paid back, or drift. Slow drift
//!   shows at its rate times the window; a correction played out at speed shows whole.

use nalgebra::Vector3;
use serde::Serialize;

use crate::record::{self, HandTruthMsg, Recording};
use crate::session::InputDescription;
use crate::teleop::{RateTrack, TeleopMode};

use super::replay::{self, ReplayError};

/// The true hand is still below this speed (m/s).
pub const STILL_SPEED: f64 = 0.005;
/// A rest lasts at least this long (s): a hand turning back passes zero speed too.
pub const MIN_REST_S: f64 = 0.3;

/// The share of a motion's mapped displacement its target may miss by, besides
/// [`MOTION_SLACK`].
pub const MOTION_SHARE: f64 = 0.15;
/// What a motion's target may miss by whatever its length (m).
pub const MOTION_SLACK: f64 = 0.01;
/// The window a correction is measured over (s): about the time a person takes to see the
/// arm move and react.
pub const CORRECTION_WINDOW_S: f64 = 0.5;

/// Phantom motion of one synthetic session.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Phantom {
    /// Σ |Δtarget − scale·Δhand| over the control ticks (m).
    pub path: f64,
    /// The target's path length (m), for scale.
    pub target_path: f64,
    /// Farthest the target moved within one rest of the true hand (m).
    pub still_drift_max: f64,
    /// Rests of the true hand that were measured.
    pub rests: usize,
    /// Motions between two rests that were measured.
    pub motions: usize,
    /// Largest miss of a motion's target displacement against the hand's, mapped (m).
    pub motion_error_max: f64,
    /// Motions whose miss is within [`MOTION_SHARE`] of the hand's displacement plus
    /// [`MOTION_SLACK`].
    pub motions_within: usize,
    /// The largest target motion the hand does not explain within [`CORRECTION_WINDOW_S`] (m).
    pub correction_max: f64,
    /// When that window ended (s).
    pub correction_at: f64,
}

/// A synthetic glove's recorded truth and the mapping's translation scale; `None` for a
/// session without a truth (a direct one, or a real glove's). In rate mode the truth's
/// positions are where its turns ask the tool to go, at a scale of 1.
pub(super) fn truth_and_scale(
    rec: &Recording,
) -> Result<Option<(Vec<HandTruthMsg>, f64)>, ReplayError> {
    let mut truth: Vec<HandTruthMsg> = rec.json(record::topics_names::GLOVE_TRUTH)?;
    if truth.is_empty() {
        return Ok(None);
    }
    let InputDescription::Glove(g) = replay::recorded_description(rec)?.input else {
        return Ok(None);
    };
    if g.mapping.mode != TeleopMode::Rate {
        return Ok(Some((truth, g.mapping.translation_scale)));
    }
    let mut track = RateTrack::default();
    for h in &mut truth {
        let [x, y, z, w] = h.orientation;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        h.position = track.add(&g.mapping.rate, h.t, &q).into();
    }
    Ok(Some((truth, 1.0)))
}

/// The true hand's position at `t`: the newest truth sample not after it (the first before
/// the truth starts). `truth` is in time order and not empty.
pub(super) fn hand_at(truth: &[HandTruthMsg], t: f64) -> Vector3<f64> {
    let i = truth.partition_point(|h| h.t <= t).saturating_sub(1);
    Vector3::from(truth[i].position)
}

/// The session's phantom motion; `None` without a recorded truth (not a synthetic glove).
pub fn score_phantom(rec: &Recording) -> Result<Option<Phantom>, ReplayError> {
    let Some((truth, scale)) = truth_and_scale(rec)? else {
        return Ok(None);
    };
    if truth.len() < 2 {
        return Ok(None);
    }
    let targets: Vec<(f64, Vector3<f64>)> = rec
        .tool_targets()
        .into_iter()
        .map(|(t, p)| (t, p.translation.vector))
        .collect();
    if targets.len() < 2 {
        return Ok(None);
    }
    Ok(Some(measure(&truth, &targets, scale)))
}

/// The figures from the truth and the targets (both in time order).
fn measure(truth: &[HandTruthMsg], targets: &[(f64, Vector3<f64>)], scale: f64) -> Phantom {
    let hand_at = |t: f64| hand_at(truth, t);
    // The hand's speed at `t`, over the truth samples around it.
    let speed_at = |t: f64| {
        let i = truth
            .partition_point(|h| h.t <= t)
            .clamp(1, truth.len() - 1);
        let (a, b) = (&truth[i - 1], &truth[i]);
        let dt = (b.t - a.t).max(1e-9);
        (Vector3::from(b.position) - Vector3::from(a.position)).norm() / dt
    };
    let mut out = Phantom::default();
    // The rest in progress: its start time and the target there, and the farthest so far.
    let mut rest: Option<(f64, Vector3<f64>, f64)> = None;
    // When each measured rest ended: the last tick before the hand moved on.
    let mut rest_ends = Vec::new();
    for w in targets.windows(2) {
        let ((ta, pa), (tb, pb)) = (w[0], w[1]);
        let moved = pb - pa;
        out.target_path += moved.norm();
        out.path += (moved - (hand_at(tb) - hand_at(ta)) * scale).norm();
        if speed_at(tb) < STILL_SPEED {
            let (start, anchor, far) = rest.get_or_insert((tb, pb, 0.0));
            *far = far.max((pb - *anchor).norm());
            if tb - *start >= MIN_REST_S {
                out.still_drift_max = out.still_drift_max.max(*far);
            }
        } else if let Some((start, _, _)) = rest.take()
            && ta - start >= MIN_REST_S
        {
            out.rests += 1;
            rest_ends.push((ta, pa));
        }
    }
    let (t_end, p_end) = targets[targets.len() - 1];
    if rest.is_some_and(|(start, _, _)| t_end - start >= MIN_REST_S) {
        out.rests += 1;
        rest_ends.push((t_end, p_end));
    }
    (out.correction_max, out.correction_at) = largest_correction(targets, &hand_at, scale);
    for w in rest_ends.windows(2) {
        let ((ta, pa), (tb, pb)) = (w[0], w[1]);
        let hand = (hand_at(tb) - hand_at(ta)) * scale;
        let miss = ((pb - pa) - hand).norm();
        out.motions += 1;
        out.motion_error_max = out.motion_error_max.max(miss);
        out.motions_within += usize::from(miss <= MOTION_SHARE * hand.norm() + MOTION_SLACK);
    }
    out
}

/// The largest `|Δtarget − scale·Δhand|` over any [`CORRECTION_WINDOW_S`] of the ticks, and
/// when its window ended.
fn largest_correction(
    targets: &[(f64, Vector3<f64>)],
    hand_at: &impl Fn(f64) -> Vector3<f64>,
    scale: f64,
) -> (f64, f64) {
    // What the hand does not explain, accumulated from the first tick.
    let (t0, p0) = targets[0];
    let h0 = hand_at(t0);
    let unexplained: Vec<(f64, Vector3<f64>)> = targets
        .iter()
        .map(|&(t, p)| (t, (p - p0) - (hand_at(t) - h0) * scale))
        .collect();
    let (mut best, mut at) = (0.0, t0);
    let mut start = 0;
    for (i, &(t, u)) in unexplained.iter().enumerate() {
        while unexplained[start].0 < t - CORRECTION_WINDOW_S {
            start += 1;
        }
        for &(_, v) in &unexplained[start..i] {
            let d = (u - v).norm();
            if d > best {
                (best, at) = (d, t);
            }
        }
    }
    (best, at)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth(t: f64, x: f64) -> HandTruthMsg {
        HandTruthMsg {
            t,
            position: [x, 0.0, 0.0],
            orientation: [0.0, 0.0, 0.0, 1.0],
            grip: 0.0,
        }
    }

    #[test]
    fn a_target_that_follows_the_hand_has_none_and_a_correction_at_a_rest_shows() {
        // The hand moves 10 cm in 1 s, then rests 2 s.
        let hand: Vec<HandTruthMsg> = (0..=600)
            .map(|i| {
                let t = i as f64 * 0.005;
                truth(t, 0.1 * t.min(1.0))
            })
            .collect();
        let follow: Vec<(f64, Vector3<f64>)> = (0..=300)
            .map(|i| {
                let t = i as f64 * 0.01;
                (t, Vector3::new(0.2 * t.min(1.0), 0.0, 0.0))
            })
            .collect();
        let clean = measure(&hand, &follow, 2.0);
        assert!(
            clean.path < 1e-9 && clean.still_drift_max < 1e-9,
            "{clean:?}"
        );
        assert!((clean.target_path - 0.2).abs() < 1e-9);
        assert_eq!(clean.rests, 1);
        // One rest: no motion between two.
        assert_eq!((clean.motions, clean.motion_error_max), (0, 0.0));
        // The same, but at 2 s the target is pulled back 3 cm over 0.1 s while the hand rests.
        let corrected: Vec<(f64, Vector3<f64>)> = follow
            .iter()
            .map(|&(t, p)| {
                (
                    t,
                    p - Vector3::new(0.03 * ((t - 2.0) / 0.1).clamp(0.0, 1.0), 0.0, 0.0),
                )
            })
            .collect();
        let c = measure(&hand, &corrected, 2.0);
        assert!((c.still_drift_max - 0.03).abs() < 1e-9, "{c:?}");
        assert!((c.path - 0.03).abs() < 1e-9, "{c:?}");
        // The whole 3 cm fall within one window, which ends once the pull-back is done.
        assert!(clean.correction_max < 1e-9, "{clean:?}");
        assert!((c.correction_max - 0.03).abs() < 1e-9, "{c:?}");
        assert!(
            (2.09..=2.1 + CORRECTION_WINDOW_S).contains(&c.correction_at),
            "{c:?}"
        );
        // The same 3 cm taken back over 3 s instead: a window sees a sixth of it.
        let slow: Vec<(f64, Vector3<f64>)> = follow
            .iter()
            .map(|&(t, p)| (t, p - Vector3::new(0.01 * t, 0.0, 0.0)))
            .collect();
        let s = measure(&hand, &slow, 2.0);
        assert!((s.correction_max - 0.005).abs() <= 1e-4 + 1e-9, "{s:?}");
    }

    #[test]
    fn a_motion_between_rests_is_held_to_the_hands_displacement() {
        // Rest 1 s, 10 cm in 1 s, rest 1 s, 10 cm back in 1 s, rest 1 s.
        let x = |t: f64| 0.1 * ((t - 1.0).clamp(0.0, 1.0) - (t - 3.0).clamp(0.0, 1.0));
        let hand: Vec<HandTruthMsg> = (0..=1000)
            .map(|i| truth(i as f64 * 0.005, x(i as f64 * 0.005)))
            .collect();
        // The target makes the first reach 2.5 cm short (within 15 % + 1 cm of 10 cm) and the
        // way back exactly: both within.
        let target: Vec<(f64, Vector3<f64>)> = (0..=500)
            .map(|i| {
                let t = i as f64 * 0.01;
                let short = 0.025 * (t - 1.0).clamp(0.0, 1.0);
                (t, Vector3::new(x(t) - short, 0.0, 0.0))
            })
            .collect();
        let m = measure(&hand, &target, 1.0);
        assert_eq!((m.rests, m.motions, m.motions_within), (3, 2, 2), "{m:?}");
        assert!((m.motion_error_max - 0.025).abs() < 1e-9, "{m:?}");
        // Scaled by 2, the hand asks for 20 cm each way: the target's 7.5 and 10 cm miss both.
        let m2 = measure(&hand, &target, 2.0);
        assert_eq!(
            m2.motions_within, 0,
            "the target moves 1x where 2x is asked: {m2:?}"
        );
        // A target 4 cm short of the first reach misses by more than 2.5 cm.
        let far: Vec<(f64, Vector3<f64>)> = target
            .iter()
            .map(|&(t, p)| {
                (
                    t,
                    p - Vector3::new(0.015 * (t - 1.0).clamp(0.0, 1.0), 0.0, 0.0),
                )
            })
            .collect();
        let f = measure(&hand, &far, 1.0);
        assert_eq!(f.motions_within, 1, "{f:?}");
        assert!((f.motion_error_max - 0.04).abs() < 1e-9, "{f:?}");
    }
}
