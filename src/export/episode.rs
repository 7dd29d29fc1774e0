//! One recording as one dataset episode: its control ticks sampled on the dataset's frame
//! grid.
//!
//! Frame `k` is at session time `t0 + k / fps`, `t0` the first recorded `/joints` tick, up to
//! the last tick. At each frame time:
//! - `observation.state` is the measured joint positions interpolated between the ticks
//!   around it, as the renderer interpolates the links it draws, so a frame's picture and its
//!   state show the same arm;
//! - `action` is the joint targets of the latest tick at or before it: a target is a command
//!   held until the next tick, so interpolating it would invent commands never sent;
//! - `action.tool_target` is the latest tool target (base frame), position and quaternion,
//!   with the quaternion's sign kept continuous from frame to frame (q and −q are the same
//!   rotation; a sign flip would read as a jump to a learner).

use nalgebra::{UnitQuaternion, Vector3};

use super::ExportError;
use crate::record::{self, JointStateMsg, Recording};
use crate::world::{GraspEvent, GraspEventKind};

/// The most frames one episode may have (9.3 h at 30 fps): a recording's tick times are
/// untrusted, and two ticks a year apart must not ask for a billion frames.
pub const MAX_EPISODE_FRAMES: usize = 1_000_000;

/// Values per `action.tool_target` row: x, y, z (m), qx, qy, qz, qw.
pub const TOOL_TARGET_NAMES: [&str; 7] = ["x", "y", "z", "qx", "qy", "qz", "qw"];

/// A recording sampled on the frame grid.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeFrames {
    /// The recording, as displayed.
    pub source: String,
    /// Joint names (arm, then fingers): the names of `state` and `action`.
    pub joints: Vec<String>,
    /// Session time of each frame (s).
    pub times: Vec<f64>,
    /// Measured joint positions, `frames × joints`.
    pub state: Vec<f32>,
    /// Joint targets, `frames × joints`.
    pub action: Vec<f32>,
    /// Tool target, `frames × 7` ([`TOOL_TARGET_NAMES`]).
    pub tool_target: Vec<f32>,
    /// Whether the recorded session held the ball (a `held` grasp event, as `eval` scores it).
    pub grasp_success: bool,
}

