//! The teleop stage: hand pose (relative to where the session started) → end-effector target.
//!
//! - The hand's start pose maps to the arm's home tool pose.
//! - Translation: the hand's displacement, in the start frame's axes (gravity-aligned, yaw of
//!   the hand at the start — the user faces the way the arm's base does), times
//!   `translation_scale`, added to the anchor tool position; the result is clamped into the
//!   workspace box (base frame).
//! - Orientation: the hand's rotation since the anchor, expressed in world axes, applied to the
//!   tool about its own origin (turn the hand 30° about the vertical and the tool turns 30°
//!   about the vertical), if `map_orientation`.
//! - Smoothing: a first-order low-pass on position and rotation.
//! - Clutch: while engaged the target holds still whatever the hand does; on release the hand's
//!   pose at that moment becomes the new anchor for the target where it stopped, so the user
//!   can re-centre (bring the hand back to a comfortable place) and continue. The glove signals
//!   it by a gesture no grasp makes: the thumb flexed while the index finger stays straight
//!   (see [`clutch_gesture`]).

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::estimate::HandEstimate;
use crate::geometry::Pose;

mod intervention;
mod target;
pub use intervention::{Intervention, InterventionKind, NOTICEABLE};
pub use target::{GripperCommand, IkWeights};

/// How hand motion maps to the tool target: scale, workspace box, smoothing, orientation and
/// clutch gesture. Every field has a default, so a config may give only some.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MappingConfig {
    /// Tool displacement per hand displacement (m/m): above 1 for a longer reach, below 1 for
    /// finer motion; default 1.
    pub translation_scale: f64,
    /// Workspace box of the tool position, in the arm's base frame (m).
    pub workspace_min: [f64; 3],
    /// Upper corner of the workspace box, in the arm's base frame (m); see `workspace_min`.
    pub workspace_max: [f64; 3],
    /// Low-pass time constant (s); 0 = none.
    pub smoothing_tau: f64,
    /// Whether the hand's rotation turns the tool; `false` keeps the anchor orientation
    /// (position-only teleop).
    pub map_orientation: bool,
    /// Clutch gesture: thumb grip above this, index grip below `1 − clutch_threshold`.
    pub clutch_threshold: f64,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            translation_scale: 1.0,
            // In front of and beside the base, from just above the table to 0.6 m up.
            workspace_min: [0.1, -0.6, -0.03],
            workspace_max: [0.85, 0.6, 0.6],
            smoothing_tau: 0.03,
            map_orientation: true,
            clutch_threshold: 0.6,
        }
    }
}

/// A mapping that cannot be used; the text names the field.
#[derive(Debug, thiserror::Error)]
#[error("teleop mapping: {0}")]
pub struct MappingError(pub String);

impl MappingConfig {
    /// Checks every field: finite, a positive scale, a workspace whose minimum is below its
    /// maximum on every axis (`f64::clamp` panics otherwise), a non-negative smoothing time
    /// constant and a clutch threshold in [0.5, 1].
    pub fn validate(&self) -> Result<(), MappingError> {
        let bad = |m: String| Err(MappingError(m));
        if !(self.translation_scale.is_finite() && self.translation_scale > 0.0) {
            return bad(format!(
                "translation_scale {} must be positive",
                self.translation_scale
            ));
        }
        let (lo, hi) = (self.workspace_min, self.workspace_max);
        if lo.iter().chain(&hi).any(|v| !v.is_finite()) || (0..3).any(|i| lo[i] > hi[i]) {
            return bad(format!(
                "workspace_min {lo:?} must be finite and below workspace_max {hi:?} on every axis"
            ));
        }
        if !(self.smoothing_tau.is_finite() && self.smoothing_tau >= 0.0) {
            return bad(format!("smoothing_tau {} must be >= 0", self.smoothing_tau));
        }
        if !(0.5..=1.0).contains(&self.clutch_threshold) {
            return bad(format!(
                "clutch_threshold {} must be in [0.5, 1]",
                self.clutch_threshold
            ));
        }
        Ok(())
    }
}

/// The clutch gesture from per-channel grip values (channel 0 index, 1 thumb): thumb flexed,
/// index straight. A fist (both flexed) is a grasp, not a clutch.
pub fn clutch_gesture(channels: &[f64], threshold: f64) -> bool {
    match channels {
        [index, thumb, ..] => *thumb > threshold && *index < 1.0 - threshold,
        _ => false,
    }
}

/// The tool target of one update, and how it came about.
#[derive(Clone, Debug, PartialEq)]
pub struct TeleopOutput {
    /// The tool target pose in the arm's base frame, smoothed and clamped to the workspace.
    pub base_from_tool: Pose,
    /// The clutch is engaged, so the target held still (a non-finite hand estimate also holds
    /// it, but reports `false`).
    pub clutched: bool,
    /// The target was clamped to the workspace.
    pub clamped: bool,
    /// How far the clamp moved the target (m); 0 when it did not.
    pub clamped_by: f64,
}

