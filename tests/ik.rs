//! IK against forward kinematics: targets are FK of random joint vectors within the limits, so
//! each one is reachable by construction.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

use glovetwin::robot::{IkOptions, IkSolver, IkStatus, IkWeights, Pose, Robot};
use rand::{Rng, SeedableRng, rngs::SmallRng};

fn robot() -> Robot {
    Robot::default_arm().unwrap_or_else(|e| panic!("default robot: {e}"))
}

fn random_q(robot: &Robot, rng: &mut SmallRng) -> Vec<f64> {
    robot
        .chain
        .limits
        .iter()
        .map(|l| rng.random_range(l.lower..=l.upper))
        .collect()
}

fn rotation_error(a: &Pose, b: &Pose) -> f64 {
    (a.rotation.inverse() * b.rotation).angle()
}

#[test]
fn a_thousand_random_reachable_targets_solve_to_a_millimetre_and_a_degree_within_limits() {
    let robot = robot();
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let mut rng = SmallRng::seed_from_u64(7);
    let mut failures = Vec::new();
    let n = 1000;
    for i in 0..n {
        let q_true = random_q(&robot, &mut rng);
        let target = robot.chain.forward(&q_true);
        let solution = solver.solve(&target, &IkWeights::FULL, &robot.config.home);
        for (q, l) in solution.q.iter().zip(&robot.chain.limits) {
            assert!(
                q.is_finite() && *q >= l.lower && *q <= l.upper,
                "target {i}: joint {q} outside [{}, {}]",
                l.lower,
                l.upper
            );
        }
        let reached = robot.chain.forward(&solution.q);
        let dp = (reached.translation.vector - target.translation.vector).norm();
        let dr = rotation_error(&reached, &target);
        if solution.status != IkStatus::Converged || dp > 1e-3 || dr > 1f64.to_radians() {
            failures.push((i, dp, dr));
        }
    }
    // The bar is TRAC-IK's 99.7 %; anything that misses is reported as such.
    let rate = 1.0 - failures.len() as f64 / n as f64;
    assert!(
        rate >= 0.997,
        "success rate {rate:.4}; failures (index, m, rad): {failures:?}"
    );
}

#[test]
fn position_only_targets_ignore_orientation() {
    let robot = robot();
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let home = robot.chain.forward(&robot.config.home);
    // A point 10 cm to the side with an orientation no arm could take there together.
    let target = Pose::from_parts(
        (home.translation.vector + nalgebra::Vector3::new(0.0, 0.1, -0.05)).into(),
        nalgebra::UnitQuaternion::from_euler_angles(1.0, 2.0, 3.0),
    );
    let s = solver.solve(&target, &IkWeights::POSITION_ONLY, &robot.config.home);
    assert_eq!(s.status, IkStatus::Converged);
    let reached = robot.chain.forward(&s.q);
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-3);
}

#[test]
fn unreachable_targets_are_flagged_with_the_closest_pose_and_no_nan() {
    let robot = robot();
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let home = robot.chain.forward(&robot.config.home);
    for far in [[2.0, 0.0, 0.2], [0.0, -3.0, 0.0], [0.5, 0.5, 5.0]] {
        let target = Pose::from_parts(
            nalgebra::Translation3::new(far[0], far[1], far[2]),
            home.rotation,
        );
        let s = solver.solve(&target, &IkWeights::POSITION_ONLY, &robot.config.home);
        assert_eq!(s.status, IkStatus::Unreachable, "target {far:?}");
        assert!(s.q.iter().all(|q| q.is_finite()));
        let reached = robot.chain.forward(&s.q);
        let distance = (reached.translation.vector - target.translation.vector).norm();
        let to_base = nalgebra::Vector3::from(far).norm();
        // The closest pose is the arm stretched towards the target: about reach (0.895 m
        // from the shoulder, 1.115 m from the base at most) short of it.
        assert!(
            distance < to_base - 0.8,
            "target {far:?}: stopped {distance:.3} m away"
        );
        assert!((s.position_error - distance).abs() < 1e-9);
    }
    let nan = Pose::translation(f64::NAN, 0.0, 0.0);
    let s = solver.solve(&nan, &IkWeights::FULL, &robot.config.home);
    assert_eq!(s.status, IkStatus::Unreachable);
    assert!(s.q.iter().all(|q| q.is_finite()));
}

#[test]
fn warm_starts_from_a_nearby_pose_stay_on_the_same_branch() {
    let robot = robot();
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let mut rng = SmallRng::seed_from_u64(11);
    for _ in 0..200 {
        let q0 = random_q(&robot, &mut rng);
        let q1: Vec<f64> = q0
            .iter()
            .zip(&robot.chain.limits)
            .map(|(q, l)| l.clamp(q + rng.random_range(-0.05..0.05)))
            .collect();
        let s = solver.solve(&robot.chain.forward(&q1), &IkWeights::FULL, &q0);
        assert_eq!(s.status, IkStatus::Converged);
        assert_eq!(s.restarts, 0, "a nearby target needs no restart");
        let moved =
            s.q.iter()
                .zip(&q0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(moved < 0.3, "jumped {moved} rad from a nearby start");
    }
}

#[test]
fn a_free_roll_axis_is_left_where_it_is() {
    // A top-down target with the tool's roll free, from starts whose roll is anywhere: the
    // solver converges without restarts and leaves the last roll joint alone.
    let robot = robot();
    let solver = IkSolver::new(robot.chain.clone(), IkOptions::default());
    let w = IkWeights {
        position: [1.0; 3],
        rotation: [1.0, 1.0, 0.0],
    };
    let down = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Vector3::x_axis(),
        std::f64::consts::PI,
    );
    for roll in [-2.5, -1.0, 0.0, 1.85, 3.0] {
        let start = [0.68, 0.97, 1.44, 0.0, 0.74, roll];
        let here = robot.chain.forward(&start);
        let target = Pose::from_parts(
            (here.translation.vector + nalgebra::Vector3::new(0.0, 0.0, -0.02)).into(),
            down,
        );
        let s = solver.solve(&target, &w, &start);
        assert_eq!(s.status, IkStatus::Converged, "roll {roll}");
        assert_eq!(s.restarts, 0, "roll {roll}: needed restarts");
        assert!(
            (s.q[5] - roll).abs() < 0.05,
            "roll {roll}: the free roll moved to {}",
            s.q[5]
        );
    }
}
