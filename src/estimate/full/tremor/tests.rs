use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use super::*;
use crate::estimate::evaluation::accuracy::sessions;
use crate::estimate::full::test_streams::{estimate_session, mean_over};
use crate::estimate::{Estimator, FullEstimator, FullOptions, HandEstimate};
use crate::glove::SensorProfile;
use crate::glove::synthetic::{SyntheticOptions, Tremor, generate, generate_shaking};

const RATE: f64 = 200.0;

/// A datasheet part's rest thresholds, and gravity.
fn rest() -> RestReference {
    RestReference {
        accel: 0.04,
        rate: 0.01,
        gravity: crate::glove::G,
        velocity_sigma: 0.0,
    }
}

/// Minimum-jerk displacement share, velocity share (1/s) and acceleration share (1/s²) at
/// `t` of a motion lasting `duration` from `start`.
fn min_jerk(t: f64, start: f64, duration: f64) -> (f64, f64, f64) {
    let u = ((t - start) / duration).clamp(0.0, 1.0);
    if u <= 0.0 || u >= 1.0 {
        return (u, 0.0, 0.0);
    }
    let s = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
    let ds = (30.0 * u * u - 60.0 * u.powi(3) + 30.0 * u.powi(4)) / duration;
    let dds = (60.0 * u - 180.0 * u * u + 120.0 * u.powi(3)) / (duration * duration);
    (s, ds, dds)
}

/// A hand along x: `(velocity, acceleration)` of a sinusoidal shake of `amplitude` m at `hz`
/// eased in over its first half second, as a tremor sets in, and of a 30 cm reach starting
/// at `reach_at` and lasting 1 s (none if `None`).
fn hand(t: f64, amplitude: f64, hz: f64, reach_at: Option<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let w = 2.0 * PI * hz;
    let (r, dr, ddr) = min_jerk(t, 0.0, 0.5);
    let (sin, cos) = (w * t).sin_cos();
    // x = A r sin(ωt) and its derivatives.
    let v = amplitude * (dr * sin + r * w * cos);
    let a = amplitude * (ddr * sin + 2.0 * dr * w * cos - r * w * w * sin);
    let (_, dm, ddm) = reach_at.map_or((0.0, 0.0, 0.0), |s| min_jerk(t, s, 1.0));
    (
        Vector3::new(v + 0.3 * dm, 0.0, 0.0),
        Vector3::new(a + 0.3 * ddm, 0.0, 0.0),
    )
}

/// Runs the detector over `seconds` of `hand_at` (velocity and acceleration at a time), with
/// `error` added to the velocity it is given; calls `each` with the time, the step, the
/// velocity it left and the detector.
fn run(
    seconds: f64,
    hand_at: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
    error: Vector3<f64>,
    each: impl FnMut(f64, &HoldStep, &Vector3<f64>, &TremorRests),
) {
    run_with(&rest(), seconds, hand_at, error, each);
}

/// [`run`] with the rest detector's reference `reference`.
fn run_with(
    reference: &RestReference,
    seconds: f64,
    hand_at: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
    error: Vector3<f64>,
    mut each: impl FnMut(f64, &HoldStep, &Vector3<f64>, &TremorRests),
) {
    let mut rests = TremorRests::new(RATE);
    let dt = 1.0 / RATE;
    for i in 0..(seconds * RATE) as usize {
        let t = i as f64 * dt;
        let (v, a) = hand_at(t);
        let mut velocity = v + error - rests.correction;
        let step = rests.update(
            (t, dt),
            &a,
            &UnitQuaternion::identity(),
            &mut velocity,
            reference,
        );
        each(t, &step, &velocity, &rests);
    }
}

#[test]
fn the_tremor_band_tells_a_shaking_hand_from_a_reaching_one() {
    let mut reaching = 0.0f64;
    run(
        3.0,
        |t| hand(t, 0.0, 5.0, Some(0.5)),
        Vector3::zeros(),
        |_, s, _, r| {
            reaching = reaching.max(r.band_power.sqrt());
            assert!(!s.holding);
        },
    );
    let mut shaking = 0.0f64;
    run(
        3.0,
        |t| hand(t, 0.005, 5.0, None),
        Vector3::zeros(),
        |t, _, _, r| {
            if t > 2.0 {
                shaking = shaking.max(r.band_power.sqrt());
            }
        },
    );
    assert!(
        reaching < 0.5 * TREMOR_RMS,
        "a reach reads {reaching:.2} m/s²"
    );
    assert!(
        shaking > 2.0 * TREMOR_RMS,
        "a 5 mm, 5 Hz shake reads {shaking:.2} m/s²"
    );
}

