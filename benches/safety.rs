//! The safety layer's cost per control tick on every shipped robot and a
//! foreign one (panda-erd: Franka's Panda with its own collision meshes, `tests/fixtures/foreign/`): the controller's update
//! (IK, joint limits, singularity damper, clearance guard) over the demo's reach-grasp-lift
//! targets at 100 Hz, in a scene with the table, the floor and two keep-out boxes beside the
//! arm (a person's torso and wheelchair), against the same controller without the safety layer
//! (IK and the velocity slew only). One core, as the control loop runs. The difference of the
//! two is what the safety layer costs.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)]

mod common;
use common::robots;

use std::time::Instant;

use glovetwin::robot::{ArmController, IkMode, Robot};
use glovetwin::scenario::Scenario;
use glovetwin::session::{SessionStart, safety};
use glovetwin::world::{KeepOut, SceneConfig};
use nalgebra::Vector3;

/// The demo scene with a person beside the arm: torso and wheelchair as keep-out boxes.
fn scene() -> SceneConfig {
    SceneConfig {
        keep_out: vec![
            KeepOut::Box {
                name: "torso".into(),
                center: [0.2, -0.6, 1.0],
                size: [0.4, 0.3, 0.8],
            },
            KeepOut::Box {
                name: "wheelchair".into(),
                center: [0.2, -0.7, 0.3],
                size: [0.7, 0.7, 0.6],
            },
        ],
        ..SceneConfig::default()
    }
}

/// Runs `controller` over the scenario's targets for `robot`; each tick's update time (µs).
fn run(robot: &Robot, scene: &SceneConfig, mut controller: ArmController) -> Vec<f64> {
    let scenario = Scenario::default_scenario().unwrap();
    let world_from_base = scene.world_from_base();
    let base_from_home_tool = robot.chain.forward(&robot.config.home);
    let ball = &scene.ball.position;
    let start = SessionStart {
        world_from_base,
        base_from_home_tool,
        anchor: Vector3::new(
            ball[0],
            ball[1],
            scene.table.center[2] + 0.5 * scene.table.size[2],
        ),
        goals: Vec::new(),
        wall: Instant::now(),
    };
    let driver = start.driver(&scenario);
    let base_from_world = world_from_base.inverse();
    let dt = 0.01;
    let mut q = robot.config.home.clone();
    let mut times = Vec::new();
    let ticks = (scenario.duration() / dt) as usize;
    for i in 0..ticks {
        let target = driver.sample(i as f64 * dt);
        let base_from_tool = base_from_world * target.world_from_tool;
        let t0 = Instant::now();
        let out = controller.update(&base_from_tool, &target.weights, target.gripper, &q, dt);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        // The arm follows its targets (no physics here: the cost is the controller's).
        q = out.arm;
    }
    times
}

fn pct(times: &mut [f64], p: f64) -> f64 {
    times.sort_by(f64::total_cmp);
    times[((times.len() - 1) as f64 * p).round() as usize]
}

/// Ticks of `ROUNDS` runs of the scenario, each with a fresh controller from `make`: enough
/// ticks (6 750) for a p99 that holds still between runs.
fn rounds(robot: &Robot, scene: &SceneConfig, make: impl Fn() -> ArmController) -> Vec<f64> {
    (0..ROUNDS)
        .flat_map(|_| run(robot, scene, make()))
        .collect()
}

const ROUNDS: usize = 5;

fn main() {
    let scene = scene();
    let ik = IkMode::Tracking.options();
    let (limits, singularity) = safety::limits_for(&scene);
    for (name, robot) in robots() {
        let mut plain = rounds(&robot, &scene, || ArmController::new(&robot, ik));
        let mut with = rounds(&robot, &scene, || {
            safety::controller_for(&robot, &scene, ik).unwrap()
        });
        // The layer without its clearance guard: joint limits and the singularity damper.
        let mut unguarded = rounds(&robot, &scene, || {
            ArmController::new(&robot, ik).with_limits(&robot, limits, singularity)
        });
        let (p50, p99) = (pct(&mut plain, 0.5), pct(&mut plain, 0.99));
        let (s50, s99) = (pct(&mut with, 0.5), pct(&mut with, 0.99));
        let (l50, l99) = (pct(&mut unguarded, 0.5), pct(&mut unguarded, 0.99));
        println!(
            "{name} control tick over {} ticks: without the safety layer median {p50:.1} µs, p99 {p99:.1} µs; with it median {s50:.1} µs, p99 {s99:.1} µs (joint limits and singularity damper alone: {l50:.1} / {l99:.1} µs); the layer costs {:.1} µs at the median, {:.1} µs at p99",
            plain.len(),
            s50 - p50,
            s99 - p99
        );
    }
}
