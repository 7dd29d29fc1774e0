//! glovetwin's integration tests, as one test binary: linking the library with rapier, wgpu and
//! parquet once rather than once per file (26 binaries before) is most of what a clean test
//! build costs on two cores. Each module is one area, as a user meets it; `common` holds what
//! several share (the shipped robots, the binary runner, the independent JSON-schema check,
//! clearance measures, live sessions over pseudo-terminals).
//!
//! Run one area with a filter: `cargo test --test suite teleop::` (or `./scripts/test --
//! teleop::`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

mod common;

// The shape of the code: the import map of lib.rs.
mod architecture;

// The glove and its estimators.
mod calibrate_live;
mod calibration;
mod glove;
mod imufusion;
mod real_imu;
mod seed_fixture;

// The robot: descriptions, kinematics, the shipped arms.
mod fk_reference;
mod foreign;
mod ik;
mod robots;
mod urdf;

// The world: physics, grasping, safety.
mod friction;
mod grasp;
mod safety;
mod safety_live;

// Sessions through the binary: demo, teleop, prediction, recordings, rendering.
mod assist;
mod cli;
mod glove_demo;
mod prediction;
mod rate_mode;
mod record;
mod render;
mod takeover;
mod teleop;
mod tremor;
mod watching;

// Work after the fact and beyond one machine.
mod campaign;
mod cluster_recipes;
mod export_lerobot;
mod ray_cluster;

// Hostile input.
mod fuzz;
mod hostile;

// The documentation, checked against the program.
mod docs;
