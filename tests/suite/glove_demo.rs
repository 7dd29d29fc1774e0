//! The demo through the synthetic glove: the hand performs the scenario wearing a modern IMU
//! glove, `full` estimates it, the teleop mapping drives the arm — and the ball is grasped, for
//! 20 seeded ball places and sensor-noise seeds.

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions, SessionReport};
use glovetwin::world::{placement_for, random_ball_place};

use super::common;

fn run(seed: u64, profile: SensorProfile, estimator: EstimatorKind) -> SessionReport {
    run_glove(seed, GloveSettings::new(profile, estimator, seed), None)
}

/// The demo's session through `glove`, the ball placed by `seed`, recorded to `record`.
fn run_glove(seed: u64, glove: GloveSettings, record: Option<std::path::PathBuf>) -> SessionReport {
    let mut o = SessionOptions::default();
    let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let p = placement_for(&robot, &o.scene, &scenario).unwrap_or_else(|e| panic!("{e}"));
    o.scene.ball.position = random_ball_place(&o.scene, &p, seed);
    o.record = record;
    let input = SessionInput::SyntheticGlove { scenario, glove };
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

#[test]
fn a_datasheet_glove_that_calibrated_itself_grasps_over_20_seeds_without_a_jump() {
    use glovetwin::record::{self, HandEstimateMsg, HandTruthMsg};
    // What the demo does by default: the same glove (seed) performs the six-face procedure,
    // its fit is applied, then it performs the scenario.
    let dir = tempfile::tempdir().unwrap();
    let (mut worst_rms, mut worst_step): (f64, f64) = (0.0, 0.0);
    for seed in 0..20 {
        let glove = common::self_calibrated(seed);
        let path = dir.path().join(format!("{seed}.mcap"));
        let r = run_glove(seed, glove, Some(path.clone()));
        let g = r.glove.as_ref().unwrap();
        assert!(g.calibrated);
        assert!(
            r.grasp.success,
            "seed {seed}: no grasp; {:?}",
            r.grasp.events
        );
        assert_eq!(r.grasp.drops, 0, "seed {seed}");
        worst_rms = worst_rms.max(g.hand_position_rms);
        // The hand estimate never steps beyond what the true hand moved between two samples.
        let rec = record::read(&path).unwrap();
        let hand: Vec<HandEstimateMsg> = rec.json(record::topics_names::HAND_ESTIMATE).unwrap();
        let truth: Vec<HandTruthMsg> = rec.json(record::topics_names::GLOVE_TRUTH).unwrap();
        assert_eq!(hand.len(), truth.len());
        for i in 1..hand.len() {
            if !hand[i - 1].calibrated {
                continue;
            }
            let step: f64 = (0..3)
                .map(|k| {
                    let d = (hand[i].position[k] - hand[i - 1].position[k])
                        - (truth[i].position[k] - truth[i - 1].position[k]);
                    d * d
                })
                .sum::<f64>()
                .sqrt();
            worst_step = worst_step.max(step);
        }
        assert!(
            hand.iter().all(|h| h.position_sigma.is_some()),
            "σ recorded"
        );
    }
    eprintln!(
        "calibrated datasheet glove, 20 seeds: hand position RMS up to {:.1} mm, largest step beyond the hand {:.2} mm",
        worst_rms * 1e3,
        worst_step * 1e3
    );
    assert!(
        worst_rms < 0.01,
        "hand position RMS up to {:.1} mm",
        worst_rms * 1e3
    );
    assert!(worst_step < 0.01, "a step of {:.1} mm", worst_step * 1e3);
}

/// A campaign's glove conditions act as they say: lost samples are missing from the stream,
/// added latency makes the tool target trail the script further, and a glove with its errors
/// scaled to nothing tracks the hand nearly exactly.
#[test]
fn glove_conditions_lose_delay_and_scale_as_asked() {
    let nominal = GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, 3);
    let with = |f: &dyn Fn(&mut glovetwin::session::GloveConditions)| {
        let mut g = nominal.clone();
        f(&mut g.conditions);
        let r = run_glove(3, g, None);
        r.glove.unwrap_or_else(|| panic!("no glove report"))
    };
    let base = with(&|_| {});
    let lossy = with(&|c| c.sample_loss = 0.5);
    let share = lossy.samples as f64 / base.samples as f64;
    assert!(
        (0.45..0.55).contains(&share),
        "kept {share:.3} of the samples"
    );
    let late = with(&|c| c.latency = 0.1);
    assert_eq!(late.samples, base.samples);
    let (t0, t1) = (
        base.target_error_rms.unwrap(),
        late.target_error_rms.unwrap(),
    );
    assert!(
        t1 > t0 + 0.005,
        "100 ms late: target error {t0:.4} -> {t1:.4} m"
    );
    // The uncalibrated datasheet glove's errors dominate its hand estimate; scaled to
    // nothing, what is left is quantisation and the estimator's own.
    let datasheet = |scale: f64| {
        let mut g = GloveSettings::new(SensorProfile::imu6_datasheet(), EstimatorKind::Full, 3);
        g.conditions.error_scale = scale;
        run_glove(3, g, None).glove.unwrap().hand_position_rms
    };
    let (worse, perfect) = (datasheet(1.0), datasheet(0.0));
    assert!(perfect < 0.5 * worse, "{perfect} vs {worse}");
    let mut bad = nominal.clone();
    bad.conditions.sample_loss = 0.95;
    assert!(bad.validate().is_err());
}

