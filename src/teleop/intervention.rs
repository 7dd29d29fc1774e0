//! Interventions: each time a safety layer changes what the user asked for — a workspace
//! clamp, a slowdown near the table, a hold while the glove is stale — it says so, as plain
//! data, so the session can show it on the status line, record it on `/safety` and `/log`,
//! draw the target red in Foxglove, and `eval` can count it. Operators who cannot see a clamp
//! react with larger motions; an intervention nobody sees is one the user fights.
//!
//! Defined here, upstream of the robot stage, because both the teleop stage (workspace, tool
//! speed, clutch, stale glove) and the robot stage (collision margin, singularity, joint
//! limits and speeds) produce them.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What kind of limit changed the motion. The order is the order of severity a status line
/// shows them in: a hold for a lost glove before a slowdown for a singularity.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum InterventionKind {
    /// No fresh glove data (stale or lost link): the target holds.
    StaleGlove,
    /// A calibration is running: the target holds.
    Calibration,
    /// The clutch gesture is held: the target holds.
    Clutch,
    /// The estimator says the hand's position cannot be followed (a motion too long without
    /// a rest): the target holds until the next rest re-anchors it.
    PositionUnreliable,
    /// An arm link came near the table, floor, pedestal, a keep-out volume or another link.
    Collision,
    /// The arm came near a singularity (the Jacobian's inverse condition number fell).
    Singularity,
    /// A joint target came near its URDF limit (inside the soft margin).
    JointLimit,
    /// A tool speed (linear or angular) or joint speed / acceleration limit cut the step.
    SpeedLimit,
    /// The target was clamped into the workspace box.
    Workspace,
}

impl InterventionKind {
    /// Every kind, in severity order.
    pub const ALL: [Self; 9] = [
        Self::StaleGlove,
        Self::Calibration,
        Self::Clutch,
        Self::PositionUnreliable,
        Self::Collision,
        Self::Singularity,
        Self::JointLimit,
        Self::SpeedLimit,
        Self::Workspace,
    ];

    /// The kind's name as recordings and reports write it (`stale_glove`, `collision`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::StaleGlove => "stale_glove",
            Self::Calibration => "calibration",
            Self::Clutch => "clutch",
            Self::PositionUnreliable => "position_unreliable",
            Self::Collision => "collision",
            Self::Singularity => "singularity",
            Self::JointLimit => "joint_limit",
            Self::SpeedLimit => "speed_limit",
            Self::Workspace => "workspace",
        }
    }
}

impl std::fmt::Display for InterventionKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One limit acting on one control tick: what, why, and how much of the asked motion it let
/// through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intervention {
    /// What kind of limit.
    pub kind: InterventionKind,
    /// The share of the asked step this limit let through this tick: 1 untouched, 0 held.
    pub scale: f64,
    /// Why, in words with numbers: the link pair and its clearance, the joint and its margin.
    pub cause: String,
}

impl Intervention {
    /// A limit that let `scale` of the step through, for `cause`.
    pub fn new(kind: InterventionKind, scale: f64, cause: impl Into<String>) -> Self {
        Self {
            kind,
            // A NaN share (a degenerate step) reads as a hold.
            scale: if scale.is_nan() {
                0.0
            } else {
                scale.clamp(0.0, 1.0)
            },
            cause: cause.into(),
        }
    }

    /// A hold: nothing of the asked motion went through.
    pub fn hold(kind: InterventionKind, cause: impl Into<String>) -> Self {
        Self::new(kind, 0.0, cause)
    }

    /// `HELD collision` or `SLOWED collision 35%`: a status line's words for it.
    pub fn label(&self) -> String {
        if self.scale <= 0.0 {
            format!("HELD {}", self.kind)
        } else {
            format!("SLOWED {} {:.0}%", self.kind, self.scale * 100.0)
        }
    }
}

/// A step this close to the asked one is not an intervention worth showing: the slowdown of
/// the last few percent of a damper's range, rounding in a slew. Below it, every limit is
/// reported.
pub const NOTICEABLE: f64 = 0.95;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde() {
        for k in InterventionKind::ALL {
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<InterventionKind>(&json).unwrap(), k);
        }
    }

    #[test]
    fn the_scale_stays_a_share() {
        assert_eq!(
            Intervention::new(InterventionKind::Collision, 1.7, "x").scale,
            1.0
        );
        assert_eq!(
            Intervention::new(InterventionKind::Collision, -0.2, "x").scale,
            0.0
        );
    }
}