impl TeleopOutput {
    /// What this update held or clamped: the clutch, the workspace box.
    pub fn interventions(&self) -> Vec<Intervention> {
        let mut out = Vec::new();
        if self.clutched {
            out.push(Intervention::hold(
                InterventionKind::Clutch,
                "clutch gesture held: the target holds, the hand re-centres",
            ));
        }
        if self.clamped {
            out.push(Intervention::hold(
                InterventionKind::Workspace,
                format!(
                    "target {:.1} cm outside the workspace box, clamped to its edge",
                    self.clamped_by * 100.0
                ),
            ));
        }
        out
    }
}

/// The hand-to-tool mapping and its state: anchor, clutch and smoothed target (see the module
/// docs).
pub struct Teleop {
    config: MappingConfig,
    anchor_hand: Option<(Vector3<f64>, UnitQuaternion<f64>)>,
    anchor_tool: Pose,
    target: Pose,
    clutched: bool,
    last_t: Option<f64>,
}

impl Teleop {
    /// Starts with the target at the arm's home tool pose `base_from_home_tool`; the first hand
    /// pose received becomes the anchor.
    pub fn new(config: MappingConfig, base_from_home_tool: Pose) -> Self {
        Self {
            config,
            anchor_hand: None,
            anchor_tool: base_from_home_tool,
            target: base_from_home_tool,
            clutched: false,
            last_t: None,
        }
    }

    /// The mapping parameters in use.
    pub fn config(&self) -> &MappingConfig {
        &self.config
    }

    /// Takes over from `base_from_tool` (where the arm was held while the input could not be
    /// used: a stale or lost glove, a calibration): the target restarts there and the hand's
    /// next pose becomes the anchor, so only the hand's motion from then on moves the tool —
    /// never towards where the hand went meanwhile.
    pub fn reanchor(&mut self, base_from_tool: Pose) {
        self.anchor_hand = None;
        self.anchor_tool = base_from_tool;
        self.target = base_from_tool;
    }

