use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::glove::synthetic::{InjectedErrors, SyntheticOptions, SyntheticSession, generate};
use crate::glove::{ProcedureOptions, six_face_motion};

fn procedure(profile: &SensorProfile, seed: u64, o: ProcedureOptions) -> SyntheticSession {
    let options = SyntheticOptions {
        seed,
        noise: true,
        quantise: true,
    };
    generate(&six_face_motion(o), profile, options)
}

fn off_diagonal(m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| if r == c { 0.0 } else { m[(r, c)] })
}

/// Offsets and scales within 10 % of their size (vector norms over the three axes).
fn assert_offsets_and_scales(fit: &CalibrationFit, e: &InjectedErrors, seed: u64) {
    let c = &fit.calibration;
    let accel_offset = c.accel.offset() - e.accel_bias;
    assert!(
        accel_offset.norm() <= 0.1 * e.accel_bias.norm(),
        "seed {seed}: accel offset {:?} vs {:?}",
        c.accel.offset(),
        e.accel_bias
    );
    let a = c.accel.matrix().try_inverse().unwrap();
    let scale_err = a.diagonal() - e.accel_scale;
    let scale_size = (e.accel_scale - Vector3::repeat(1.0)).norm();
    assert!(
        scale_err.norm() <= 0.1 * scale_size,
        "seed {seed}: accel scale {:?} vs {:?}",
        a.diagonal(),
        e.accel_scale
    );
}

#[test]
fn recovers_the_injected_errors_of_datasheet_gloves() {
    let profile = SensorProfile::imu6_datasheet();
    for seed in 0..6 {
        let s = procedure(&profile, seed, ProcedureOptions::default());
        let fit = fit(&s.samples, &profile).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let e = &s.errors;
        assert_offsets_and_scales(&fit, e, seed);
        // Gyro offset: the turn-on offset plus the warm-up reached by the middle of the
        // procedure (~20 s of a 60 s time constant).
        let expected = e.gyro_bias + e.gyro_warmup * (1.0 - (-20.0f64 / 60.0).exp());
        let c = &fit.calibration;
        assert!(
            (c.gyro.offset() - expected).norm() <= 0.1 * e.gyro_bias.norm(),
            "seed {seed}: gyro offset {:?} vs {expected:?}",
            c.gyro.offset()
        );
        let g = c.gyro.matrix().try_inverse().unwrap();
        let scale_size = (e.gyro_scale - Vector3::repeat(1.0)).norm();
        assert!(
            (g.diagonal() - e.gyro_scale).norm() <= 0.1 * scale_size,
            "seed {seed}: gyro scale {:?} vs {:?}",
            g.diagonal(),
            e.gyro_scale
        );
        // Cross-axis, on square faces: within 10 % too.
        for (name, fitted, truth) in [
            ("accel", c.accel.matrix(), e.accel_matrix()),
            ("gyro", c.gyro.matrix(), e.gyro_matrix()),
        ] {
            let fitted = fitted.try_inverse().unwrap();
            let err = off_diagonal(&(fitted - truth)).norm();
            assert!(
                err <= 0.1 * off_diagonal(&truth).norm(),
                "seed {seed}: {name} cross-axis off by {err}"
            );
        }
        assert!(fit.turn_error_after_deg < 0.1 * fit.turn_error_before_deg.max(0.05));
        assert!(fit.accel_residual_mg < 1.0, "{}", fit.accel_residual_mg);
    }
}

#[test]
fn faces_a_degree_off_square_keep_offsets_and_scales() {
    let profile = SensorProfile::imu6_datasheet();
    let o = ProcedureOptions {
        face_tilt_deg: 1.0,
        ..ProcedureOptions::default()
    };
    for seed in 0..4 {
        let s = procedure(&profile, seed, o);
        let fit = fit(&s.samples, &profile).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_offsets_and_scales(&fit, &s.errors, seed);
    }
}

#[test]
fn missing_faces_are_named_with_every_hold_found() {
    let profile = SensorProfile::imu6_datasheet();
    let mut motion = six_face_motion(ProcedureOptions::default());
    // Start, rest, then +y and +x only.
    motion.keyframes.truncate(6);
    let s = generate(&motion, &profile, SyntheticOptions::default());
    match fit(&s.samples, &profile) {
        Err(FitError::MissingFaces { missing, holds }) => {
            assert_eq!(missing, vec![Face::MinusX, Face::MinusY, Face::MinusZ]);
            let faces: Vec<Face> = holds.iter().map(|h| h.face).collect();
            assert_eq!(faces, vec![Face::PlusZ, Face::PlusY, Face::PlusX]);
        }
        other => panic!("{other:?}"),
    }
}

