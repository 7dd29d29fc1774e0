//! The demo through the synthetic glove: the hand performs the scenario wearing a modern IMU
//! glove, `full` estimates it, the teleop mapping drives the arm — and the ball is grasped, for
//! 20 seeded ball places and sensor-noise seeds.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::placement::random_ball_place;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions, SessionReport};

fn run(seed: u64, profile: SensorProfile, estimator: EstimatorKind) -> SessionReport {
    let mut o = SessionOptions::default();
    o.scene.ball.position = random_ball_place(&o.scene, seed);
    let input = SessionInput::SyntheticGlove {
        scenario: Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}")),
        glove: GloveSettings::new(profile, estimator, seed),
    };
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    glovetwin::session::run(robot, &o, input).unwrap_or_else(|e| panic!("{e}"))
}

fn glove_grasps(seeds: std::ops::Range<u64>) {
    for seed in seeds {
        let r = run(seed, SensorProfile::imu6(), EstimatorKind::Full);
        let g = r
            .glove
            .as_ref()
            .unwrap_or_else(|| panic!("no glove report"));
        assert!(
            r.grasp.success,
            "seed {seed}: no grasp through the glove; hand error max {:.1} mm; events {:?}",
            g.hand_position_max * 1e3,
            r.grasp.events
        );
        assert!(r.grasp.max_lift >= 0.05 && r.grasp.max_hold >= 1.0);
        assert_eq!(r.grasp.drops, 0, "seed {seed}");
        assert!(
            g.hand_position_rms < 0.01,
            "seed {seed}: hand position RMS {:.1} mm",
            g.hand_position_rms * 1e3
        );
        assert!(g.hand_orientation_rms_deg < 1.0);
        assert!(r.world_sane);
    }
}

#[test]
fn glove_grasps_seeds_0_to_4() {
    glove_grasps(0..5);
}
#[test]
fn glove_grasps_seeds_5_to_9() {
    glove_grasps(5..10);
}
#[test]
fn glove_grasps_seeds_10_to_14() {
    glove_grasps(10..15);
}
#[test]
fn glove_grasps_seeds_15_to_19() {
    glove_grasps(15..20);
}

#[test]
fn the_2010_estimator_misses_where_full_succeeds() {
    // Same ball, same hand: the seed estimator's zero projection matrix ignores the reach.
    let r = run(3, SensorProfile::imu6(), EstimatorKind::Seed);
    assert!(!r.grasp.success);
    let g = r
        .glove
        .as_ref()
        .unwrap_or_else(|| panic!("no glove report"));
    assert!(
        g.hand_position_max > 0.1,
        "seed tracked the hand to {:.3} m",
        g.hand_position_max
    );
    assert!(r.world_sane);
}

#[test]
fn a_datasheet_grade_glove_grasps_over_20_seeds() {
    // The same part as its datasheet specifies it, uncalibrated (issue 12's glove as shipped):
    // every grasp still holds, though the hand is tracked less closely.
    let (mut worst_rms, mut worst_ori): (f64, f64) = (0.0, 0.0);
    for seed in 0..20 {
        let r = run(seed, SensorProfile::imu6_datasheet(), EstimatorKind::Full);
        let g = r
            .glove
            .as_ref()
            .unwrap_or_else(|| panic!("no glove report"));
        assert!(
            r.grasp.success,
            "seed {seed}: no grasp; events {:?}",
            r.grasp.events
        );
        assert_eq!(r.grasp.drops, 0, "seed {seed}");
        assert!(r.world_sane);
        worst_rms = worst_rms.max(g.hand_position_rms);
        worst_ori = worst_ori.max(g.hand_orientation_rms_deg);
    }
    eprintln!(
        "datasheet glove, 20 seeds: hand position RMS up to {:.1} mm, orientation RMS up to {:.2}°",
        worst_rms * 1e3,
        worst_ori
    );
    assert!(
        worst_rms < 0.02,
        "hand position RMS up to {:.1} mm",
        worst_rms * 1e3
    );
    assert!(worst_ori < 2.5, "orientation RMS up to {worst_ori:.2}°");
}
