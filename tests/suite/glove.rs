//! Estimators against synthetic gloves with known truth: the accuracy the issue asks for, the
//! 2010 algorithm's known weaknesses, bias at rest, gaps.

use glovetwin::estimate::evaluation::accuracy::{Mode, run_estimator, score, sessions};
use glovetwin::estimate::{Estimator, EstimatorKind, FullEstimator, FullOptions, HandEstimate};
use glovetwin::glove::SensorProfile;
use glovetwin::glove::synthetic::{
    HandKeyframe, HandMotion, SyntheticOptions, SyntheticSession, generate,
};

fn session(name: &str) -> HandMotion {
    sessions()
        .into_iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no session {name}"))
}

fn kf(t: f64, p: [f64; 3], yaw: f64, pitch: f64) -> HandKeyframe {
    HandKeyframe {
        t,
        position: p,
        yaw_deg: yaw,
        pitch_deg: pitch,
        roll_deg: 0.0,
        grip: 0.0,
        clutch: false,
        label: "hold".into(),
        overlay: Default::default(),
    }
}

fn run(kind: EstimatorKind, s: &SyntheticSession) -> Vec<HandEstimate> {
    run_estimator(s, kind, Mode::Live)
}

#[test]
fn noise_free_full_tracks_orientation_within_tenths_of_a_degree_and_reaches_to_a_millimetre() {
    let profile = SensorProfile::imu6();
    for name in [
        "reach-10cm",
        "reach-20cm",
        "reach-30cm",
        "reach-diagonal",
        "wrist-turns",
        "tilt-10deg",
        "tilt-20deg",
        "tilt-30deg",
    ] {
        let motion = session(name);
        let s = generate(
            &motion,
            &profile,
            SyntheticOptions {
                seed: 0,
                noise: false,
                quantise: false,
            },
        );
        let e = run(EstimatorKind::Full, &s);
        let sc = score(&motion, &s, &e, "full", Mode::Live);
        // Reported: VQF's, whose 3 s force filter a reach's acceleration pulls a little (0.35°
        // at most, on the 30 cm reach; on real data it is what holds the tilt: 0.73° RMS on
        // BROAD, against 3.0° for the filter this test held to 0.1°)…
        assert!(
            sc.orientation_max_deg < 0.5,
            "{name}: orientation max {:.3}°",
            sc.orientation_max_deg
        );
        // …and the orientation position is integrated with, strapdown within a motion.
        let mut full = FullEstimator::new(FullOptions::for_profile(&profile));
        let nav_max = s
            .samples
            .iter()
            .zip(&s.truth)
            .map(|(sample, truth)| {
                full.update(sample);
                full.nav_orientation()
                    .angle_to(&truth.orientation)
                    .to_degrees()
            })
            .fold(0.0, f64::max);
        assert!(
            nav_max < 0.1,
            "{name}: navigation orientation max {nav_max:.3}°"
        );
        assert!(
            sc.endpoint_max_cm < 0.1,
            "{name}: endpoint max {:.3} cm",
            sc.endpoint_max_cm
        );
    }
}

#[test]
fn full_meets_its_aims_with_a_modern_imus_noise() {
    let profile = SensorProfile::imu6();
    let mut reach_max: f64 = 0.0;
    let mut ori_sq = 0.0;
    let names = [
        "reach-10cm",
        "reach-20cm",
        "reach-30cm",
        "reach-diagonal",
        "wrist-turns",
        "tilt-20deg",
    ];
    for (i, name) in names.iter().enumerate() {
        let motion = session(name);
        let s = generate(
            &motion,
            &profile,
            SyntheticOptions {
                seed: 40 + i as u64,
                ..Default::default()
            },
        );
        let sc = score(
            &motion,
            &s,
            &run(EstimatorKind::Full, &s),
            "full",
            Mode::Live,
        );
        if name.starts_with("reach") {
            reach_max = reach_max.max(sc.endpoint_max_cm);
        }
        ori_sq += sc.orientation_rms_deg.powi(2);
    }
    let ori_rms = (ori_sq / names.len() as f64).sqrt();
    assert!(ori_rms < 1.0, "orientation RMS {ori_rms:.2}°");
    assert!(
        reach_max < 1.0,
        "reach endpoint error up to {reach_max:.2} cm"
    );
}

