//! The session's safety layer in one place: what the scene's `[safety]` makes of the
//! controller, what it did, and what the user feels of it.
//!
//! - the controller: the scene's table, floor, pedestal and keep-out volumes as the clearance
//!   guard's obstacles, with its margins, joint limits and singularity slow-down
//!   ([`controller_for`], [`obstacles`], [`guard_for`], [`limits_for`]);
//! - episodes: each tick's interventions, from the input and the controller, turned into one
//!   start and one end each for `/safety`, `/log`, the status line and the report
//!   ([`InterventionTracker`], [`KindTotals`]);
//! - haptics: episodes and grasp events as the glove's vibration patterns
//!   ([`haptics_from_safety`], [`haptics_from_grasp`]).
//!
//! The mechanisms themselves are the robot stage's (`robot::{guard, clearance,
//! motion_limits, singularity}`), the glove-side limits (tool speed, stale glove, clutch) the
//! teleop stage's, and the keep-out volumes are part of the world's scene, which they
//! describe; this module only wires them to a session.

mod controller;
mod episodes;
mod haptics;

pub use controller::{controller_for, guard_for, limits_for, obstacles};
pub use episodes::{END_AFTER, InterventionTracker, KindTotals, keep_worst};
pub use haptics::{haptics_from_grasp, haptics_from_safety};
