//! The recorded states of a session as a function of time: `/tf` per control tick, the tool
//! targets and the hand, interpolated to any frame time.

use nalgebra::{Translation3, Vector3};
use prost::Message;

use super::{FramesError, OverlayFlags};
use crate::record::{self, HandEstimateMsg, Recording};
use crate::record::{pose_from_foxglove, quat_from_xyzw};
use crate::render::{FrameState, Overlays, SceneModel};
use crate::robot::Pose;

struct Tick {
    t: f64,
    world_from_link: Vec<Option<Pose>>,
    world_from_ball: Option<Pose>,
    world_from_other_balls: Vec<Option<Pose>>,
}

/// The index of an other ball's frame (`ball_1` → 0), as the recorder names them.
fn other_ball_index(frame: &str) -> Option<usize> {
    let n: usize = frame.strip_prefix("ball_")?.parse().ok()?;
    // A recording names at most a scene's other balls; a larger number is not one.
    (1..=crate::world::MAX_OTHER_BALLS)
        .contains(&n)
        .then(|| n - 1)
}

/// The recorded states of a session, ready to be sampled at any time.
pub struct Timeline {
    ticks: Vec<Tick>,
    targets: Vec<(f64, Pose)>,
    hands: Vec<(f64, Pose)>,
    trail: Vec<(f64, [f64; 3])>,
}

fn lerp_pose(a: &Pose, b: &Pose, s: f64) -> Pose {
    let p = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Pose::from_parts(Translation3::from(p), r)
}

/// Index of the last sample at or before `t` and the fraction towards the next.
fn bracket<T>(samples: &[T], time: impl Fn(&T) -> f64, t: f64) -> Option<(usize, usize, f64)> {
    if samples.is_empty() {
        return None;
    }
    let i = samples.partition_point(|s| time(s) <= t);
    if i == 0 {
        return Some((0, 0, 0.0));
    }
    if i == samples.len() {
        return Some((i - 1, i - 1, 0.0));
    }
    let (t0, t1) = (time(&samples[i - 1]), time(&samples[i]));
    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    Some((i - 1, i, s.clamp(0.0, 1.0)))
}

fn sample_pose(samples: &[(f64, Pose)], t: f64) -> Option<Pose> {
    let (a, b, s) = bracket(samples, |x| x.0, t)?;
    Some(lerp_pose(&samples[a].1, &samples[b].1, s))
}

/// One `/tf` message at session time `t`: the model's links and the ball (`None` when it
/// does not decode).
fn tf_tick(t: f64, data: &[u8], model: &SceneModel) -> Option<Tick> {
    let msg = foxglove::messages::FrameTransforms::decode(data).ok()?;
    let mut tick = Tick {
        t,
        world_from_link: vec![None; model.links.len()],
        world_from_ball: None,
        world_from_other_balls: Vec::new(),
    };
    for tf in &msg.transforms {
        let pose = pose_from_foxglove(&foxglove::messages::Pose {
            position: tf.translation,
            orientation: tf.rotation,
        });
        if tf.child_frame_id == "ball" {
            tick.world_from_ball = pose;
        } else if let Some(i) = other_ball_index(&tf.child_frame_id) {
            if tick.world_from_other_balls.len() <= i {
                tick.world_from_other_balls.resize(i + 1, None);
            }
            tick.world_from_other_balls[i] = pose;
        } else if let Some(i) = model.links.iter().position(|l| *l == tf.child_frame_id) {
            tick.world_from_link[i] = pose;
        }
    }
    Some(tick)
}

/// The hand in the arm's space: the first tool target moved by the scaled hand displacement
/// and turned by the hand's rotation since its first calibrated estimate (the teleop mapping
/// without its workspace clamp, smoothing and clutch).
fn hand_path(
    targets: &[(f64, Pose)],
    hand_msgs: &[HandEstimateMsg],
    world_from_base: &Pose,
    translation_scale: f64,
) -> Vec<(f64, Pose)> {
    let mut hands = Vec::new();
    let Some((_, world_from_tool0)) = targets.first() else {
        return hands;
    };
    let Some(h0) = hand_msgs.iter().find(|m| m.calibrated) else {
        return hands;
    };
    let p0 = Vector3::from(h0.position);
    let q0 = quat_from_xyzw(h0.orientation);
    let base_from_world = world_from_base.inverse();
    let base_from_tool0 = base_from_world * world_from_tool0;
    for m in hand_msgs.iter().filter(|m| m.calibrated && m.t >= h0.t) {
        let d = (Vector3::from(m.position) - p0) * translation_scale;
        let r = quat_from_xyzw(m.orientation) * q0.inverse() * base_from_tool0.rotation;
        let base_from_hand = Pose::from_parts(
            Translation3::from(base_from_tool0.translation.vector + d),
            r,
        );
        if base_from_hand
            .translation
            .vector
            .iter()
            .all(|v| v.is_finite())
        {
            hands.push((m.t, world_from_base * base_from_hand));
        }
    }
    hands
}