impl EpisodeFrames {
    /// Frames in the episode.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether it has no frame.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// Samples `rec` at `fps` frames per second. A recording without `/joints` ticks (or whose
/// ticks disagree on the joints) is an error that names it.
pub fn sample(rec: &Recording, fps: u32) -> Result<EpisodeFrames, ExportError> {
    let bad = |message: String| ExportError::Recording {
        path: rec.path.clone(),
        message,
    };
    let ticks: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS)?;
    let ticks: Vec<JointStateMsg> = ticks.into_iter().filter(|j| j.t.is_finite()).collect();
    let (Some(first), Some(last)) = (ticks.first(), ticks.last()) else {
        return Err(bad("no /joints messages: nothing to export".into()));
    };
    let joints = first.names.clone();
    let w = joints.len();
    if let Some(j) = ticks
        .iter()
        .find(|j| j.names != joints || j.position.len() != w || j.target.len() != w)
    {
        return Err(bad(format!(
            "the /joints message at {:.3} s has other joints than the first",
            j.t
        )));
    }
    if ticks.windows(2).any(|p| p[1].t < p[0].t) {
        return Err(bad("/joints ticks go back in time".into()));
    }
    let span = (last.t - first.t) * f64::from(fps);
    if span >= MAX_EPISODE_FRAMES as f64 {
        return Err(bad(format!(
            "its /joints ticks span {:.0} s: more than {MAX_EPISODE_FRAMES} frames at {fps} fps",
            last.t - first.t
        )));
    }
    let times = frame_grid(first.t, last.t, fps);
    let targets = rec.tool_targets();
    let mut frames = EpisodeFrames {
        source: rec.path.clone(),
        joints,
        times: times.clone(),
        state: Vec::with_capacity(times.len() * w),
        action: Vec::with_capacity(times.len() * w),
        tool_target: Vec::with_capacity(times.len() * 7),
        grasp_success: grasp_success(rec)?,
    };
    let mut previous_q: Option<UnitQuaternion<f64>> = None;
    for &t in &times {
        let i = latest_at(&ticks, t, |j| j.t);
        let (a, b) = (&ticks[i], ticks.get(i + 1).unwrap_or(&ticks[i]));
        let s = if b.t > a.t {
            ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for k in 0..w {
            let p = a.position[k] + s * (b.position[k] - a.position[k]);
            frames.state.push(p as f32);
            frames.action.push(a.target[k] as f32);
        }
        let (p, q) = match targets.is_empty() {
            true => (Vector3::zeros(), UnitQuaternion::identity()),
            false => {
                let (_, base_from_target) = &targets[latest_at(&targets, t, |x| x.0)];
                (
                    base_from_target.translation.vector,
                    base_from_target.rotation,
                )
            }
        };
        let q = continuous(q, previous_q.as_ref());
        previous_q = Some(q);
        let c = q.coords;
        frames
            .tool_target
            .extend([p.x, p.y, p.z, c.x, c.y, c.z, c.w].map(|v| v as f32));
    }
    Ok(frames)
}

/// Frame times `t0 + k / fps` from `t0` up to `t1` (both included when on the grid).
pub fn frame_grid(t0: f64, t1: f64, fps: u32) -> Vec<f64> {
    let fps = f64::from(fps.max(1));
    let n = ((t1 - t0) * fps + 1e-6).floor().max(0.0) as usize + 1;
    (0..n).map(|k| t0 + k as f64 / fps).collect()
}

/// Index of the latest item at or before `t` (the first when all are after it).
fn latest_at<T>(items: &[T], t: f64, time: impl Fn(&T) -> f64) -> usize {
    items
        .partition_point(|x| time(x) <= t + 1e-9)
        .saturating_sub(1)
}

/// `q` or `−q`, whichever is nearer `previous` (the same rotation either way).
fn continuous(
    q: UnitQuaternion<f64>,
    previous: Option<&UnitQuaternion<f64>>,
) -> UnitQuaternion<f64> {
    match previous {
        Some(p) if p.coords.dot(&q.coords) < 0.0 => UnitQuaternion::new_unchecked(-q.into_inner()),
        _ => q,
    }
}

/// Whether the session held the ball, as `eval` scores it (a `held` grasp event).
fn grasp_success(rec: &Recording) -> Result<bool, ExportError> {
    let events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    Ok(events.iter().any(|e| e.kind == GraspEventKind::Held))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_covers_the_span_at_fps() {
        assert_eq!(frame_grid(1.0, 2.0, 10).len(), 11);
        assert_eq!(frame_grid(0.0, 0.999, 10).len(), 10);
        assert_eq!(frame_grid(0.0, 0.0, 30), vec![0.0]);
        let g = frame_grid(0.5, 1.5, 4);
        assert_eq!(g, vec![0.5, 0.75, 1.0, 1.25, 1.5]);
    }

    #[test]
    fn ticks_a_year_apart_are_refused_not_allocated() {
        let tick = |t: f64| JointStateMsg {
            t,
            names: vec!["j".into()],
            position: vec![0.0],
            velocity: vec![0.0],
            target: vec![0.0],
            effort: vec![],
        };
        let mut bytes = Vec::new();
        {
            let mut w = mcap::Writer::new(std::io::Cursor::new(&mut bytes)).unwrap();
            let ch = w
                .add_channel(0, record::topics_names::JOINTS, "json", &Default::default())
                .unwrap();
            for (seq, t) in [0.0, 3.2e7].into_iter().enumerate() {
                let data = serde_json::to_vec(&tick(t)).unwrap();
                let header = mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: seq as u32,
                    log_time: seq as u64,
                    publish_time: seq as u64,
                };
                w.write_to_known_channel(&header, &data).unwrap();
            }
            w.finish().unwrap();
        }
        let rec = record::read_bytes(&bytes, "crafted.mcap").unwrap();
        let e = sample(&rec, 30).unwrap_err().to_string();
        assert!(
            e.contains("crafted.mcap") && e.contains("more than 1000000 frames"),
            "{e}"
        );
    }

    #[test]
    fn the_latest_item_at_or_before_a_time() {
        let t = [0.0, 0.1, 0.2];
        assert_eq!(latest_at(&t, 0.15, |x| *x), 1);
        assert_eq!(latest_at(&t, 0.1, |x| *x), 1);
        assert_eq!(latest_at(&t, -1.0, |x| *x), 0);
        assert_eq!(latest_at(&t, 5.0, |x| *x), 2);
    }

    #[test]
    fn a_quaternion_keeps_its_sign_from_frame_to_frame() {
        let a = UnitQuaternion::from_euler_angles(0.0, 0.0, 3.1);
        let b = UnitQuaternion::new_unchecked(
            -UnitQuaternion::from_euler_angles(0.0, 0.0, 3.12).into_inner(),
        );
        let c = continuous(b, Some(&a));
        assert!(c.coords.dot(&a.coords) > 0.0);
        assert!(c.angle_to(&b) < 1e-9, "the same rotation");
    }
}
