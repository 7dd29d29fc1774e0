//! The physics step alone, per shipped robot and a foreign one (Franka's Panda with its own
//! collision meshes), in the demo's scene (table, floor, the ball
//! resting on the table), the arm holding its home pose: with the gripper open, and closed on
//! nothing. Quick (a few seconds), so that two builds can be compared round by round on one
//! machine (`benches/upstream/rapier_ab.sh`), and beside MuJoCo's step of the same robot and
//! scene (`benches/mujoco_step.py`).
//!
//! Each figure is the median (and the least) of rounds of 20 000 steps. Machines of one kind,
//! and one machine from minute to minute, differ by up to 1.5× here: compare only figures taken
//! in one sitting, interleaved.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message

mod common;

use std::hint::black_box;
use std::time::Instant;

use glovetwin::robot::Robot;
use glovetwin::world::{JointTargets, SceneConfig, World};

const ROUNDS: usize = 7;
const STEPS: usize = 20_000;
const WARM_UP: usize = 500;

/// Median and least step time (µs) over the rounds, the gripper at `fingers`.
fn step_us(robot: &Robot, fingers: &[f64]) -> (f64, f64) {
    let mut world =
        World::new(robot.clone(), SceneConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    world.command(&JointTargets {
        arm: robot.config.home.clone(),
        fingers: fingers.to_vec(),
    });
    for _ in 0..WARM_UP {
        world.step();
    }
    let mut rounds: Vec<f64> = (0..ROUNDS)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..STEPS {
                black_box(&mut world).step();
            }
            t0.elapsed().as_secs_f64() / STEPS as f64 * 1e6
        })
        .collect();
    assert!(world.is_sane(), "the world exploded while holding home");
    rounds.sort_by(f64::total_cmp);
    (rounds[ROUNDS / 2], rounds[0])
}

fn main() {
    // `cargo bench` passes `--bench`; a name argument keeps only that robot.
    let only: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    for (name, robot) in common::robots() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let open = robot.config.gripper.open.clone();
        let closed = robot.config.gripper.closed.clone();
        let (home, home_min) = step_us(&robot, &open);
        let (shut, shut_min) = step_us(&robot, &closed);
        println!(
            "step {name}: home {home:.2} µs (least {home_min:.2}), gripper closed {shut:.2} µs (least {shut_min:.2}); median of {ROUNDS} rounds of {STEPS} steps, 2 ms, 1 substep x 4 PGS"
        );
    }
}