/// The ball's path, one point every 5 mm.
fn ball_trail(ticks: &[Tick]) -> Vec<(f64, [f64; 3])> {
    let mut trail: Vec<(f64, [f64; 3])> = Vec::new();
    for tick in ticks {
        if let Some(b) = tick.world_from_ball {
            let p: [f64; 3] = b.translation.vector.into();
            let far = trail
                .last()
                .is_none_or(|(_, q)| (Vector3::from(p) - Vector3::from(*q)).norm() >= 0.005);
            if far {
                trail.push((tick.t, p));
            }
        }
    }
    trail
}

impl Timeline {
    /// Reads `/tf` (every link and the ball, per control tick), `/tool/target` and
    /// `/hand/estimate` of a recording.
    pub fn new(
        rec: &Recording,
        model: &SceneModel,
        world_from_base: &Pose,
        translation_scale: f64,
    ) -> Result<Self, FramesError> {
        let mut ticks = Vec::new();
        let mut hand_msgs = Vec::new();
        for (topic, log_time, data) in &rec.messages {
            let t = *log_time as f64 * 1e-9;
            match topic.as_str() {
                record::topics_names::TF => ticks.extend(tf_tick(t, data, model)),
                record::topics_names::HAND_ESTIMATE => {
                    if let Ok(m) = serde_json::from_slice::<HandEstimateMsg>(data) {
                        hand_msgs.push(m);
                    }
                }
                _ => {}
            }
        }
        if ticks.is_empty() {
            return Err(FramesError::NoTf {
                recording: rec.path.clone(),
            });
        }
        let targets: Vec<(f64, Pose)> = rec
            .tool_targets()
            .into_iter()
            .map(|(t, base_from_target)| (t, world_from_base * base_from_target))
            .collect();
        ticks.sort_by(|a, b| a.t.total_cmp(&b.t));
        let ticks = longest_run(ticks, &rec.path);
        let hands = hand_path(&targets, &hand_msgs, world_from_base, translation_scale);
        let trail = ball_trail(&ticks);
        Ok(Self {
            ticks,
            targets,
            hands,
            trail,
        })
    }

    /// First and last recorded state (s).
    pub fn span(&self) -> (f64, f64) {
        (
            self.ticks.first().map_or(0.0, |t| t.t),
            self.ticks.last().map_or(0.0, |t| t.t),
        )
    }

    /// The state at `t`, interpolated between the recorded ticks around it (held before the
    /// first and after the last).
    pub fn state_at(&self, t: f64, overlays: OverlayFlags) -> FrameState {
        let Some((a, b, s)) = bracket(&self.ticks, |x| x.t, t) else {
            return FrameState::default();
        };
        let (ta, tb) = (&self.ticks[a], &self.ticks[b]);
        let pair = |x: &Option<Pose>, y: &Option<Pose>| match (x, y) {
            (Some(x), Some(y)) => Some(lerp_pose(x, y, s)),
            (x, y) => x.or(*y),
        };
        FrameState {
            t,
            world_from_link: ta
                .world_from_link
                .iter()
                .zip(&tb.world_from_link)
                .map(|(x, y)| pair(x, y))
                .collect(),
            world_from_ball: pair(&ta.world_from_ball, &tb.world_from_ball),
            world_from_other_balls: ta
                .world_from_other_balls
                .iter()
                .zip(&tb.world_from_other_balls)
                .map(|(x, y)| pair(x, y))
                .collect(),
            overlays: Overlays {
                world_from_target: overlays
                    .target
                    .then(|| sample_pose(&self.targets, t))
                    .flatten(),
                world_from_hand: overlays.hand.then(|| sample_pose(&self.hands, t)).flatten(),
                ball_trail: if overlays.trail {
                    self.trail
                        .iter()
                        .take_while(|(tt, _)| *tt <= t)
                        .map(|p| p.1)
                        .collect()
                } else {
                    Vec::new()
                },
            },
        }
    }
}

