//! Physics step time of the demo world (arm + gripper + ball + table) and the demo's real-time
//! factor, headless, on one core.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions};
use glovetwin::world::{JointTargets, SceneConfig, World};

fn bench(c: &mut Criterion) {
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));

    // Whole demo runs: real-time factor (sim time / wall time), the headline number.
    let mut factors = Vec::new();
    for _ in 0..5 {
        let input = SessionInput::Scripted(scenario.clone());
        let report = glovetwin::session::run(robot.clone(), &SessionOptions::default(), input)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(report.grasp.success);
        factors.push(report.real_time_factor);
    }
    factors.sort_by(f64::total_cmp);
    println!(
        "demo real-time factor (5 runs, 500 Hz physics, 100 Hz control): median {:.1}x, min {:.1}x",
        factors[2], factors[0]
    );

    // Recording: the same glove sessions written to MCAP, then re-simulated from the file.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let (mut with_rec, mut without, mut bytes, mut sim, mut ticks) = (0.0, 0.0, 0u64, 0.0, 0usize);
    let (mut resim_wall, mut resim_sim) = (0.0, 0.0);
    let mut glove_factors = Vec::new();
    for seed in 0..5 {
        let mut options = SessionOptions::default();
        let input = || SessionInput::SyntheticGlove {
            scenario: scenario.clone(),
            glove: GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, seed),
        };
        let plain = glovetwin::session::run(robot.clone(), &options, input())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(plain.grasp.success);
        glove_factors.push(plain.real_time_factor);
        let path = dir.path().join(format!("s{seed}.mcap"));
        options.record = Some(path.clone());
        let recorded = glovetwin::session::run(robot.clone(), &options, input())
            .unwrap_or_else(|e| panic!("{e}"));
        without += plain.wall_time;
        with_rec += recorded.wall_time;
        sim += recorded.sim_time;
        ticks += recorded.control_ticks;
        bytes += std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        let rec = glovetwin::record::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let t0 = std::time::Instant::now();
        let out =
            glovetwin::analysis::resim(&rec, None, &[], None).unwrap_or_else(|e| panic!("{e}"));
        assert!(out.identical());
        resim_wall += t0.elapsed().as_secs_f64();
        resim_sim += out.report.sim_time;
    }
    glove_factors.sort_by(f64::total_cmp);
    println!(
        "demo through the synthetic glove (imu6, full; 17 s): median {:.1}x, min {:.1}x",
        glove_factors[2], glove_factors[0]
    );
    println!(
        "recording: {:.1} µs per control tick ({:.0}x real time with it, {:.0}x without), {:.2} MB per minute of session",
        (with_rec - without) / ticks as f64 * 1e6,
        sim / with_rec,
        sim / without,
        bytes as f64 / 1e6 / (sim / 60.0)
    );
    println!(
        "resim from the recording (read + re-run + compare): {:.0} sim s per wall s",
        resim_sim / resim_wall
    );

    let files: Vec<std::path::PathBuf> = (0..5)
        .map(|seed| dir.path().join(format!("s{seed}.mcap")))
        .collect();
    let t0 = std::time::Instant::now();
    let scores = glovetwin::analysis::score_files(&files);
    assert!(scores.iter().all(|s| s.is_ok()));
    let eval_wall = t0.elapsed().as_secs_f64();
    println!(
        "eval of {} recordings ({:.1} MB): {:.3} s, {:.0} MB/s",
        files.len(),
        bytes as f64 / 1e6,
        eval_wall,
        bytes as f64 / 1e6 / eval_wall
    );

    rolling_resistance_cost(&robot);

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
            black_box(glovetwin::session::run(
                robot.clone(),
                &SessionOptions::default(),
                SessionInput::Scripted(scenario.clone()),
            ))
        })
    });
    group.finish();
}

/// The step of the demo world with two other balls, with the balls' rolling resistance and
/// without it (rapier's step alone), interleaved block by block so that the machine's drift
/// falls on both alike.
fn rolling_resistance_cost(robot: &Robot) {
    let world = |rolling_resistance: f64| {
        let mut scene = SceneConfig::default();
        scene.ball.rolling_resistance = rolling_resistance;
        scene.other_balls = glovetwin::world::balls_beside(&scene, 2);
        let mut w = World::new(robot.clone(), scene).unwrap_or_else(|e| panic!("{e}"));
        w.command(&JointTargets {
            arm: robot.config.home.clone(),
            fingers: robot.config.gripper.open.clone(),
        });
        w
    };
    let mut worlds = [world(0.02), world(0.0)];
    let mut times = [Vec::new(), Vec::new()];
    const STEPS: u32 = 2000;
    for _ in 0..15 {
        for (w, t) in worlds.iter_mut().zip(&mut times) {
            let t0 = std::time::Instant::now();
            for _ in 0..STEPS {
                black_box(&mut *w).step();
            }
            t.push(t0.elapsed().as_secs_f64() / f64::from(STEPS) * 1e6);
        }
    }
    for t in &mut times {
        t.sort_by(f64::total_cmp);
    }
    println!(
        "step with three balls, 15 interleaved blocks of {STEPS}: rolling resistance 0.02 median {:.2} µs (min {:.2}), none {:.2} µs (min {:.2})",
        times[0][7], times[0][0], times[1][7], times[1][0]
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
