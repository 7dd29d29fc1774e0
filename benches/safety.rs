//! The safety layer's cost per control tick on every shipped robot and a
//! foreign one (panda-erd: Franka's Panda with its own collision meshes, `tests/fixtures/foreign/`): the controller's update
//! (IK, joint limits, singularity damper, clearance guard) over the demo's reach-grasp-lift
//! targets at 100 Hz, in a scene with the table, the floor and two keep-out boxes beside the
//! arm (a person's torso and wheelchair), against the same controller without the safety layer
//! (IK and the velocity slew only). One core, as the control loop runs. The difference of the
//! two is what the safety layer costs.
//!
//! Then the clearance guard's slide: the guard alone, held at the table's margin while each
//! tick asks the arm further down and sideways (the trap the slide frees), with and without
//! the slide, in interleaved blocks of one sitting.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)]

mod common;
use common::robots;

use std::time::Instant;

use glovetwin::robot::{ArmController, Guard, IkMode, Robot};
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

/// Ticks of `ROUNDS` runs of the scenario for each controller `make` builds (by variant),
/// the variants taken in turn within each round, so that the machine's drift falls on all
/// alike: enough ticks (6 750 each) for a p99 that holds still between runs.
fn rounds(
    robot: &Robot,
    scene: &SceneConfig,
    variants: usize,
    make: impl Fn(usize) -> ArmController,
) -> Vec<Vec<f64>> {
    let mut times = vec![Vec::new(); variants];
    for _ in 0..ROUNDS {
        for (v, t) in times.iter_mut().enumerate() {
            t.extend(run(robot, scene, make(v)));
        }
    }
    times
}

const ROUNDS: usize = 5;

/// Blocks of each kind in the slide's comparison, taken in turn.
const SLIDE_BLOCKS: usize = 15;
/// Ticks of a block pressed down and sideways at the margin.
const PRESS_TICKS: usize = 200;

/// The guard of `scene` for `robot`, its slide as given.
fn guard(robot: &Robot, scene: &SceneConfig, slide: bool) -> Guard {
    let mut scene = scene.clone();
    scene.safety.slide = slide;
    safety::guard_for(robot, &scene).unwrap().unwrap()
}

/// Arm and finger joints pressed from home down onto the table by the shoulder until the
/// guard holds them.
fn pressed(robot: &Robot, guard: &mut Guard) -> Vec<f64> {
    let mut q = [robot.config.home.clone(), robot.config.gripper.open.clone()].concat();
    for _ in 0..600 {
        let mut to = q.clone();
        to[1] += 0.01;
        q = guard.step(&q, &to, 0.01).unwrap().0;
    }
    q
}

/// One block: from `q`, each tick asks the shoulder down and the base round; each guarded
/// step's time (µs).
fn press_and_turn(guard: &mut Guard, q: &[f64]) -> Vec<f64> {
    let mut at = q.to_vec();
    let mut times = Vec::with_capacity(PRESS_TICKS);
    for _ in 0..PRESS_TICKS {
        let mut to = at.clone();
        to[1] += 0.01;
        to[0] += 0.005;
        let t0 = Instant::now();
        at = guard.step(&at, &to, 0.01).unwrap().0;
        times.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    times
}

/// The slide's cost on `robot`: guarded steps pressed at the table's margin, with and without
/// it, blocks interleaved.
fn slide_cost(name: &str, robot: &Robot, scene: &SceneConfig) {
    let (mut with, mut without) = (Vec::new(), Vec::new());
    let mut sliding = guard(robot, scene, true);
    let mut scaling = guard(robot, scene, false);
    let start = pressed(robot, &mut scaling);
    let mut down = start.clone();
    down[1] += 0.01;
    let held = scaling.step(&start, &down, 0.01).unwrap().1;
    assert!(held.scale < 0.1, "{name}: not held at the margin: {held:?}");
    for _ in 0..SLIDE_BLOCKS {
        with.extend(press_and_turn(&mut sliding, &start));
        without.extend(press_and_turn(&mut scaling, &start));
    }
    let (w50, w99) = (pct(&mut with, 0.5), pct(&mut with, 0.99));
    let (s50, s99) = (pct(&mut without, 0.5), pct(&mut without, 0.99));
    println!(
        "{name} guarded step pressed at the table's margin, {} ticks each: with the slide median {w50:.1} µs, p99 {w99:.1} µs; without median {s50:.1} µs, p99 {s99:.1} µs",
        with.len()
    );
}

fn main() {
    let scene = scene();
    let ik = IkMode::Tracking.options();
    let (limits, singularity) = safety::limits_for(&scene);
    let mut scaling = scene.clone();
    scaling.safety.slide = false;
    for (name, robot) in robots() {
        // The controller without the layer, with it, with it but no slide, and the layer
        // without its clearance guard (joint limits and the singularity damper).
        let mut times = rounds(&robot, &scene, 4, |v| match v {
            0 => ArmController::new(&robot, ik),
            1 => safety::controller_for(&robot, &scene, ik).unwrap(),
            2 => safety::controller_for(&robot, &scaling, ik).unwrap(),
            _ => ArmController::new(&robot, ik).with_limits(&robot, limits, singularity),
        });
        let mut figures = times.iter_mut().map(|t| (pct(t, 0.5), pct(t, 0.99)));
        let mut next = || figures.next().unwrap();
        let ((p50, p99), (s50, s99), (n50, n99), (l50, l99)) = (next(), next(), next(), next());
        println!(
            "{name} control tick over {} ticks: without the safety layer median {p50:.1} µs, p99 {p99:.1} µs; with it median {s50:.1} µs, p99 {s99:.1} µs (without the guard's slide: {n50:.1} / {n99:.1} µs; joint limits and singularity damper alone: {l50:.1} / {l99:.1} µs); the layer costs {:.1} µs at the median, {:.1} µs at p99",
            times[0].len(),
            s50 - p50,
            s99 - p99
        );
    }
    let robot = Robot::default_arm().unwrap();
    slide_cost("assist6", &robot, &scene);
}