/// Longest gap between two `/tf` messages that still counts as one session (s). A session
/// publishes `/tf` every control tick (10 ms); a clock paused for debugging or a slow
/// machine leaves gaps well under a second.
pub const MAX_TF_GAP_S: f64 = 10.0;

/// The longest run of ticks without a gap over [`MAX_TF_GAP_S`]: frames span the states a
/// session recorded, not its outliers. One `/tf` message at 1e6 s once asked for 5 million
/// frames, one at 1e19 ns for 400 GB.
fn longest_run(ticks: Vec<Tick>, path: &str) -> Vec<Tick> {
    let mut best = 0..0;
    let mut start = 0;
    for i in 1..=ticks.len() {
        if i == ticks.len() || ticks[i].t - ticks[i - 1].t > MAX_TF_GAP_S {
            if i - start > best.len() {
                best = start..i;
            }
            start = i;
        }
    }
    if best.len() < ticks.len() {
        tracing::warn!(
            "{path}: {} of {} /tf messages lie more than {MAX_TF_GAP_S} s from the rest of the \
             session and are not drawn",
            ticks.len() - best.len(),
            ticks.len()
        );
    }
    let mut ticks = ticks;
    ticks.truncate(best.end);
    ticks.drain(..best.start);
    ticks
}

/// Frame times: `from + k / fps` for k = 0 … ⌊(to − from)·fps⌋ − 1, so a span of D seconds
/// gives exactly ⌊fps·D⌋ frames.
pub fn frame_times(from: f64, to: f64, fps: f64) -> Vec<f64> {
    let n = ((to - from) * fps + 1e-6).floor().max(0.0) as usize;
    (0..n).map(|k| from + k as f64 / fps).collect()
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;

    use super::*;

    #[test]
    fn frame_times_give_floor_of_fps_times_span() {
        assert_eq!(frame_times(0.0, 7.0, 30.0).len(), 210);
        assert_eq!(frame_times(1.0, 2.5, 20.0).len(), 30);
        assert_eq!(frame_times(0.0, 6.99, 30.0).len(), 209);
        let t = frame_times(2.0, 3.0, 4.0);
        assert_eq!(t, vec![2.0, 2.25, 2.5, 2.75]);
        assert!(frame_times(3.0, 3.0, 30.0).is_empty());
    }

    #[test]
    fn poses_interpolate_between_ticks_and_hold_outside() {
        let a = (0.0, Pose::translation(0.0, 0.0, 0.0));
        let b = (
            1.0,
            Pose::from_parts(
                Translation3::new(1.0, 2.0, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0),
            ),
        );
        let samples = [a, b];
        let mid = sample_pose(&samples, 0.25).unwrap();
        assert!((mid.translation.vector - Vector3::new(0.25, 0.5, 0.0)).norm() < 1e-12);
        assert!((mid.rotation.angle() - 0.25).abs() < 1e-12);
        assert_eq!(sample_pose(&samples, -1.0).unwrap(), a.1);
        assert_eq!(sample_pose(&samples, 5.0).unwrap(), b.1);
        assert!(sample_pose(&[], 0.0).is_none());
    }

    #[test]
    fn an_outlying_tf_time_does_not_stretch_the_span() {
        let tick = |t: f64| Tick {
            t,
            world_from_link: Vec::new(),
            world_from_ball: None,
            world_from_other_balls: Vec::new(),
        };
        let mut ticks: Vec<Tick> = (0..100).map(|k| tick(k as f64 * 0.01)).collect();
        ticks.push(tick(1e6));
        ticks.insert(0, tick(-1e10));
        let run = longest_run(ticks, "crafted.mcap");
        assert_eq!(run.len(), 100);
        assert_eq!((run[0].t, run[99].t), (0.0, 0.99));
    }

    #[test]
    fn a_recording_without_tf_has_nothing_to_draw() {
        let robot = crate::robot::Robot::default_arm().unwrap();
        let scene = crate::world::SceneConfig::default();
        let model = SceneModel::new(&robot, &scene).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("empty.mcap");
        crate::record::Recorder::create(&path, &crate::record::SessionMetadata::new(), &[])
            .unwrap()
            .finish()
            .unwrap();
        let rec = crate::record::read(&path).unwrap();
        let err = Timeline::new(&rec, &model, &Pose::identity(), 1.0)
            .err()
            .unwrap();
        assert!(err.to_string().contains("no /tf messages"), "{err}");
    }
}
