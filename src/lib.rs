//! glovetwin: a digital twin of a glove-driven assistive robot arm.
//!
//! Data flows one way, one module per stage:
//!
//! - [`scenario`]: scripted hand motion (timed tool waypoints, gripper commands) — the
//!   stand-in for the glove and, later, the script a synthetic glove plays;
//! - [`robot`]: the URDF arm as data — kinematic tree, config, FK, IK, joint-target control;
//! - [`world`]: the rapier3d physics world — the arm on joint motors, table, ball, grasp
//!   detection;
//! - [`session`]: one run wiring the stages together (the demo).
//!
//! Frames are named in variables the way they compose: `world_from_base * base_from_tool`
//! is `world_from_tool`. The world is Z-up with the floor at z = 0, as URDF is.

pub mod estimate;
pub mod glove;
pub mod record;
pub mod render;
pub mod robot;
pub mod scenario;
pub mod serial;
pub mod session;
pub mod teleop;
pub mod world;
