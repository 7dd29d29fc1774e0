use nalgebra::Vector3;

use crate::estimate::evaluation::accuracy::sessions;
use crate::estimate::full::test_streams::{estimate_session, mean_over};
use crate::estimate::{FullOptions, HandEstimate};
use crate::glove::SensorProfile;
use crate::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};

const RATE: f64 = 200.0;

/// `name` of the evaluation set with every motion after its 3 s start rest `slow` times slower.
fn slowed(name: &str, slow: f64) -> HandMotion {
    let mut m = sessions()
        .into_iter()
        .find(|m| m.name == name)
        .expect("the evaluation set has it");
    for k in &mut m.keyframes {
        if k.t > 3.0 {
            k.t = 3.0 + (k.t - 3.0) * slow;
        }
    }
    m
}

/// The estimates of `motion` through `profile`'s glove (noise `seed`), beside the truth.
fn run(
    motion: &HandMotion,
    profile: &SensorProfile,
    seed: u64,
) -> Vec<(HandEstimate, Vector3<f64>)> {
    let session = generate(
        motion,
        profile,
        SyntheticOptions {
            seed,
            ..SyntheticOptions::default()
        },
    );
    estimate_session(&session, FullOptions::for_profile(profile))
}

fn rms(e: &[(HandEstimate, Vector3<f64>)]) -> f64 {
    (e.iter()
        .map(|(h, t)| (h.position - t).norm_squared())
        .sum::<f64>()
        / e.len() as f64)
        .sqrt()
}

#[test]
fn a_slow_reach_is_followed_where_it_was_taken_for_a_rest() {
    // The reach out takes 1.2 s × 2.5 (1.5 s × 2.5 on the diagonal), then the hand pauses 5 s.
    let profile = SensorProfile::imu6_datasheet();
    for (name, reach_s) in [("reach-20cm", 3.0), ("reach-diagonal", 3.75)] {
        let motion = slowed(name, 2.5);
        for seed in 0..4 {
            let e = run(&motion, &profile, seed);
            // Most of the reach is motion, not rest.
            let still = e
                .iter()
                .filter(|(h, _)| h.t > 3.0 && h.t < 3.0 + reach_s && h.still)
                .count() as f64
                / RATE;
            assert!(
                still < 0.5 * reach_s,
                "{name} {seed}: {still:.1} s of the reach still"
            );
            // Over the reach, the estimate's displacement against the hand's: within 15 % and
            // 1 cm, the bound for a motion.
            let (e0, t0) = mean_over(&e, (2.5, 3.0));
            let (e1, t1) = mean_over(&e, (4.0 + reach_s, 5.0 + reach_s));
            let off = ((e1 - e0) - (t1 - t0)).norm();
            assert!(
                off < 0.15 * (t1 - t0).norm() + 0.01,
                "{name} {seed}: reach {:.1} mm off",
                off * 1e3
            );
            assert!(rms(&e) < 0.03, "{name} {seed}: {:.1} mm RMS", rms(&e) * 1e3);
        }
    }
}

#[test]
fn a_hand_at_rest_is_never_audited_into_motion() {
    // A minute at rest through three gloves, raw or near ideal: the audit's own noise stays
    // under its thresholds.
    let motion = sessions()
        .into_iter()
        .find(|m| m.name == "rest-60s")
        .expect("the evaluation set has rest-60s");
    for profile in [SensorProfile::imu6_datasheet(), SensorProfile::imu6()] {
        for seed in 0..6 {
            let e = run(&motion, &profile, seed);
            let moving = e.iter().filter(|(h, _)| h.t > 1.0 && !h.still).count();
            let worst = e.iter().map(|(h, _)| h.position.norm()).fold(0.0, f64::max);
            assert_eq!(moving, 0, "{} {seed}", profile.name);
            assert!(
                worst < 1e-3,
                "{} {seed}: {:.1} mm",
                profile.name,
                worst * 1e3
            );
        }
    }
}

#[test]
fn at_their_own_pace_the_evaluation_reaches_stay_as_they_were() {
    // The audit must not cost the reaches it was not needed for: each ends within 1 cm of the
    // hand, as before it (1.6–8.8 mm largest error on these seeds).
    let profile = SensorProfile::imu6_datasheet();
    for name in ["reach-20cm", "reach-diagonal"] {
        let motion = slowed(name, 1.0);
        for seed in 0..4 {
            let e = run(&motion, &profile, seed);
            let worst = e
                .iter()
                .map(|(h, t)| (h.position - t).norm())
                .fold(0.0, f64::max);
            assert!(worst < 0.012, "{name} {seed}: {:.1} mm", worst * 1e3);
        }
    }
}

/// A slow and weak user's reach for a far ball, as their hand made it in the campaign: 22 cm
/// out and down in 2.6 s, then, half a second after it ends, the 5.5 cm descent to the ball in
/// 1.9 s.
fn reach_pause_descend() -> HandMotion {
    let at = |t: f64, position: [f64; 3]| HandKeyframe {
        position,
        ..HandKeyframe::at_start(t, "")
    };
    HandMotion {
        name: "reach-pause-descend".into(),
        keyframes: vec![
            at(3.3, [0.0; 3]),
            at(5.9, [-0.02, 0.22, -0.077]),
            at(6.4, [-0.02, 0.22, -0.077]),
            at(8.3, [-0.019, 0.212, -0.132]),
            at(12.0, [-0.019, 0.212, -0.132]),
        ],
    }
}

#[test]
fn a_slow_descent_that_begins_in_a_rest_is_followed() {
    // The window finds a rest in the middle of the descent, where its speed is steady. Before
    // an audit carried into a rest was judged against where the hand last settled, the
    // estimate stopped there and missed the descent (55–61 mm off on these seeds).
    let motion = reach_pause_descend();
    let profile = SensorProfile::imu6_datasheet();
    for seed in 0..6 {
        let e = run(&motion, &profile, seed);
        let (e0, t0) = mean_over(&e, (6.3, 6.4));
        let (e1, t1) = mean_over(&e, (9.5, 10.5));
        let off = ((e1 - e0) - (t1 - t0)).norm();
        assert!(
            off < 0.15 * (t1 - t0).norm() + 0.01,
            "{seed}: the descent {:.1} mm off",
            off * 1e3
        );
        let worst = e
            .iter()
            .map(|(h, t)| (h.position - t).norm())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{seed}: {:.1} mm off at worst", worst * 1e3);
    }
}
