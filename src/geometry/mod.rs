//! Rigid transforms, shared by every stage, the convention for naming them, ([`to_rapier`], [`from_rapier`])
//! their conversion to the f32 poses of rapier and parry, and ([`box_box_distance`]) the exact
//! distance between two boxes.
//!
//! A [`Pose`] variable is named for the frames it maps between, the way they compose:
//! `world_from_base * base_from_tool` is `world_from_tool`, and `world_from_hand *
//! point_in_hand` is a point in the world. The world is Z-up with the floor at z = 0, as URDF
//! is.

use nalgebra::Isometry3;

mod boxes;
mod rapier;
pub use boxes::box_box_distance;
pub use rapier::{from_rapier, to_rapier, vec_from_rapier};

/// A rigid transform. Names say which way it goes: `parent_from_child * point_in_child`.
pub type Pose = Isometry3<f64>;