/// The procedure with its start rest held 15° off the `+z` face for 8 s (a glove held in the
/// hand, not set down), longer than any face hold.
fn tilted_start() -> crate::glove::synthetic::HandMotion {
    let mut motion = six_face_motion(ProcedureOptions {
        start_rest_s: 8.0,
        ..ProcedureOptions::default()
    });
    for k in &mut motion.keyframes[..2] {
        k.pitch_deg = 15.0;
    }
    motion
}

#[test]
fn the_squarest_hold_on_a_face_is_used_not_the_longest() {
    let profile = SensorProfile::imu6_datasheet();
    let s = generate(&tilted_start(), &profile, SyntheticOptions::default());
    let fit = fit(&s.samples, &profile).unwrap_or_else(|e| panic!("{e}"));
    let on_z: Vec<&Hold> = fit.holds.iter().filter(|h| h.face == Face::PlusZ).collect();
    assert_eq!(on_z.len(), 2, "{on_z:?}");
    // The tilted start rest is the longer, and is not used.
    assert!(on_z[0].end - on_z[0].start > on_z[1].end - on_z[1].start);
    assert!((on_z[0].off_face_deg - 15.0).abs() < 1.5, "{on_z:?}");
    assert_eq!(on_z[0].problem, Some(HoldProblem::Repeated));
    assert_eq!(on_z[1].problem, None);
    assert_offsets_and_scales(&fit, &s.errors, 0);
}

#[test]
fn a_refused_fit_lists_its_holds_and_names_the_one_that_broke_it() {
    let profile = SensorProfile::imu6_datasheet();
    let mut motion = tilted_start();
    // Without the final +z hold, the tilted start rest is the only one on +z.
    motion.keyframes.truncate(motion.keyframes.len() - 2);
    let s = generate(&motion, &profile, SyntheticOptions::default());
    let err = fit(&s.samples, &profile).unwrap_err();
    let text = err.to_string();
    let FitError::Implausible { holds, suspect, .. } = err else {
        panic!("{text}");
    };
    let suspect = &holds[suspect.unwrap()];
    assert_eq!(suspect.face, Face::PlusZ);
    assert!(suspect.start < 1.0, "{suspect:?}");
    assert_eq!(holds.len(), 6, "{holds:?}");
    assert!(
        text.contains("least square on its face") && text.contains("on +z"),
        "{text}"
    );
}

#[test]
fn a_short_or_drifting_hold_is_reported_and_not_used() {
    let profile = SensorProfile::imu6_datasheet();
    let mut motion = six_face_motion(ProcedureOptions::default());
    // The −z hold (keyframes 6 → 7) tilts slowly by 1° instead of resting.
    motion.keyframes[7].pitch_deg += 1.0;
    // The −y hold lasts 1 s.
    let cut = motion.keyframes[9].t - motion.keyframes[8].t - 1.0;
    for k in &mut motion.keyframes[9..] {
        k.t -= cut;
    }
    let s = generate(&motion, &profile, SyntheticOptions::default());
    let err = fit(&s.samples, &profile).unwrap_err();
    let FitError::MissingFaces { missing, holds } = err else {
        panic!("{err}");
    };
    assert_eq!(missing, vec![Face::MinusY, Face::MinusZ]);
    let problem = |f: Face| holds.iter().find(|h| h.face == f).and_then(|h| h.problem);
    assert_eq!(problem(Face::MinusY), Some(HoldProblem::TooShort));
    assert!(
        matches!(problem(Face::MinusZ), Some(HoldProblem::Moved(d)) if d > 0.5),
        "{holds:?}"
    );
}

#[test]
fn a_glove_with_one_gyro_gets_its_accelerometer_and_gyro_offset_only() {
    let profile = SensorProfile::seed2010();
    let s = procedure(&profile, 3, ProcedureOptions::default());
    let fit = fit(&s.samples, &profile).unwrap();
    assert!(!fit.gyro_matrix_fitted);
    assert_eq!(fit.calibration.gyro.matrix(), Matrix3::identity());
    assert!(fit.accel_residual_mg < 20.0, "{}", fit.accel_residual_mg);
}