    /// One tick: the tool target for hand estimate `hand` (its time `t`, in s, sets the smoothing
    /// step) and the clutch input. While clutched, or when the estimate is not finite, the target
    /// holds and the next usable pose re-anchors.
    pub fn update(&mut self, hand: &HandEstimate, clutch: bool) -> TeleopOutput {
        let dt = self.last_t.map(|l| (hand.t - l).max(0.0)).unwrap_or(0.0);
        self.last_t = Some(hand.t);
        let finite = hand.position.iter().all(|v| v.is_finite())
            && hand.orientation.coords.iter().all(|v| v.is_finite());
        if clutch || !finite {
            self.clutched = clutch;
            // Holding: the next release re-anchors at the hand's pose then.
            self.anchor_hand = None;
            return TeleopOutput {
                base_from_tool: self.target,
                clutched: clutch,
                clamped: false,
                clamped_by: 0.0,
            };
        }
        if self.clutched || self.anchor_hand.is_none() {
            self.clutched = false;
            self.anchor_hand = Some((hand.position, hand.orientation));
            self.anchor_tool = self.target;
        }
        let (p0, q0) = self
            .anchor_hand
            .unwrap_or((hand.position, hand.orientation));
        let c = &self.config;
        let displacement = (hand.position - p0) * c.translation_scale;
        let wanted = self.anchor_tool.translation.vector + displacement;
        let clamped_pos =
            Vector3::from_fn(|i, _| wanted[i].clamp(c.workspace_min[i], c.workspace_max[i]));
        let clamped_by = (clamped_pos - wanted).norm();
        let clamped = clamped_by > 1e-12;
        let rotation = if c.map_orientation {
            let turn_world = hand.orientation * q0.inverse();
            turn_world * self.anchor_tool.rotation
        } else {
            self.anchor_tool.rotation
        };
        let alpha = if c.smoothing_tau > 0.0 {
            dt / (c.smoothing_tau + dt)
        } else {
            1.0
        };
        let alpha = if dt == 0.0 && c.smoothing_tau > 0.0 {
            0.0
        } else {
            alpha
        };
        let position = self.target.translation.vector.lerp(&clamped_pos, alpha);
        let rotation = self
            .target
            .rotation
            .try_slerp(&rotation, alpha, 1e-9)
            .unwrap_or(rotation);
        self.target = Pose::from_parts(Translation3::from(position), rotation);
        TeleopOutput {
            base_from_tool: self.target,
            clutched: false,
            clamped,
            clamped_by: if clamped { clamped_by } else { 0.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hand(t: f64, p: [f64; 3], yaw_deg: f64) -> HandEstimate {
        HandEstimate {
            t,
            position: Vector3::from(p),
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians()),
            velocity: Vector3::zeros(),
            still: true,
            zupt: false,
            calibrated: true,
            position_sigma: None,
            heading_sigma: None,
        }
    }

    fn teleop() -> Teleop {
        let config = MappingConfig {
            smoothing_tau: 0.0,
            ..MappingConfig::default()
        };
        Teleop::new(config, Pose::translation(0.4, 0.0, 0.2))
    }

    #[test]
    fn start_maps_to_home_and_motion_is_scaled() {
        let mut t = Teleop::new(
            MappingConfig {
                translation_scale: 2.0,
                smoothing_tau: 0.0,
                ..MappingConfig::default()
            },
            Pose::translation(0.4, 0.0, 0.2),
        );
        let out = t.update(&hand(0.0, [1.0, 1.0, 1.0], 0.0), false);
        assert!(
            (out.base_from_tool.translation.vector - Vector3::new(0.4, 0.0, 0.2)).norm() < 1e-12
        );
        let out = t.update(&hand(0.1, [1.05, 1.0, 0.98], 30.0), false);
        assert!(
            (out.base_from_tool.translation.vector - Vector3::new(0.5, 0.0, 0.16)).norm() < 1e-12
        );
        let yaw = out.base_from_tool.rotation.euler_angles().2;
        assert!((yaw - 30f64.to_radians()).abs() < 1e-9);
    }

    #[test]
    fn the_workspace_clamps_the_target() {
        let mut t = teleop();
        t.update(&hand(0.0, [0.0; 3], 0.0), false);
        let out = t.update(&hand(0.1, [5.0, 0.0, -3.0], 0.0), false);
        assert!(out.clamped);
        let why = out.interventions();
        assert_eq!(why.len(), 1);
        assert_eq!(why[0].kind, InterventionKind::Workspace);
        assert!((out.clamped_by - (4.55f64.powi(2) + 2.77f64.powi(2)).sqrt()).abs() < 1e-9);
        let p = out.base_from_tool.translation.vector;
        assert!((p.x - 0.85).abs() < 1e-12 && (p.z + 0.03).abs() < 1e-12);
    }

    #[test]
    fn the_clutch_holds_and_re_centres() {
        let mut t = teleop();
        t.update(&hand(0.0, [0.0; 3], 0.0), false);
        let moved = t
            .update(&hand(0.1, [0.1, 0.0, 0.0], 0.0), false)
            .base_from_tool;
        // Clutched: the hand goes back to the start, the target stays.
        for i in 0..5 {
            let out = t.update(
                &hand(0.2 + 0.1 * i as f64, [0.1 - 0.02 * i as f64, 0.0, 0.0], 0.0),
                true,
            );
            assert!(out.clutched);
            assert_eq!(out.base_from_tool, moved);
        }
        // Released at the start position: moving 5 cm now moves the target 5 cm from where it held.
        t.update(&hand(1.0, [0.0; 3], 0.0), false);
        let out = t.update(&hand(1.1, [0.05, 0.0, 0.0], 0.0), false);
        assert!(
            (out.base_from_tool.translation.vector
                - (moved.translation.vector + Vector3::new(0.05, 0.0, 0.0)))
            .norm()
                < 1e-12
        );
    }

    #[test]
    fn a_clutch_released_after_the_hand_moved_20_cm_leaves_no_step() {
        let mut t = teleop();
        t.update(&hand(0.0, [0.0; 3], 0.0), false);
        let held = t.update(&hand(0.1, [0.0; 3], 0.0), false).base_from_tool;
        for i in 0..20 {
            t.update(
                &hand(0.2 + 0.01 * i as f64, [0.01 * i as f64, 0.0, 0.0], 0.0),
                true,
            );
        }
        // Released 20 cm from where the clutch engaged: the target stays, then follows the
        // hand's motion from here.
        let out = t.update(&hand(0.5, [0.2, 0.0, 0.0], 0.0), false);
        assert_eq!(out.base_from_tool, held);
        let out = t.update(&hand(0.6, [0.21, 0.0, 0.0], 0.0), false);
        let moved = out.base_from_tool.translation.vector - held.translation.vector;
        assert!((moved - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_takeover_restarts_from_where_the_arm_was_held() {
        let mut t = teleop();
        t.update(&hand(0.0, [0.0; 3], 0.0), false);
        t.update(&hand(0.1, [0.1, 0.0, 0.0], 0.0), false);
        let held = Pose::translation(0.45, 0.05, 0.2);
        t.reanchor(held);
        // The hand is elsewhere now: the target starts from the held pose regardless.
        let out = t.update(&hand(0.2, [0.3, 0.2, 0.0], 0.0), false);
        assert_eq!(out.base_from_tool, held);
    }

    #[test]
    fn the_clutch_gesture_is_thumb_without_index() {
        assert!(clutch_gesture(&[0.1, 0.9], 0.6));
        assert!(!clutch_gesture(&[0.9, 0.9], 0.6), "a fist is a grasp");
        assert!(!clutch_gesture(&[0.1, 0.1], 0.6));
        assert!(!clutch_gesture(&[0.5], 0.6));
    }
}
