//! Scripted hand motions: timed keyframes joined by minimum-jerk segments, analytic in
//! position, velocity, acceleration, orientation, body rate and finger flexion.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::SegmentOverlay;

/// One pose of a scripted hand motion and the time it is reached; fields a motion file leaves
/// out are 0 (the start pose, open hand).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandKeyframe {
    /// Arrival time (s from the start of the motion).
    pub t: f64,
    /// Hand position relative to where it started, world axes (m).
    #[serde(default)]
    pub position: [f64; 3],
    /// Orientation relative to the start: R = Rz(yaw) · Ry(pitch) · Rx(roll) (degrees).
    #[serde(default)]
    pub yaw_deg: f64,
    /// Pitch (degrees), about y: see `yaw_deg`.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Roll (degrees), about x: see `yaw_deg`.
    #[serde(default)]
    pub roll_deg: f64,
    /// 0 = open hand, 1 = fist.
    #[serde(default)]
    pub grip: f64,
    /// The clutch gesture at this keyframe instead of `grip`: the thumb flexed, the index
    /// straight (what `teleop` reads as "hold the arm, let me re-centre my hand"). The fingers
    /// move into and out of it over the segments on either side, as they do between grips.
    #[serde(default)]
    pub clutch: bool,
    /// A name for this phase of the motion, carried into [`HandTruth::label`].
    #[serde(default)]
    pub label: String,
    /// What the hand also does on the way to this keyframe: circling, shaking.
    #[serde(default)]
    pub overlay: SegmentOverlay,
}

impl HandKeyframe {
    /// The hand at its start pose, open, at time `t`.
    pub fn at_start(t: f64, label: &str) -> Self {
        Self {
            t,
            position: [0.0; 3],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            grip: 0.0,
            clutch: false,
            label: label.into(),
            overlay: SegmentOverlay::default(),
        }
    }

    /// Flexion of the index and the thumb at this keyframe (0 straight, 1 flexed).
    pub fn fingers(&self) -> [f64; 2] {
        if self.clutch {
            [0.0, 1.0]
        } else {
            [self.grip, self.grip]
        }
    }
}

/// A scripted hand motion: keyframes with minimum-jerk segments between them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandMotion {
    /// The motion's name, used in error messages.
    pub name: String,
    /// The poses to pass through, in time order (`keyframe` entries in a motion file); the hand
    /// holds the first until its time and the last after it.
    #[serde(rename = "keyframe")]
    pub keyframes: Vec<HandKeyframe>,
}

/// The true state of the hand at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct HandTruth {
    /// Time (s): from the motion's start in [`HandMotion::truth`], session time in a
    /// [`SyntheticSession`](super::SyntheticSession).
    pub t: f64,
    /// `start_from_hand` position (m).
    pub position: Vector3<f64>,
    /// Velocity (m/s), start-frame (world) axes.
    pub velocity: Vector3<f64>,
    /// Linear acceleration (m/s²), start-frame axes, gravity not included.
    pub acceleration: Vector3<f64>,
    /// `start_from_hand` rotation.
    pub orientation: UnitQuaternion<f64>,
    /// Angular rate in the hand's own frame (rad/s): what a gyro reads.
    pub angular_velocity: Vector3<f64>,
    /// Grip: 0 = open hand, 1 = fist (the mean of the two fingers).
    pub grip: f64,
    /// Flexion of the index and the thumb (0 straight, 1 flexed): equal in a grip, apart in
    /// the clutch gesture.
    pub fingers: [f64; 2],
    /// The label of the keyframe being moved towards (the last one once the motion is over).
    pub label: String,
}

/// Minimum-jerk profile s(u) and its first two derivatives with respect to u.
pub(super) fn min_jerk(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2,
        30.0 * u2 - 60.0 * u3 + 30.0 * u2 * u2,
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    )
}

