//! Physics step time of the demo world (arm + gripper + ball + table) and the demo's real-time
//! factor, headless, on one core.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::demo::{self, DemoOptions};
use glovetwin::world::{JointTargets, SceneConfig, World};

fn bench(c: &mut Criterion) {
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));

    // Whole demo runs: real-time factor (sim time / wall time), the headline number.
    let mut factors = Vec::new();
    for _ in 0..5 {
        let report = demo::run(robot.clone(), &DemoOptions::new(scenario.clone()))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(report.grasp.success);
        factors.push(report.real_time_factor);
    }
    factors.sort_by(f64::total_cmp);
    println!(
        "demo real-time factor (5 runs, 500 Hz physics, 100 Hz control): median {:.1}x, min {:.1}x",
        factors[2], factors[0]
    );

    let mut glove_factors = Vec::new();
    for seed in 0..5 {
        let mut options = DemoOptions::new(scenario.clone());
        options.input = demo::DemoInput::Glove(Box::new(demo::GloveInput::new(
            SensorProfile::imu6(),
            EstimatorKind::Full,
            seed,
        )));
        let report = demo::run(robot.clone(), &options).unwrap_or_else(|e| panic!("{e}"));
        assert!(report.grasp.success);
        glove_factors.push(report.real_time_factor);
    }
    glove_factors.sort_by(f64::total_cmp);
    println!(
        "demo through the synthetic glove (imu6, full; 17 s): median {:.1}x, min {:.1}x",
        glove_factors[2], glove_factors[0]
    );

    let mut group = c.benchmark_group("physics");
    // (substeps, PGS iterations): the default (1, 4) and the substep-heavy alternatives.
    for (substeps, pgs) in [(1usize, 4usize), (1, 1), (2, 2), (4, 1), (8, 1)] {
        let scene = SceneConfig {
            solver_iterations: substeps,
            pgs_iterations: pgs,
            ..SceneConfig::default()
        };
        let mut world = World::new(robot.clone(), scene).unwrap_or_else(|e| panic!("{e}"));
        world.command(&JointTargets {
            arm: robot.config.home.clone(),
            fingers: robot.config.gripper.open.clone(),
        });
        group.bench_function(
            format!("step_demo_world_{substeps}_substeps_{pgs}_pgs"),
            |b| b.iter(|| black_box(&mut world).step()),
        );
    }
    group.sample_size(10);
    group.bench_function("demo_direct_scripted_session", |b| {
        b.iter(|| {
            black_box(demo::run(
                robot.clone(),
                &DemoOptions::new(scenario.clone()),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
