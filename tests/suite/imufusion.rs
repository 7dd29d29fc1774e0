//! `full`'s orientation against x-io Fusion (`imufusion`, an independent AHRS) on the same
//! streams: as shipped (datasheet errors), after the glove's own six-face calibration, and on
//! the near-ideal `imu6`. Fusion runs in Python on the SI samples `glove synthesize --si-out`
//! writes; `full` runs here on the same samples. Needs python3 with imufusion 1.3.3
//! (`scripts/test` installs it).

use std::path::Path;
use std::process::Command;

use glovetwin::estimate::evaluation::accuracy::sessions;
use glovetwin::estimate::{Estimator, FullEstimator, FullOptions};
use glovetwin::glove::synthetic::{SyntheticOptions, generate};
use glovetwin::glove::{SensorCalibration, SensorProfile};

const SEED: u64 = 11;
/// Scored from the end of the initial rest (s): both filters have aligned by then.
const FROM_S: f64 = 3.0;

fn glovetwin(args: &[&str]) {
    let o = crate::common::glovetwin(args);
    assert!(
        o.status.success(),
        "glovetwin {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fusion_rms(si: &Path, truth: &Path) -> f64 {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/imufusion_orientation.py");
    let o = Command::new("python3")
        .arg(script)
        .args([si, truth])
        .args(["--from", &FROM_S.to_string()])
        .output()
        .unwrap_or_else(|e| panic!("python3 is needed for the imufusion comparison: {e}"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "imufusion failed (install it with `python3 -m pip install imufusion==1.3.3`):\n{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["rms_deg"].as_f64().unwrap()
}

fn full_rms(motion: &str, profile: &SensorProfile, cal: Option<&SensorCalibration>) -> f64 {
    let m = sessions().into_iter().find(|m| m.name == motion).unwrap();
    let options = SyntheticOptions {
        seed: SEED,
        noise: true,
        quantise: true,
    };
    let s = generate(&m, profile, options);
    let mut e = FullEstimator::new(FullOptions::for_profile(profile));
    let (mut sq, mut n) = (0.0, 0usize);
    for (sample, truth) in s.samples.iter().zip(&s.truth) {
        let sample = cal
            .map(|c| c.apply(sample))
            .unwrap_or_else(|| sample.clone());
        let est = e.update(&sample);
        if sample.t >= FROM_S {
            let err = est.orientation.angle_to(&truth.orientation).to_degrees();
            sq += err * err;
            n += 1;
        }
    }
    (sq / n as f64).sqrt()
}

#[test]
fn full_orients_the_hand_at_least_as_well_as_imufusion_in_every_condition() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let seed = SEED.to_string();
    glovetwin(&[
        "glove",
        "synthesize",
        "six-face",
        "--seed",
        &seed,
        "--out",
        &d("six.csv"),
    ]);
    glovetwin(&[
        "glove",
        "calibrate",
        &d("six.csv"),
        "--out",
        &d("glove.toml"),
    ]);
    let cal = SensorCalibration::load(Path::new(&d("glove.toml"))).unwrap();

    let mut table =
        String::from("| session | glove | full (°) | imufusion (°) |\n|---|---|---|---|\n");
    let mut worse = Vec::new();
    for motion in [
        "reach-turn-tilt",
        "pick-place",
        "shake-reach",
        "circle-10cm",
        "motion-60s",
    ] {
        for (label, profile, calibrated) in [
            ("datasheet, as shipped", "imu6-datasheet", false),
            ("datasheet, calibrated", "imu6-datasheet", true),
            ("imu6 (0.1 %)", "imu6", false),
        ] {
            let (si, truth) = (
                d(&format!("{motion}-{profile}-{calibrated}.si.csv")),
                d("t.csv"),
            );
            let raw = d("raw.csv");
            let mut args = vec![
                "glove",
                "synthesize",
                motion,
                "--profile",
                profile,
                "--seed",
                &seed,
                "--out",
                &raw,
                "--truth",
                &truth,
                "--si-out",
                &si,
                "--force",
            ];
            let cal_path = d("glove.toml");
            if calibrated {
                args.extend(["--calibration", &cal_path]);
            }
            glovetwin(&args);
            let fusion = fusion_rms(Path::new(&si), Path::new(&truth));
            let p = SensorProfile::by_name(profile).unwrap();
            let full = full_rms(motion, &p, calibrated.then_some(&cal));
            table.push_str(&format!(
                "| {motion} | {label} | {full:.2} | {fusion:.2} |\n"
            ));
            if full > fusion {
                worse.push(format!(
                    "{motion}, {label}: full {full:.2}° > imufusion {fusion:.2}°"
                ));
            }
        }
    }
    println!("{table}");
    assert!(worse.is_empty(), "{}\n{table}", worse.join("\n"));
}
