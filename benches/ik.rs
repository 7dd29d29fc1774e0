//! IK solve time and success rate on every shipped robot (assist6, panda7, xarm6, iiwa7) and a
//! foreign one (panda-erd: Franka's Panda from example-robot-data, `tests/fixtures/foreign/`):
//! 1000 random reachable targets cold (from home, with restarts) and warm (from a pose
//! 0.05 rad per joint away from the answer), and tracking: the session's solver
//! ([`IkOptions::tracking`]: no restarts, null-space pull) following a random joint-space walk
//! at the control rate, each tick from the previous answer. TRAC-IK's published figures for the
//! peer: Panda 99.7 % at 0.38 ms, iiwa 99.8 % at 0.31 ms (10 000 random poses, 1e-5 tolerance).

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

mod common;
use common::robots;

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use glovetwin::robot::{IkOptions, IkSolver, IkWeights, Pose, Robot};
use rand::{Rng, SeedableRng, rngs::SmallRng};

struct Case {
    target: Pose,
    warm_start: Vec<f64>,
}

fn cases(robot: &Robot, n: usize) -> Vec<Case> {
    let mut rng = SmallRng::seed_from_u64(42);
    (0..n)
        .map(|_| {
            let q: Vec<f64> = robot
                .chain
                .limits
                .iter()
                .map(|l| rng.random_range(l.lower..=l.upper))
                .collect();
            let warm_start = q
                .iter()
                .zip(&robot.chain.limits)
                .map(|(v, l)| l.clamp(v + rng.random_range(-0.05..0.05)))
                .collect();
            Case {
                target: robot.chain.forward(&q),
                warm_start,
            }
        })
        .collect()
}

/// Per-solve wall times and success, printed as median / p99 / rate (criterion reports means).
fn distribution(label: &str, solver: &IkSolver, robot: &Robot, cases: &[Case], warm: bool) {
    let mut times = Vec::with_capacity(cases.len());
    let mut ok = 0;
    for c in cases {
        let start = if warm {
            &c.warm_start
        } else {
            &robot.config.home
        };
        let t0 = Instant::now();
        let s = solver.solve(&c.target, &IkWeights::FULL, start);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        let reached = robot.chain.forward(&s.q);
        let dp = (reached.translation.vector - c.target.translation.vector).norm();
        let dr = reached.rotation.angle_to(&c.target.rotation);
        if s.converged() && dp < 1e-3 && dr < 1f64.to_radians() {
            ok += 1;
        }
    }
    summary(label, "targets, success", times, ok);
}

/// Prints how many of `times` (µs) succeeded and their median, p99 and max.
fn summary(label: &str, what: &str, mut times: Vec<f64>, ok: usize) {
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "{label}: {} {what} {:.1} %, median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        times.len(),
        100.0 * ok as f64 / times.len() as f64,
        pct(0.5),
        pct(0.99),
        times[times.len() - 1]
    );
}

/// A joint-space walk a session's arm could make: each tick every joint moves at most 1 rad/s
/// × 10 ms, bouncing off the middle 70 % of its range (a session keeps off its limits; at
/// the limits themselves LM projected onto them stalls); the targets are its FK.
fn walk(robot: &Robot, n: usize) -> Vec<Pose> {
    let mut rng = SmallRng::seed_from_u64(7);
    let mut q = robot.config.home.clone();
    let mut v: Vec<f64> = q.iter().map(|_| rng.random_range(-1.0..1.0)).collect();
    (0..n)
        .map(|_| {
            for ((qi, vi), l) in q.iter_mut().zip(&mut v).zip(&robot.chain.limits) {
                *vi = (*vi + rng.random_range(-0.2..0.2)).clamp(-1.0, 1.0);
                let (lo, hi) = if l.is_bounded() {
                    let margin = 0.15 * (l.upper - l.lower);
                    (l.lower + margin, l.upper - margin)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                let next = *qi + *vi * 0.01;
                if !(lo..=hi).contains(&next) {
                    *vi = -*vi;
                }
                *qi = (*qi + *vi * 0.01).clamp(lo.min(*qi), hi.max(*qi));
            }
            robot.chain.forward(&q)
        })
        .collect()
}

/// The tracking solver along a walk: converged share, median, p99 and max time per tick.
fn tracking(label: &str, robot: &Robot, targets: &[Pose]) {
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::tracking());
    let mut q = robot.config.home.clone();
    let (mut times, mut ok) = (Vec::with_capacity(targets.len()), 0);
    for t in targets {
        let t0 = Instant::now();
        let s = solver.solve(t, &IkWeights::FULL, &q);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        ok += usize::from(s.converged());
        q = s.q;
    }
    summary(label, "ticks, converged", times, ok);
}

fn bench(c: &mut Criterion) {
    for (name, robot) in robots() {
        let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
        let cases = cases(&robot, 1000);
        distribution(
            &format!("{name} ik cold (from home)"),
            &solver,
            &robot,
            &cases,
            false,
        );
        distribution(
            &format!("{name} ik warm (nearby start)"),
            &solver,
            &robot,
            &cases,
            true,
        );
        tracking(
            &format!("{name} ik tracking (session solver)"),
            &robot,
            &walk(&robot, 5000),
        );
    }
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let cases = cases(&robot, 1000);
    let mut group = c.benchmark_group("ik");
    group.sample_size(10);
    group.bench_function("cold_1000_targets", |b| {
        b.iter(|| {
            for case in &cases {
                black_box(solver.solve(&case.target, &IkWeights::FULL, &robot.config.home));
            }
        })
    });
    group.bench_function("warm_1000_targets", |b| {
        b.iter(|| {
            for case in &cases {
                black_box(solver.solve(&case.target, &IkWeights::FULL, &case.warm_start));
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