#[test]
fn at_rest_with_bias_full_holds_orientation_and_zupt_holds_position() {
    let motion = session("rest-60s");
    let profile = SensorProfile::imu6();
    let s = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 5,
            ..Default::default()
        },
    );
    let e = run(EstimatorKind::Full, &s);
    let sc = score(&motion, &s, &e, "full", Mode::Live);
    // 0.5°/s turn-on bias per axis: integrated blindly it would be 30° after a minute.
    assert!(
        sc.orientation_max_deg < 0.3,
        "orientation drifted {:.2}°",
        sc.orientation_max_deg
    );
    assert!(
        sc.final_error_cm < 0.1,
        "position drifted {:.3} cm at rest",
        sc.final_error_cm
    );
    assert!(
        e.iter().rev().take(100).all(|x| x.still),
        "the hand at rest must read still"
    );
}

#[test]
fn seed_is_planar_blind_to_motion_before_the_first_turn_and_leaks_gravity_under_tilt() {
    let profile = SensorProfile::imu6();
    // Planar: a tilt is invisible to a yaw-only estimator.
    let tilt = session("tilt-20deg");
    let s = generate(
        &tilt,
        &profile,
        SyntheticOptions {
            seed: 1,
            ..Default::default()
        },
    );
    let seed = score(&tilt, &s, &run(EstimatorKind::Seed, &s), "seed", Mode::Live);
    let full = score(&tilt, &s, &run(EstimatorKind::Full, &s), "full", Mode::Live);
    assert!(
        seed.orientation_max_deg > 18.0,
        "seed saw the tilt: max error {:.1}°",
        seed.orientation_max_deg
    );
    assert!(full.orientation_max_deg < 1.0);
    // The printed code's zero projection matrix: a reach before any turn does not register.
    let reach = session("reach-20cm");
    let s = generate(
        &reach,
        &profile,
        SyntheticOptions {
            seed: 2,
            ..Default::default()
        },
    );
    let seed = score(
        &reach,
        &s,
        &run(EstimatorKind::Seed, &s),
        "seed",
        Mode::Live,
    );
    assert!(
        seed.endpoint_max_cm > 19.0,
        "seed followed the reach: {:.1} cm",
        seed.endpoint_max_cm
    );
    // Gravity leak: after a turn, holding the hand tilted by 10° for 3 s runs the 2010 position
    // away (g·sin 10° = 1.7 m/s² passes its accelerometer windows), while full stays put.
    let motion = HandMotion {
        name: "turn-then-tilt".into(),
        keyframes: vec![
            kf(0.0, [0.0; 3], 0.0, 0.0),
            kf(3.0, [0.0; 3], 0.0, 0.0),
            kf(4.0, [0.0; 3], 45.0, 0.0),
            kf(5.0, [0.0; 3], 45.0, 10.0),
            kf(8.0, [0.0; 3], 45.0, 10.0),
        ],
    };
    let s = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 3,
            ..Default::default()
        },
    );
    let seed = score(
        &motion,
        &s,
        &run(EstimatorKind::Seed, &s),
        "seed",
        Mode::Live,
    );
    let full = score(
        &motion,
        &s,
        &run(EstimatorKind::Full, &s),
        "full",
        Mode::Live,
    );
    assert!(
        seed.final_error_cm > 20.0,
        "seed held still under tilt: {:.1} cm",
        seed.final_error_cm
    );
    assert!(
        full.final_error_cm < 1.0,
        "full drifted {:.2} cm",
        full.final_error_cm
    );
}

