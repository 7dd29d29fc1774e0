//! IK against forward kinematics: targets are FK of random joint vectors within the limits, so
//! each one is reachable by construction.

use crate::common::shipped;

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

/// Follows a line from home out 1.5 m along x, past the reach, and back, 7.5 mm per tick:
/// the largest joint step of one tick, the ticks out of reach, and where it ended.
fn out_and_back(robot: &Robot, options: IkOptions) -> (f64, usize, Pose) {
    let solver = IkSolver::new(robot.chain.clone(), options);
    let home = robot.chain.forward(&robot.config.home);
    let mut q = robot.config.home.clone();
    let (mut largest_step, mut unreachable) = (0.0f64, 0);
    for i in 0..=400 {
        let s = if i <= 200 { i } else { 400 - i } as f64 * 0.0075;
        let mut target = home;
        target.translation.vector.x += s;
        let sol = solver.solve(&target, &IkWeights::FULL, &q);
        assert!(sol.q.iter().all(|v| v.is_finite()));
        let step = sol.q.iter().zip(&q).map(|(a, b)| (a - b).abs());
        largest_step = largest_step.max(step.fold(0.0, f64::max));
        unreachable += usize::from(!sol.converged());
        q = sol.q;
    }
    (largest_step, unreachable, robot.chain.forward(&q))
}

#[test]
fn tracking_never_leaves_the_branch_it_starts_on_even_past_the_reach() {
    // The session's solver follows the line on one branch (no joint jumps), stops at the
    // closest pose while it is out of reach, and comes back home.
    for name in ["iiwa7", "panda7"] {
        let robot = shipped(name);
        let home = robot.chain.forward(&robot.config.home);
        let (largest_step, unreachable, end) = out_and_back(&robot, IkOptions::tracking());
        assert!(unreachable > 50, "{name}: the line should leave the reach");
        assert!(
            largest_step < 0.3,
            "{name}: a joint jumped {largest_step:.2} rad in one tick"
        );
        assert!(
            (end.translation.vector - home.translation.vector).norm() < 1e-3,
            "{name}: did not come back home"
        );
    }
    // The restarting solver, asked the same, swings over to another branch.
    let (largest_step, _, _) = out_and_back(&shipped("iiwa7"), IkOptions::default());
    assert!(
        largest_step > 1.0,
        "restarts jumped only {largest_step:.2} rad"
    );
}

#[test]
fn the_null_space_pull_moves_a_redundant_arm_to_mid_range_without_moving_the_tool() {
    let robot = shipped("panda7");
    let chain = &robot.chain;
    let pull = IkSolver::new(chain.clone(), IkOptions::tracking());
    let still = IkSolver::new(
        chain.clone(),
        IkOptions {
            null_space_gain: 0.0,
            ..IkOptions::tracking()
        },
    );
    let spread = |q: &[f64]| -> f64 {
        q.iter()
            .zip(&chain.limits)
            .map(|(v, l)| ((v - (l.lower + l.upper) / 2.0) / ((l.upper - l.lower) / 2.0)).powi(2))
            .sum()
    };
    // Start near joint 1's and joint 7's limits, and hold the tool where that puts it.
    let mut q = robot.config.home.clone();
    q[0] = 2.5;
    q[2] = -2.4;
    let target = chain.forward(&q);
    let (mut a, mut b) = (q.clone(), q.clone());
    for _ in 0..200 {
        a = pull.solve(&target, &IkWeights::FULL, &a).q;
        b = still.solve(&target, &IkWeights::FULL, &b).q;
    }
    let reached = chain.forward(&a);
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-4);
    assert!(rotation_error(&reached, &target) < 1e-3);
    assert!(
        spread(&a) < 0.8 * spread(&q),
        "spread {:.3} → {:.3}",
        spread(&q),
        spread(&a)
    );
    assert!(
        (spread(&b) - spread(&q)).abs() < 1e-6,
        "without the pull it stays put"
    );
}

#[test]
fn a_spent_time_budget_returns_the_start_marked_unreachable() {
    let robot = robot();
    let solver = IkSolver::new(
        robot.chain.clone(),
        IkOptions {
            time_budget: Some(std::time::Duration::ZERO),
            ..IkOptions::default()
        },
    );
    let mut rng = SmallRng::seed_from_u64(3);
    let target = robot.chain.forward(&random_q(&robot, &mut rng));
    let s = solver.solve(&target, &IkWeights::FULL, &robot.config.home);
    assert_eq!(s.status, IkStatus::Unreachable);
    assert_eq!((s.iterations, s.restarts), (0, 0));
    assert_eq!(s.q, robot.config.home);
}
