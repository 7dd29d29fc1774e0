//! glovetwin: a digital twin of a glove-driven assistive robot arm.
//!
//! Data flows one way, one module per stage, plain data at each boundary; a module imports
//! only modules above it in this list:
//!
//! - [`geometry`] — the [`geometry::Pose`] every stage shares and how frames are named;
//!   [`files`] — outputs that never overwrite an input and are complete or absent;
//!   [`lines`] — untrusted text read line by line with a bound on each line;
//!   [`signal`] — fixed-rate digital filters (biquads, Butterworth cascades);
//! - [`glove`] — what a glove's sensors read: raw counts and SI samples, sensor profiles,
//!   logged streams (CSV), the synthetic glove with its sensor models;
//! - [`serial`] — a glove on a serial port: bounded line framing, the `seed` (2010) and
//!   `raw` wire formats with typed errors, the link reader with reconnects, the line feed
//!   (device clock, sequence loss, range checks), the emulator's pacing;
//! - [`estimate`] — hand pose and grip from glove samples: the 2010 firmware reproduced
//!   (`seed`), the full strapdown filter (`full`), offline correction, grip detection;
//! - [`teleop`] — hand pose → tool target: position or rate mode, scale, workspace clamp,
//!   smoothing, clutch and mode gestures, the hold at rests, the tremor canceller; the target's
//!   IK weights and gripper command; the interventions every limit reports;
//! - [`scenario`] — scripted tool targets (timed waypoints, gripper commands): what a direct
//!   session follows and a synthetic glove's hand performs;
//! - [`robot`] — the URDF arm as data: the validated [`robot::Robot`], FK, IK, joint-target
//!   control within soft limits, speed and acceleration limits, slowed near singularities and
//!   by clearance;
//! - [`world`] — the rapier3d physics world: the arm on joint motors, table, ball, grasp
//!   detection;
//! - [`record`] — sessions to MCAP (Foxglove schemas), read back, recovered, streamed live;
//! - [`render`] — recorded states drawn off-screen with wgpu;
//! - [`session`] — the pipeline that wires the stages at their rates
//!   ([`session::Session`]) over one input per source, its outputs and report;
//! - [`analysis`] — what is done with recordings afterwards: replay, resim, eval, plots,
//!   frames;
//! - [`campaign`] — many sessions planned from a spec, run in shards on any node, aggregated;
//!   [`export`] — recordings as a LeRobot v3.0 dataset (parquet frames, metadata, videos);
//! - [`fuzz`] — entry points that drive each untrusted-input path from arbitrary bytes, for
//!   the bounded harness in `tests/suite/fuzz.rs` and the cargo-fuzz targets in `fuzz/`.
//!
//! Frames are named in variables the way they compose: `world_from_base * base_from_tool`
//! is `world_from_tool`. The world is Z-up with the floor at z = 0, as URDF is.

pub mod analysis;
pub mod campaign;
pub mod estimate;
pub mod export;
pub mod files;
pub mod fuzz;
pub mod geometry;
pub mod glove;
pub mod lines;
pub mod record;
pub mod render;
pub mod robot;
pub mod scenario;
pub mod serial;
pub mod session;
pub mod signal;
pub mod teleop;
pub mod world;