/// What a rest corrects is held, not played out as motion, and paid back in the next motions:
/// on the default demo (the datasheet glove that calibrated itself), the target moves at most
/// 4 mm while the true hand rests (without the hold at rests: 4.3–12.7 mm on seeds 0–7), less
/// of its path is not the hand's than the hold-less mapping of the same session plays out,
/// every motion between rests moves it as the hand moved within 15 % + 1 cm, and it stays
/// within 7 mm RMS of the scripted tool path (the correction kept for good: up to 13.6). The
/// session report's phantom and target paths are eval's from the recording, within 1 %.
#[test]
fn at_the_hands_rests_the_target_holds_instead_of_playing_out_the_estimators_corrections() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 0..4 {
        let calibrated = common::self_calibrated(seed);
        let (mut scores, mut scripted) = (Vec::new(), Vec::new());
        for hold in [true, false] {
            let mut glove = calibrated.clone();
            glove.mapping.hold_at_rest = hold;
            let path = dir.path().join(format!("{seed}-{hold}.mcap"));
            let r = run_glove(seed, glove, Some(path.clone()));
            assert!(r.grasp.success, "seed {seed}, hold {hold}: no grasp");
            scripted.push(r.glove.as_ref().unwrap().target_error_rms.unwrap());
            let rec = glovetwin::record::read(&path).unwrap();
            let p = glovetwin::analysis::score_phantom(&rec).unwrap().unwrap();
            assert!(p.rests >= 2, "{} rests", p.rests);
            // The session's own count (what a campaign reports) is eval's, from the recording.
            let g = r.glove.as_ref().unwrap();
            let phantom = g.phantom_path.unwrap();
            assert!(
                (phantom - p.path).abs() <= 0.01 * p.path,
                "{phantom} against {p:?}"
            );
            assert!((g.target_path - p.target_path).abs() <= 0.01 * p.target_path);
            scores.push(p);
        }
        let (held, played) = (&scores[0], &scores[1]);
        eprintln!(
            "seed {seed}: at rests {:.1} mm with the hold, {:.1} without; not the hand's {:.0} / {:.0} mm",
            held.still_drift_max * 1e3,
            played.still_drift_max * 1e3,
            held.path * 1e3,
            played.path * 1e3
        );
        assert!(
            held.still_drift_max <= 0.004,
            "seed {seed}: {:.1} mm",
            held.still_drift_max * 1e3
        );
        assert!(held.still_drift_max < played.still_drift_max);
        assert!(held.path < played.path);
        assert!(held.motions >= 4, "{held:?}");
        assert_eq!(held.motions_within, held.motions, "{held:?}");
        // The largest correction within half a second: 7-13 mm with the hold over seeds 0-7
        // (7-17 mm without, 2026-12-24), where the aim is 5 mm; held from growing.
        assert!(
            held.correction_max > 0.0 && held.correction_max < 0.015,
            "seed {seed}: {:.1} mm",
            held.correction_max * 1e3
        );
        assert!(
            scripted[0] < 0.007,
            "{:.1} mm from the script",
            scripted[0] * 1e3
        );
    }
}
