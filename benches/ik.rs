//! IK solve time and success rate on 1000 random reachable targets, cold (from home) and warm
//! (from a pose 0.05 rad per joint away from the answer).

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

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
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "{label}: {} targets, success {:.1} %, median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        cases.len(),
        100.0 * ok as f64 / cases.len() as f64,
        pct(0.5),
        pct(0.99),
        times[times.len() - 1]
    );
}

fn bench(c: &mut Criterion) {
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let cases = cases(&robot, 1000);
    distribution("ik cold (from home)", &solver, &robot, &cases, false);
    distribution("ik warm (nearby start)", &solver, &robot, &cases, true);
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