#[test]
fn a_still_hand_without_a_tremor_never_holds() {
    run(
        5.0,
        |_| (Vector3::zeros(), Vector3::zeros()),
        Vector3::new(0.03, 0.0, 0.0),
        |_, s, _, _| {
            assert!(!s.holding);
        },
    );
}

#[test]
fn a_shaking_hand_holds_and_loses_its_velocity_error_not_its_shake() {
    let error = Vector3::new(0.03, -0.02, 0.01);
    let (mut found, mut left, mut peak) = (None, Vec::new(), 0.0f64);
    run(
        4.0,
        |t| hand(t, 0.01, 8.0, None),
        error,
        |t, s, v, _| {
            if s.holding {
                found.get_or_insert(t);
            }
            if t > 3.5 {
                left.push(*v - hand(t, 0.01, 8.0, None).0);
                peak = peak.max(v.x.abs());
            }
        },
    );
    let found = found.expect("no hold");
    // Not before the low-pass has forgotten the start, nor long after.
    assert!(found > HOLD_S && found < 1.6, "held from {found:.2} s");
    let mean = left.iter().sum::<Vector3<f64>>() / left.len() as f64;
    assert!(mean.norm() < 0.003, "velocity error left {mean:?}");
    // The shake's own velocity, 0.5 m/s, passes: the next motion starts from it.
    assert!(peak > 0.45, "shake velocity {peak:.2} m/s");
}

#[test]
fn a_hold_ends_soon_after_the_hand_moves_on_and_keeps_none_of_its_motion() {
    let error = Vector3::new(0.02, 0.0, 0.0);
    let (mut ended, mut after) = (None, None);
    run(
        5.0,
        |t| hand(t, 0.01, 8.0, Some(3.0)),
        error,
        |t, s, _, r| {
            if s.ended.is_some() {
                ended.get_or_insert(t);
                after.get_or_insert(r.correction);
            }
        },
    );
    let ended = ended.expect("the hold never ended");
    assert!((3.0..3.6).contains(&ended), "ended at {ended:.2} s");
    // What it takes off the velocity after is the error it found, not the reach's start.
    let kept = after.unwrap_or_default();
    assert!(
        (kept - error).norm() < 0.005,
        "kept {kept:?} of an error {error:?}"
    );
}

/// The estimates of `motion` read through the datasheet glove with `tremor` from 3 s on.
fn estimates(
    tremor: &Tremor,
    seed: u64,
    options: FullOptions,
) -> Vec<(HandEstimate, Vector3<f64>)> {
    let profile = SensorProfile::imu6_datasheet();
    let motion = sessions()
        .into_iter()
        .find(|m| m.name == "reach-20cm")
        .expect("the evaluation set has reach-20cm");
    let synthetic = SyntheticOptions {
        seed,
        ..SyntheticOptions::default()
    };
    let session = generate_shaking(&motion, tremor, 3.0, &profile, synthetic);
    estimate_session(&session, options)
}

#[test]
fn under_a_tremor_each_pause_holds_and_the_reach_is_measured() {
    // reach-20cm: rest to 3 s, 20 cm out in 1.2 s, 2 s pause, back in 1.2 s, 2 s pause.
    let options = FullOptions::for_profile(&SensorProfile::imu6_datasheet());
    for (name, tremor) in [
        ("essential", Tremor::ESSENTIAL),
        ("parkinsonian", Tremor::PARKINSONIAN),
    ] {
        for seed in 0..3 {
            let e = estimates(&tremor, seed, options);
            assert!(e.iter().all(|(h, _)| h.position_reliable), "{name} {seed}");
            // A hold is no rest to the estimate's consumers, but its onset corrects as a
            // rest's does, and says so.
            let holds = |a: f64, b: f64| {
                e.iter()
                    .filter(|(h, _)| h.t >= a && h.t < b && h.zupt)
                    .count()
            };
            assert_eq!(holds(3.3, 4.2), 0, "{name} {seed}: held mid-reach");
            let (out, back) = (holds(4.2, 6.4), holds(7.4, 9.4));
            assert!(
                out >= 1 && back >= 1,
                "{name} {seed}: {out} and {back} holds in the pauses"
            );
            // Over the reach, the estimate's displacement against the hand's: within 15 %
            // and 1 cm (mean positions, so that the shake averages out).
            let (e0, t0) = mean_over(&e, (2.5, 3.0));
            let (e1, t1) = mean_over(&e, (5.6, 6.2));
            let off = ((e1 - e0) - (t1 - t0)).norm();
            assert!(
                off < 0.15 * 0.2 + 0.01,
                "{name} {seed}: reach {:.1} mm off",
                off * 1e3
            );
        }
    }
}