/// What is wrong with a hand motion.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// No keyframes at all.
    #[error("motion '{motion}' has no keyframes")]
    Empty {
        /// The motion's name.
        motion: String,
    },
    /// A value that is not finite.
    #[error("keyframe '{label}' at {t} s: values must be finite")]
    NotFinite {
        /// The keyframe's label.
        label: String,
        /// Its time (s).
        t: f64,
    },
    /// A keyframe earlier than the one before it.
    #[error("keyframe '{label}': times must not decrease")]
    Decreasing {
        /// The keyframe's label.
        label: String,
    },
    /// A grip outside 0 (open) … 1 (fist).
    #[error("keyframe '{label}' at {t} s: grip {grip} must be between 0 and 1")]
    Grip {
        /// The keyframe's label.
        label: String,
        /// Its time (s).
        t: f64,
        /// The grip given.
        grip: f64,
    },
    /// A motion file that does not parse, or is longer than a synthetic glove generates.
    #[error("motion {origin}: {message}")]
    Invalid {
        /// The file at fault.
        origin: String,
        /// What is wrong.
        message: String,
    },
}

/// Longest a motion file may last (s): the glove generates every sample up front (at 200 Hz,
/// an hour is 720 000 samples).
pub const MAX_MOTION_S: f64 = 3600.0;
/// Most keyframes in a motion file (a scripted motion has tens).
pub const MAX_KEYFRAMES: usize = 100_000;