#[test]
fn a_gap_in_the_stream_freezes_integration_instead_of_integrating_garbage() {
    let profile = SensorProfile::imu6();
    let motion = HandMotion {
        name: "rest".into(),
        keyframes: vec![kf(0.0, [0.0; 3], 0.0, 0.0), kf(10.0, [0.0; 3], 0.0, 0.0)],
    };
    let s = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 4,
            ..Default::default()
        },
    );
    let mut e = FullEstimator::new(FullOptions::for_profile(&profile));
    let mut last = None;
    for (i, sample) in s.samples.iter().enumerate() {
        // Two seconds missing, and a sample whose clock jumped back.
        if (800..1200).contains(&i) {
            continue;
        }
        let mut sample = sample.clone();
        if i == 1500 {
            sample.t -= 5.0;
        }
        last = Some(e.update(&sample));
    }
    let last = last.unwrap_or_else(|| panic!("no estimate"));
    assert!(
        last.position.norm() < 1e-3,
        "moved {:.4} m across a gap",
        last.position.norm()
    );
    assert!(last.position.iter().all(|v| v.is_finite()));
}

#[test]
fn sessions_are_deterministic_per_seed() {
    let motion = session("reach-diagonal");
    let p = SensorProfile::seed2010();
    let a = generate(
        &motion,
        &p,
        SyntheticOptions {
            seed: 9,
            ..Default::default()
        },
    );
    let b = generate(
        &motion,
        &p,
        SyntheticOptions {
            seed: 9,
            ..Default::default()
        },
    );
    let ea = run(EstimatorKind::Full, &a);
    let eb = run(EstimatorKind::Full, &b);
    assert_eq!(ea, eb);
    let mut full = EstimatorKind::Seed.build(&p);
    let first: Vec<_> = a.samples.iter().map(|s| full.update(s)).collect();
    assert!(
        first
            .iter()
            .all(|e| e.position.iter().all(|v| v.is_finite()))
    );
}

/// A generated session with errors a datasheet allows added on top: accelerometer scale
/// +1 % on x, a +20 mg offset on y, a gyro bias of 0.3 °/s on z.
fn with_datasheet_errors(mut s: SyntheticSession) -> SyntheticSession {
    let g = glovetwin::glove::G;
    for sample in &mut s.samples {
        sample.accel.x *= 1.01;
        sample.accel.y += 0.020 * g;
        sample.gyro.z += 0.3f64.to_radians();
    }
    s
}

#[test]
fn zero_velocity_corrections_are_spread_never_a_step() {
    let profile = SensorProfile::imu6();
    let motion = session("motion-60s");
    let s = with_datasheet_errors(generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 7,
            ..Default::default()
        },
    ));
    let e = run(EstimatorKind::Full, &s);
    // Per sample: how far the estimate moved beyond what the hand truly moved.
    let mut worst: f64 = 0.0;
    for k in 1..e.len() {
        let moved = e[k].position - e[k - 1].position;
        let truly = s.truth[k].position - s.truth[k - 1].position;
        worst = worst.max((moved - truly).norm());
    }
    // What the corrections did: the error just before each rest against 0.6 s into it.
    let mut largest_fix: f64 = 0.0;
    let n = (0.6 * profile.rate_hz) as usize;
    for k in (1..e.len().saturating_sub(n)).filter(|&k| e[k].zupt) {
        let before = (e[k - 1].position - s.truth[k - 1].position).norm();
        let after = (e[k + n].position - s.truth[k + n].position).norm();
        largest_fix = largest_fix.max(before - after);
    }
    eprintln!(
        "largest step beyond the hand's {:.2} cm; largest correction {:.1} cm",
        worst * 100.0,
        largest_fix * 100.0
    );
    assert!(
        largest_fix > 0.02,
        "corrections this small test nothing: {largest_fix:.3} m"
    );
    assert!(
        worst <= 0.01,
        "a sample stepped {:.2} cm beyond the hand",
        worst * 100.0
    );
}

