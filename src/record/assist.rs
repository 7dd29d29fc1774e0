//! The assist's part of a recording: `/assist` (the mapping's mode at the start and at each
//! switch), `/assist/goal` (the grasp assist's belief and blend, each control tick) and
//! `/assist/goal/marker`, its goals drawn in Foxglove's 3D panel.

use foxglove::messages::{Color, SceneEntity, SceneUpdate, SpherePrimitive, Vector3};

use super::RecordError;
use super::foxglove::pose_to_foxglove;
use super::topics;
use super::write::{Recorder, stamp};
use crate::robot::Pose;
use crate::teleop::{AssistState, ModeChange};

impl Recorder {
    /// The teleop mapping's mode taking effect (`/assist`).
    pub fn mode_change(&mut self, change: &ModeChange) -> Result<(), RecordError> {
        self.json(topics::ASSIST, change.t, change)
    }

    /// What the grasp assist believed and did (`/assist/goal`), and its marker in the base
    /// link's frame `base_frame` (`/assist/goal/marker`): a sphere on each goal, larger the
    /// likelier, the likeliest green and as opaque as the blend toward it.
    pub fn assist(&mut self, state: &AssistState, base_frame: &str) -> Result<(), RecordError> {
        self.json(topics::ASSIST_GOAL, state.t, state)?;
        let spheres = state
            .goals
            .iter()
            .zip(&state.belief)
            .enumerate()
            .map(|(i, (g, p))| {
                let d = 0.02 + 0.06 * p;
                let color = if state.goal == Some(i) {
                    Color {
                        r: 0.1,
                        g: 0.8,
                        b: 0.2,
                        a: 0.25 + 0.75 * state.blend,
                    }
                } else {
                    Color {
                        r: 0.6,
                        g: 0.6,
                        b: 0.6,
                        a: 0.4,
                    }
                };
                SpherePrimitive {
                    pose: Some(pose_to_foxglove(&Pose::from_parts(
                        nalgebra::Translation3::new(g[0], g[1], g[2]),
                        Default::default(),
                    ))),
                    size: Some(Vector3 { x: d, y: d, z: d }),
                    color: Some(color),
                }
            })
            .collect();
        let entity = SceneEntity {
            timestamp: stamp(state.t),
            frame_id: base_frame.into(),
            id: "assist_goals".into(),
            spheres,
            ..Default::default()
        };
        self.proto(
            topics::ASSIST_GOAL_MARKER,
            state.t,
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![entity],
            },
        )
    }
}
