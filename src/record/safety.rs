//! The safety layer's part of a recording: `/safety` (each intervention as it starts and
//! ends), its `/log` lines, and `/tool/target/marker`, the target drawn green, amber or red in
//! Foxglove's 3D panel so an operator sees a clamp as it happens.

use foxglove::messages::{Color, SceneEntity, SceneUpdate, SpherePrimitive, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::RecordError;
use super::foxglove::pose_to_foxglove;
use super::topics;
use super::write::{Recorder, stamp};
use crate::robot::Pose;
use crate::teleop::InterventionKind;

/// Whether a `/safety` message opens or closes an intervention.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SafetyEdge {
    /// The intervention began at `t`.
    Start,
    /// The intervention ended at `t`, after `duration` seconds.
    End,
}

/// `/safety`: one intervention of the safety layer starting or ending.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SafetyMsg {
    /// Session time (s) it started or ended.
    pub t: f64,
    /// What kind of limit.
    pub kind: InterventionKind,
    /// Start or end.
    pub edge: SafetyEdge,
    /// Why, in words with numbers (at the end: at the tick it cut the motion most).
    pub cause: String,
    /// The share of the asked motion let through (1 untouched, 0 held): at the start, that
    /// tick's; at the end, the least over the whole intervention.
    pub scale: f64,
    /// How long it lasted (s); 0 at the start.
    pub duration: f64,
}

impl SafetyMsg {
    /// The message as a `/log` line.
    pub fn log_line(&self) -> String {
        match self.edge {
            SafetyEdge::Start => {
                format!("{}: {} ({})", self.kind, how_much(self.scale), self.cause)
            }
            SafetyEdge::End => format!(
                "{} ended after {:.2} s, at worst {} ({})",
                self.kind,
                self.duration,
                how_much(self.scale),
                self.cause
            ),
        }
    }
}

fn how_much(scale: f64) -> String {
    if scale <= 0.0 {
        "held".into()
    } else {
        format!("slowed to {:.0} %", scale * 100.0)
    }
}

/// How the tool-target marker is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerState {
    /// No limit acts: green.
    Free,
    /// A limit slows the motion: amber.
    Slowed,
    /// A limit holds the arm or clamps the target: red.
    Held,
}

impl MarkerState {
    fn color(self) -> Color {
        let (r, g, b) = match self {
            Self::Free => (0.2, 0.8, 0.3),
            Self::Slowed => (1.0, 0.65, 0.0),
            Self::Held => (0.95, 0.1, 0.1),
        };
        Color { r, g, b, a: 0.8 }
    }
}

/// The marker's diameter (m): visible beside a 6 cm ball without hiding the fingers.
const MARKER_DIAMETER: f64 = 0.03;

impl Recorder {
    /// An intervention starting or ending, on `/safety` and as a `/log` line (a warning when it
    /// starts).
    pub fn safety(&mut self, msg: &SafetyMsg) -> Result<(), RecordError> {
        self.json(topics::SAFETY, msg.t, msg)?;
        let level = match msg.edge {
            SafetyEdge::Start => 3,
            SafetyEdge::End => 2,
        };
        self.log(msg.t, level, "safety", &msg.log_line())
    }

    /// The tool-target marker at `base_from_tool` (in the frame of the base link
    /// `base_frame`), coloured by `state`.
    pub fn target_marker(
        &mut self,
        t: f64,
        base_frame: &str,
        base_from_tool: &Pose,
        state: MarkerState,
    ) -> Result<(), RecordError> {
        let d = MARKER_DIAMETER;
        let entity = SceneEntity {
            timestamp: stamp(t),
            frame_id: base_frame.into(),
            id: "tool_target".into(),
            spheres: vec![SpherePrimitive {
                pose: Some(pose_to_foxglove(base_from_tool)),
                size: Some(Vector3 { x: d, y: d, z: d }),
                color: Some(state.color()),
            }],
            ..Default::default()
        };
        self.proto(
            topics::TOOL_TARGET_MARKER,
            t,
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![entity],
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_lines_say_what_how_much_and_how_long() {
        let mut m = SafetyMsg {
            t: 1.0,
            kind: InterventionKind::Collision,
            edge: SafetyEdge::Start,
            cause: "link4 near table: 2.3 cm apart".into(),
            scale: 0.35,
            duration: 0.0,
        };
        assert_eq!(
            m.log_line(),
            "collision: slowed to 35 % (link4 near table: 2.3 cm apart)"
        );
        m.edge = SafetyEdge::End;
        m.scale = 0.0;
        m.duration = 1.25;
        assert!(
            m.log_line()
                .starts_with("collision ended after 1.25 s, at worst held")
        );
    }
}