#[test]
fn offline_removes_the_gravity_measured_at_rest() {
    // An accelerometer reading 0.5 % high everywhere, and a turn about the vertical that the
    // stream ends in: no rest closes it. Standard gravity would leave 0.049 m/s² upwards to
    // integrate, 22 cm over the 3 s.
    use glovetwin::glove::{G, GloveSample, Phase, RawSample};
    use nalgebra::Vector3;
    let rate = 200.0;
    let samples: Vec<GloveSample> = (0..800)
        .map(|k| {
            let t = k as f64 / rate;
            GloveSample {
                t,
                gyro: Vector3::new(0.0, 0.0, if t < 1.0 { 0.0 } else { 0.5 }),
                accel: Vector3::new(0.0, 0.0, G * 1.005),
                gyro_axes: [true; 3],
                flex: Vec::new(),
                raw: RawSample {
                    t,
                    clock_ms: None,
                    phase: Phase::Run,
                    gyro: [0; 3],
                    accel: [0; 3],
                    flex: Vec::new(),
                },
            }
        })
        .collect();
    let options = FullOptions::for_profile(&SensorProfile::imu6());
    let out = glovetwin::estimate::estimate_offline(&samples, options);
    let end = out.last().unwrap();
    assert!(!end.still, "the stream must end moving");
    assert!(
        end.position.norm() < 0.005,
        "offline ended {:.1} cm off",
        end.position.norm() * 100.0
    );
}

#[test]
fn a_rest_is_found_within_a_second_where_gravity_reads_off_its_first_value() {
    // 3 % scale error on x: tilted 30°, the hand reads gravity 0.07 m/s² off the 1 g it read
    // at the start — more than the 0.042 that once kept stillness from ever coming back.
    let profile = SensorProfile::imu6();
    let motion = session("tilt-30deg");
    let mut s = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 3,
            ..Default::default()
        },
    );
    for sample in &mut s.samples {
        sample.accel.x *= 1.03;
    }
    let e = run(EstimatorKind::Full, &s);
    // Rests from the truth: no motion for at least 1.5 s after the start.
    let resting =
        |k: usize| s.truth[k].velocity.norm() < 1e-9 && s.truth[k].angular_velocity.norm() < 1e-9;
    let mut rests = Vec::new();
    let mut k = 0;
    while k < e.len() {
        if s.samples[k].t > s.motion_start && resting(k) {
            let start = k;
            while k < e.len() && resting(k) {
                k += 1;
            }
            if s.samples[k - 1].t - s.samples[start].t >= 1.5 {
                rests.push((start, k));
            }
        }
        k += 1;
    }
    assert!(rests.len() >= 3, "{rests:?}");
    for (start, end) in rests {
        let found = (start..end).find(|&i| e[i].still);
        let delay = found.map(|i| s.samples[i].t - s.samples[start].t);
        assert!(
            delay.is_some_and(|d| d <= 1.0),
            "rest at {:.2} s: found after {delay:?} s",
            s.samples[start].t
        );
        // And it holds: the position stops moving before the rest is over.
        let end_p = e[end - 1].position;
        let later = e[end - 1 - (0.2 * profile.rate_hz) as usize].position;
        assert!((end_p - later).norm() < 0.001, "drifting at rest");
    }
}