impl HandMotion {
    /// Reads a motion file (TOML: `name`, then `[[keyframe]]` tables) and validates it; times
    /// start at 0 and stay within `MAX_MOTION_S` (an hour).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, MotionError> {
        let invalid = |message: String| MotionError::Invalid {
            origin: origin.into(),
            message,
        };
        let motion: HandMotion = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
        if motion.keyframes.len() > MAX_KEYFRAMES {
            return Err(invalid(format!(
                "{} keyframes, more than {MAX_KEYFRAMES}",
                motion.keyframes.len()
            )));
        }
        motion.validate().map_err(|e| invalid(e.to_string()))?;
        let first = motion.keyframes[0].t;
        if first < 0.0 || motion.duration() > MAX_MOTION_S {
            return Err(invalid(format!(
                "keyframe times must lie between 0 and {MAX_MOTION_S} s, not {first} … {}",
                motion.duration()
            )));
        }
        Ok(motion)
    }

    /// The motion's length (s): the last keyframe's time; 0 without keyframes.
    pub fn duration(&self) -> f64 {
        self.keyframes.last().map(|k| k.t).unwrap_or(0.0)
    }

    /// Checks times are finite and increasing, values finite.
    pub fn validate(&self) -> Result<(), MotionError> {
        if self.keyframes.is_empty() {
            return Err(MotionError::Empty {
                motion: self.name.clone(),
            });
        }
        let mut last = f64::NEG_INFINITY;
        for k in &self.keyframes {
            let values = [
                k.t,
                k.position[0],
                k.position[1],
                k.position[2],
                k.yaw_deg,
                k.pitch_deg,
                k.roll_deg,
                k.grip,
            ];
            if values.iter().any(|v| !v.is_finite()) || !k.overlay.is_finite() {
                return Err(MotionError::NotFinite {
                    label: k.label.clone(),
                    t: k.t,
                });
            }
            if !(0.0..=1.0).contains(&k.grip) {
                return Err(MotionError::Grip {
                    label: k.label.clone(),
                    t: k.t,
                    grip: k.grip,
                });
            }
            if k.t < last {
                return Err(MotionError::Decreasing {
                    label: k.label.clone(),
                });
            }
            last = k.t;
        }
        Ok(())
    }

    /// The hand at time `t` (clamped to the motion's span).
    pub fn truth(&self, t: f64) -> HandTruth {
        let k = &self.keyframes;
        let next = k.iter().position(|f| f.t > t).unwrap_or(k.len());
        let (a, b, u, span) = if next == 0 {
            (&k[0], &k[0], 0.0, 1.0)
        } else if next == k.len() {
            (&k[k.len() - 1], &k[k.len() - 1], 0.0, 1.0)
        } else {
            let (a, b) = (&k[next - 1], &k[next]);
            let span = b.t - a.t;
            (a, b, (t - a.t) / span, span)
        };
        let (s, ds, dds) = min_jerk(u);
        let lerp = |x: f64, y: f64| {
            (
                x + (y - x) * s,
                (y - x) * ds / span,
                (y - x) * dds / (span * span),
            )
        };
        let axes: Vec<(f64, f64, f64)> =
            (0..3).map(|i| lerp(a.position[i], b.position[i])).collect();
        let (yaw, dyaw, _) = lerp(a.yaw_deg.to_radians(), b.yaw_deg.to_radians());
        let (pitch, dpitch, _) = lerp(a.pitch_deg.to_radians(), b.pitch_deg.to_radians());
        let (roll, droll, _) = lerp(a.roll_deg.to_radians(), b.roll_deg.to_radians());
        let (fa, fb) = (a.fingers(), b.fingers());
        let fingers = [lerp(fa[0], fb[0]).0, lerp(fa[1], fb[1]).0];
        let extra = if next == 0 || next == k.len() {
            b.overlay.at(-1.0, span, min_jerk)
        } else {
            b.overlay.at(u, span, min_jerk)
        };
        let (roll, droll) = (roll + extra.roll, droll + extra.roll_rate);
        // Body rates of R = Rz(yaw) Ry(pitch) Rx(roll).
        let angular_velocity = Vector3::new(
            droll - dyaw * pitch.sin(),
            dpitch * roll.cos() + dyaw * pitch.cos() * roll.sin(),
            -dpitch * roll.sin() + dyaw * pitch.cos() * roll.cos(),
        );
        HandTruth {
            t,
            position: Vector3::new(axes[0].0, axes[1].0, axes[2].0) + extra.position,
            velocity: Vector3::new(axes[0].1, axes[1].1, axes[2].1) + extra.velocity,
            acceleration: Vector3::new(axes[0].2, axes[1].2, axes[2].2) + extra.acceleration,
            orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(
                roll, pitch, yaw,
            )),
            angular_velocity,
            grip: 0.5 * (fingers[0] + fingers[1]),
            fingers,
            label: if next == 0 {
                a.label.clone()
            } else {
                b.label.clone()
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CLUTCH: &str = r#"
name = "clutch"
[[keyframe]]
t = 0.0
[[keyframe]]
t = 1.0
clutch = true
position = [0.1, 0.0, 0.0]
[[keyframe]]
t = 2.0
grip = 1.0
"#;

    #[test]
    fn a_motion_file_reads_and_the_clutch_bends_the_thumb_alone() {
        let m = HandMotion::from_toml(CLUTCH, "clutch.toml").unwrap();
        assert_eq!(m.keyframes.len(), 3);
        assert_eq!(m.truth(1.0).fingers, [0.0, 1.0]);
        assert_eq!(m.truth(2.0).fingers, [1.0, 1.0]);
        // On the way into the gesture the thumb bends, the index stays straight.
        let half = m.truth(0.5);
        assert!(half.fingers[0] == 0.0 && (half.fingers[1] - 0.5).abs() < 1e-12);
        assert!((half.grip - 0.25).abs() < 1e-12);
        // From the clutch to a fist: the index bends too.
        let on = m.truth(1.5).fingers;
        assert!(on[0] > 0.4 && on[0] < 0.6 && on[1] == 1.0);
    }

    #[test]
    fn a_bad_motion_file_is_refused_with_its_name_and_the_keyframe() {
        let err = |text: &str| {
            HandMotion::from_toml(text, "m.toml")
                .unwrap_err()
                .to_string()
        };
        assert!(err("name = \"x\"\n[[keyframe]]\nt = 0\nspeed = 3\n").contains("m.toml"));
        assert!(err("name = \"x\"\nkeyframe = []\n").contains("no keyframes"));
        let e = err("name = \"x\"\n[[keyframe]]\nt = 1\ngrip = 1.5\nlabel = \"fist\"\n");
        assert!(
            e.contains("m.toml") && e.contains("'fist'") && e.contains("between 0 and 1"),
            "{e}"
        );
        assert!(err("name = \"x\"\n[[keyframe]]\nt = -1\n").contains("between 0 and 3600"));
        assert!(err("name = \"x\"\n[[keyframe]]\nt = 4000\n").contains("between 0 and 3600"));
        let e = err(
            "name = \"x\"\n[[keyframe]]\nt = 2\nlabel = \"a\"\n[[keyframe]]\nt = 1\nlabel = \"b\"\n",
        );
        assert!(e.contains("'b'") && e.contains("must not decrease"), "{e}");
        assert!(err("name = \"x\"\n[[keyframe]]\nt = nan\n").contains("finite"));
    }
}
