//! The one place where the kinematics' f64 nalgebra poses meet rapier's f32 glam poses.

use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose as RapierPose, Rotation, Vector};

use super::Pose;

/// A pose as rapier's (f32, the rotation renormalised after the cast); same frames, meaning
/// and units (m).
pub fn to_rapier(pose: &Pose) -> RapierPose {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    RapierPose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A rapier pose as glovetwin's f64 pose: the f32 values widen exactly, the rotation is
/// renormalised.
pub fn from_rapier(pose: &RapierPose) -> Pose {
    let t = pose.translation;
    let r = pose.rotation;
    Pose::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

/// A rapier vector as an f64 nalgebra vector (exact).
pub fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}