#[test]
fn the_estimators_own_uncertainty_covers_its_error_and_grows_only_in_motion() {
    let profile = SensorProfile::imu6_datasheet();
    let (mut covered, mut heading_covered, mut n) = (0usize, 0usize, 0usize);
    let (mut sigmas, mut errors) = (Vec::new(), Vec::new());
    for (i, name) in [
        "reach-turn-tilt",
        "pick-place",
        "shake-reach",
        "motion-60s",
        "motion-holds-60s",
        "wrist-turns",
    ]
    .into_iter()
    .enumerate()
    {
        let motion = session(name);
        let options = SyntheticOptions {
            seed: 20 + i as u64,
            ..Default::default()
        };
        let s = generate(&motion, &profile, options);
        let e = run(EstimatorKind::Full, &s);
        let mut last_sigma = 0.0f64;
        for (k, (est, truth)) in e.iter().zip(&s.truth).enumerate() {
            if !est.calibrated {
                continue;
            }
            let sigma = est.position_sigma.expect("full reports its position σ");
            let heading = est.heading_sigma.expect("full reports its heading σ");
            // 3σ, plus the 5 mm a correction may still be spreading.
            covered += usize::from((est.position - truth.position).norm() <= 3.0 * sigma + 0.005);
            let yaw = |q: &nalgebra::UnitQuaternion<f64>| q.euler_angles().2;
            let d = yaw(&est.orientation) - yaw(&truth.orientation);
            let yaw_err =
                (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            let yaw_err = yaw_err.abs();
            heading_covered += usize::from(yaw_err <= 3.0 * heading + 0.2f64.to_radians());
            n += 1;
            sigmas.push((sigma, heading));
            errors.push(((est.position - truth.position).norm(), yaw_err));
            // At rest only the heading's share may grow (it swings the displacement so far):
            // σ² = rests² + motion² + (|p| σ_heading)², and the first two stay.
            let heading_share = est.position.norm() * heading;
            if k > 0 && e[k - 1].still && est.still && !est.zupt {
                assert!(
                    sigma <= last_sigma.hypot(heading_share) + 1e-9,
                    "{name}: σ grew at rest at {} s",
                    est.t
                );
            }
            last_sigma = sigma;
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let sigma_p = median(sigmas.iter().map(|s| s.0).collect());
    let sigma_h = median(sigmas.iter().map(|s| s.1.to_degrees()).collect());
    let error_p = median(errors.iter().map(|e| e.0).collect());
    let error_h = median(errors.iter().map(|e| e.1.to_degrees()).collect());
    println!(
        "median position σ {:.2} cm (error {:.2} cm), heading σ {sigma_h:.2}° (error {error_h:.2}°)",
        sigma_p * 100.0,
        error_p * 100.0
    );
    // Informative, not vacuous: a few times the typical error, not a blanket.
    assert!(
        sigma_p < 5.0 * error_p.max(0.002),
        "median σ {sigma_p} m for a median error of {error_p} m"
    );
    assert!(
        sigma_h < 5.0 * error_h.max(0.1),
        "median heading σ {sigma_h}° for a median error of {error_h}°"
    );
    let share = covered as f64 / n as f64;
    let heading_share = heading_covered as f64 / n as f64;
    println!(
        "position within 3σ: {:.1} %, heading: {:.1} %",
        share * 100.0,
        heading_share * 100.0
    );
    assert!(
        share >= 0.95,
        "position error within 3σ in {:.1} % of samples",
        share * 100.0
    );
    assert!(
        heading_share >= 0.95,
        "heading within 3σ in {:.1} %",
        heading_share * 100.0
    );
}

#[test]
fn the_accelerometer_offset_is_learnt_from_the_rests_after_turns() {
    // A datasheet part's offset (up to 20 mg per axis) is invisible at the first rest — its
    // horizontal part just tilts the start frame — but each rest after a turn reads it from
    // another side. After a minute of mixed motion the learnt horizontal offset must be nearer
    // the injected one than zero is (what not learning leaves), in most seeds and in sum. The
    // vertical part is not asked for: gravity's magnitude at the first rest absorbs it, and the
    // tilts of the session (≤ 25°) barely turn it sideways. What is left (about 10 mg) is the
    // scale and cross-axis errors, which leak gravity the same way as the hand turns.
    let profile = SensorProfile::imu6_datasheet();
    let motion = session("motion-60s");
    let (mut closer, mut left_sum, mut injected_sum) = (0, 0.0, 0.0);
    for seed in 1..=8u64 {
        let options = SyntheticOptions {
            seed,
            ..Default::default()
        };
        let s = generate(&motion, &profile, options);
        let mut full = FullEstimator::new(FullOptions::for_profile(&s.profile));
        for sample in &s.samples {
            full.update(sample);
        }
        let horizontal = |v: nalgebra::Vector3<f64>| v.xy().norm() / 9.81e-3;
        let (learnt, injected) = (full.accel_offset(), s.errors.accel_bias);
        let left = horizontal(learnt - injected);
        println!(
            "seed {seed}: horizontal offset injected {:.1} mg, learnt {:.1} mg, {left:.1} mg left",
            horizontal(injected),
            horizontal(learnt),
        );
        closer += usize::from(left < horizontal(injected));
        left_sum += left;
        injected_sum += horizontal(injected);
    }
    assert!(closer >= 6, "nearer than zero in {closer} of 8 seeds");
    assert!(
        left_sum < 0.7 * injected_sum,
        "{left_sum:.1} mg left of {injected_sum:.1} mg injected, summed over seeds"
    );
}

/// The 2010 board on the task its report set (a 25 cm reach, a 60° turn, a 12 cm lift with an
/// 8° tilt its yaw-only gyro cannot see), over several gloves.
fn the_2010_task(seed: u64) -> (HandMotion, SyntheticSession) {
    let motion = session("reach-turn-lift");
    let s = generate(
        &motion,
        &SensorProfile::seed2010(),
        SyntheticOptions {
            seed,
            noise: true,
            quantise: true,
        },
    );
    (motion, s)
}

#[test]
fn the_2010_board_ends_its_task_within_issue_12s_bounds_live_and_offline() {
    for seed in 1..=6 {
        let (_, s) = the_2010_task(seed);
        let truth = s.truth.last().unwrap().position;
        for (mode, bound) in [(Mode::Live, 0.10), (Mode::Offline, 0.05)] {
            let e = run_estimator(&s, EstimatorKind::Full, mode);
            let end = (e.last().unwrap().position - truth).norm();
            assert!(
                end <= bound,
                "seed {seed}, {mode:?}: ends {:.1} cm off (bound {:.0} cm)",
                end * 100.0,
                bound * 100.0
            );
        }
    }
}

#[test]
fn a_hand_that_seems_stopped_holds_the_live_estimate_before_the_window_confirms_it() {
    // After the lift the 8° tilt leaks 1.4 m/s² into the integration; the 2010 board's
    // stillness window is 0.67 s. From 0.2 s into the hold until the rest is found the shown
    // position must hold, though the integrated velocity runs on.
    for seed in 1..=6 {
        let (motion, s) = the_2010_task(seed);
        let hold_from = s.motion_start + motion.keyframes[motion.keyframes.len() - 2].t;
        let e = run_estimator(&s, EstimatorKind::Full, Mode::Live);
        let held: Vec<&HandEstimate> = e
            .iter()
            .skip_while(|e| e.t < hold_from + 0.25)
            .take_while(|e| !e.still)
            .collect();
        assert!(
            held.len() >= 3,
            "seed {seed}: the rest came too soon to test the hold"
        );
        let first = held[0].position;
        let moved = held
            .iter()
            .map(|e| (e.position - first).norm())
            .fold(0.0, f64::max);
        let fastest = held.iter().map(|e| e.velocity.norm()).fold(0.0, f64::max);
        assert!(
            moved <= 0.005,
            "seed {seed}: the shown position moved {:.1} cm while the hand held",
            moved * 100.0
        );
        assert!(
            fastest > 0.1,
            "seed {seed}: the integrated velocity ({fastest:.2} m/s) leaked too little to test the hold"
        );
    }
}

#[test]
fn an_mpu6050_lying_still_read_through_imu6_finds_its_rest_and_stays_put() {
    // The example firmware's part (5x imu6's accelerometer noise, up to 20 °/s of gyro offset)
    // read through the imu6 profile, as assets/firmware/glove_raw does: with thresholds from
    // the datasheet it never found a rest and a glove lying still drifted kilometres.
    let mpu = SensorProfile::by_name("mpu6050").unwrap();
    let motion = session("rest-60s");
    for seed in 1..=4 {
        let s = generate(
            &motion,
            &mpu,
            SyntheticOptions {
                seed,
                ..Default::default()
            },
        );
        let mut full = FullEstimator::new(FullOptions::for_profile(&SensorProfile::imu6()));
        let e: Vec<HandEstimate> = s.samples.iter().map(|x| full.update(x)).collect();
        let still = e.iter().filter(|x| x.still).count() as f64 / e.len() as f64;
        let drift = e.iter().map(|x| x.position.norm()).fold(0.0, f64::max);
        assert!(still > 0.95, "seed {seed}: still {:.1} %", still * 100.0);
        assert!(drift < 0.01, "seed {seed}: drifted {:.3} m", drift);
    }
}