#[test]
fn without_a_tremor_the_estimate_is_the_one_without_tremor_rests() {
    // A glove too slow to see a tremor has none; without one, every estimate of the
    // evaluation set is bit for bit that of an estimator that never looks for one.
    let profile = SensorProfile::imu6_datasheet();
    let options = FullOptions::for_profile(&profile);
    let blind = FullOptions {
        rate_hz: 0.0,
        ..options
    };
    for motion in sessions() {
        let session = generate(&motion, &profile, SyntheticOptions::default());
        let (mut a, mut b) = (FullEstimator::new(options), FullEstimator::new(blind));
        for s in &session.samples {
            assert_eq!(a.update(s), b.update(s), "{} at {:.3} s", motion.name, s.t);
        }
    }
}

#[test]
fn a_short_reach_coasting_under_a_tremor_holds_only_once_it_stops() {
    // 15 cm in 2 s as the tremor sets in (a 1.5 cm, 5 Hz shake): as it slows, the low-passed
    // acceleration reads calm while the hand still moves (without the speed test a hold began
    // at 1.89 s, 0.3 s before the reach's end).
    let (start, length, span) = (0.2, 0.15, 2.0);
    let reach = |t: f64| {
        let (_, dm, ddm) = min_jerk(t, start, span);
        let (v, a) = hand(t, 0.015, 5.0, None);
        (
            v + Vector3::x() * (length * dm),
            a + Vector3::x() * (length * ddm),
        )
    };
    let (mut early, mut found) = (None, None);
    run(6.0, reach, Vector3::zeros(), |t, s, _, _| {
        let speed = length * min_jerk(t, start, span).1;
        if s.holding {
            found.get_or_insert(t);
            if speed > 0.05 {
                early.get_or_insert((t, speed));
            }
        }
    });
    assert_eq!(early, None, "held while the hand still moved (t, m/s)");
    let found = found.expect("no hold after the reach");
    assert!(
        found > start + span && found < 4.0,
        "held from {found:.2} s"
    );
}

#[test]
fn a_velocity_within_the_estimators_own_uncertainty_is_drift_not_a_coasting_hand() {
    // An estimate that ran off at 0.3 m/s under a 1 cm, 8 Hz tremor, while the hand makes a
    // 2 cm correction there and back every 1.2 s: no calm lasts the second that a coasting
    // hand's does, so a velocity taken for the hand's is never corrected (in a campaign trial
    // the estimate ran off 11 m this way). Known to be 0.5 m/s uncertain, it is drift.
    let corrections = |t: f64| {
        let (v, a) = hand(t, 0.01, 8.0, None);
        let k = (t / 1.2).floor();
        let sign = if k as i64 % 2 == 0 { 1.0 } else { -1.0 };
        let (_, dm, ddm) = min_jerk(t, k * 1.2, 0.5);
        (
            v + Vector3::y() * (sign * 0.02 * dm),
            a + Vector3::y() * (sign * 0.02 * ddm),
        )
    };
    let error = Vector3::new(0.3, 0.0, 0.0);
    let first_hold = |velocity_sigma: f64| {
        let reference = RestReference {
            velocity_sigma,
            ..rest()
        };
        let mut found = None;
        run_with(&reference, 8.0, corrections, error, |t, s, _, _| {
            if s.holding {
                found.get_or_insert(t);
            }
        });
        found
    };
    assert_eq!(first_hold(0.0), None, "a trusted 0.3 m/s coasts");
    let found = first_hold(0.5).expect("an uncertain 0.3 m/s never held");
    assert!(found < 4.0, "held from {found:.2} s");
}

#[test]
fn a_hold_that_ends_starts_the_error_model_afresh() {
    // reach-20cm under the essential tremor: the pause after the reach out holds, and the
    // hold took the drift before it, so the motion that follows is what the next rest
    // explains; the motion itself (for the in-motion tilt correction) goes on from the
    // tremor's onset.
    let profile = SensorProfile::imu6_datasheet();
    let motion = sessions()
        .into_iter()
        .find(|m| m.name == "reach-20cm")
        .expect("the evaluation set has reach-20cm");
    let session = generate_shaking(
        &motion,
        &Tremor::ESSENTIAL,
        3.0,
        &profile,
        SyntheticOptions::default(),
    );
    let mut e = FullEstimator::new(FullOptions::for_profile(&profile));
    let mut restarts = Vec::new();
    for s in &session.samples {
        let before = e.error_since;
        e.update(s);
        if e.error_since != before && e.error_since > e.moving_since {
            assert_eq!(e.error_since, s.t, "restarted at another time");
            restarts.push(s.t);
        }
    }
    assert!(
        restarts.iter().any(|&t| (4.2..7.6).contains(&t)),
        "the error model never restarted after the first pause: {restarts:?}"
    );
    assert!(
        e.moving_since < 3.5,
        "the motion restarted at {:.2} s",
        e.moving_since
    );
}
