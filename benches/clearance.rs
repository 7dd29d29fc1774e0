//! The clearance query's cost per control tick on every shipped robot and a
//! foreign one (panda-erd: Franka's Panda with its own collision meshes, `tests/fixtures/foreign/`): the arm's collision
//! shapes placed by FK for a joint vector, against the demo scene's table and floor and two
//! keep-out boxes beside the arm, and the arm's own non-adjacent links, with a 10 cm cutoff
//! (the slow-down zone a safety layer would use). 5 000 random joint vectors in the middle
//! 70 % of each range.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)]

mod common;
use common::robots;

use std::time::Instant;

use glovetwin::robot::{ClearanceModel, MeshProxy, Obstacle};
use glovetwin::world::SceneConfig;
use nalgebra::Translation3;
use rand::{Rng, SeedableRng, rngs::SmallRng};
use rapier3d::math::Vector;
use rapier3d::parry::shape::{Cuboid, SharedShape};

fn boxed(name: &str, half: [f64; 3], base_from_box: glovetwin::robot::Pose) -> Obstacle {
    let h = |i: usize| half[i] as f32;
    Obstacle {
        name: name.into(),
        shape: SharedShape::new(Cuboid::new(Vector::new(h(0), h(1), h(2)))),
        base_from_obstacle: base_from_box,
        work_surface: name == "table",
    }
}

/// The demo scene's table and floor, and two keep-out boxes (a person's side), in the base frame.
fn obstacles(scene: &SceneConfig) -> Vec<Obstacle> {
    let base_from_world = scene.world_from_base().inverse();
    let t = &scene.table;
    let at = |x: f64, y: f64, z: f64| base_from_world * Translation3::new(x, y, z);
    vec![
        boxed(
            "table",
            t.size.map(|s| 0.5 * s),
            at(t.center[0], t.center[1], t.center[2]),
        ),
        boxed("floor", [5.0, 5.0, 0.5], at(0.0, 0.0, -0.5)),
        boxed("keep-out torso", [0.2, 0.15, 0.4], at(0.2, -0.6, 1.0)),
        boxed("keep-out wheelchair", [0.35, 0.35, 0.3], at(0.2, -0.7, 0.3)),
    ]
}

/// A random joint vector in the middle 70 % of each range.
fn random_arm(robot: &glovetwin::robot::Robot, rng: &mut SmallRng) -> Vec<f64> {
    robot
        .chain
        .limits
        .iter()
        .map(|l| {
            let (lo, hi) = if l.is_bounded() {
                (l.lower, l.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            let m = 0.15 * (hi - lo);
            rng.random_range(lo + m..hi - m)
        })
        .collect()
}

/// One model's query times (µs), sorted, and how many poses had something within the cutoff.
struct Timed {
    label: &'static str,
    model: ClearanceModel,
    times: Vec<f64>,
    near: usize,
}

fn main() {
    let scene = SceneConfig::default();
    let obstacles = obstacles(&scene);
    for (name, robot) in robots() {
        // A robot with meshes is also measured on the meshes themselves, interleaved pose by
        // pose with the hulls the guard uses: what the proxy buys, in one sitting.
        let mut models = vec![Timed {
            label: "",
            model: ClearanceModel::new(&robot).unwrap(),
            times: Vec::new(),
            near: 0,
        }];
        if models[0].model.meshes() > 0 {
            models[0].label = " (meshes as convex hulls)";
            models.push(Timed {
                label: " (meshes as triangle meshes)",
                model: ClearanceModel::with_meshes_as(&robot, MeshProxy::TriMesh).unwrap(),
                times: Vec::new(),
                near: 0,
            });
        }
        let mut rng = SmallRng::seed_from_u64(3);
        for _ in 0..5000 {
            let arm = random_arm(&robot, &mut rng);
            let dofs = robot.dof_vector(&arm, &robot.config.gripper.open);
            for m in &mut models {
                let t0 = Instant::now();
                let c = m.model.query(&robot, &dofs, &obstacles, 0.1).unwrap();
                m.times.push(t0.elapsed().as_secs_f64() * 1e6);
                m.near += usize::from(c.arm.is_some() || c.gripper.is_some() || c.own.is_some());
            }
        }
        for m in &mut models {
            let (shapes, pairs) = m.model.counts();
            m.times.sort_by(f64::total_cmp);
            let pct = |p: f64| m.times[((m.times.len() - 1) as f64 * p).round() as usize];
            println!(
                "{name} clearance{} ({shapes} shapes, {} meshes, {pairs} own pairs, {} obstacles; {} of 5000 poses within 10 cm of something): median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
                m.label,
                m.model.meshes(),
                obstacles.len(),
                m.near,
                pct(0.5),
                pct(0.99),
                m.times[m.times.len() - 1]
            );
        }
    }
}
