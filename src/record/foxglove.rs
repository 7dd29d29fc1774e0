//! The one home of the conversions between glovetwin's nalgebra poses and Foxglove's message
//! types: the recorder writes with them, the frame renderer reads `/tf` and `/tool/target`
//! back with them, and the `/scene` geometry places its primitives with them.

use ::foxglove::messages::{Pose as FoxPose, Quaternion as FoxQuaternion, Vector3 as FoxVector3};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};

use crate::robot::Pose;

/// A pose as Foxglove's `Pose` (position and unit quaternion, both always present).
pub fn pose_to_foxglove(p: &Pose) -> FoxPose {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    FoxPose {
        position: Some(FoxVector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        }),
        orientation: Some(FoxQuaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }),
    }
}

/// A Foxglove `Pose` back as a pose; `None` when its position or orientation is missing, not
/// finite, or the quaternion is (numerically) zero. The quaternion is normalised.
pub fn pose_from_foxglove(p: &FoxPose) -> Option<Pose> {
    let t = p.position.as_ref()?;
    let q = p.orientation.as_ref()?;
    if ![q.x, q.y, q.z, q.w].iter().all(|v| v.is_finite()) {
        return None;
    }
    let rotation = UnitQuaternion::try_new(Quaternion::new(q.w, q.x, q.y, q.z), 1e-12)?;
    let pose = Pose::from_parts(Translation3::new(t.x, t.y, t.z), rotation);
    pose.translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        .then_some(pose)
}

/// A rotation as `[x, y, z, w]`, the order of glovetwin's JSON messages (and Foxglove's).
pub fn quat_to_xyzw(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.coords;
    [c.x, c.y, c.z, c.w]
}

/// `[x, y, z, w]` (as [`quat_to_xyzw`] writes it) back as a rotation, normalised.
pub fn quat_from_xyzw(o: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(o[3], o[0], o[1], o[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip_through_foxglove() {
        let p = Pose::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.2),
        );
        let back = pose_from_foxglove(&pose_to_foxglove(&p)).unwrap();
        assert!((back.translation.vector - p.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&p.rotation) < 1e-12);
        let q = quat_from_xyzw(quat_to_xyzw(&p.rotation));
        assert!(q.angle_to(&p.rotation) < 1e-12);
    }

    #[test]
    fn missing_or_bad_foxglove_poses_are_none() {
        let mut f = pose_to_foxglove(&Pose::identity());
        f.orientation = Some(FoxQuaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        });
        assert!(pose_from_foxglove(&f).is_none());
        f.orientation = Some(FoxQuaternion {
            x: f64::NAN,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        });
        assert!(pose_from_foxglove(&f).is_none());
        let mut g = pose_to_foxglove(&Pose::identity());
        g.position = None;
        assert!(pose_from_foxglove(&g).is_none());
        let mut h = pose_to_foxglove(&Pose::identity());
        h.position = Some(FoxVector3 {
            x: f64::INFINITY,
            y: 0.0,
            z: 0.0,
        });
        assert!(pose_from_foxglove(&h).is_none());
    }
}
