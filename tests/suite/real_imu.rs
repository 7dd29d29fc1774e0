//! The estimator on a real recorded IMU: three excerpts of BROAD (Laidig, Caruso, Cereatti, Seel,
//! *Data* 6(7):72, 2021; CC BY 4.0; see tests/fixtures/broad/README.md), with their optical
//! ground truth, and VQF's reference implementation (Python `vqf` 2.1.2, C++ core) on the same
//! samples as the independent oracle. `scripts/test` installs `vqf`; without it these fail.
//! Also: profile files and saturation through the CLI.

use std::path::{Path, PathBuf};
use std::process::Command;

use glovetwin::glove::{GloveSample, SensorProfile, read_raw_stream};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

const TRIALS: [&str; 2] = [
    "05_undisturbed_slow_rotation_with_breaks_B",
    "14_undisturbed_slow_translation_with_breaks_B",
];

fn fixture(name: &str, kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/broad/{name}.{kind}.csv"))
}

use crate::common::glovetwin;

/// A fixture's samples in SI units, through the imu6 profile its file names.
fn fixture_samples(raw: &Path) -> Vec<GloveSample> {
    let file = std::io::BufReader::new(std::fs::File::open(raw).unwrap());
    let stream = read_raw_stream(file, "fixture").unwrap();
    assert_eq!(stream.profile.as_deref(), Some("imu6"));
    let profile = SensorProfile::imu6();
    stream.samples.iter().map(|r| profile.to_si(r)).collect()
}

/// `glovetwin glove estimate INPUT ARGS…`.
fn estimate(input: &Path, args: &[&str]) -> std::process::Output {
    let input = input.to_str().unwrap();
    glovetwin(&[&["glove", "estimate", input], args].concat())
}

/// The same, writing the poses to `poses` (replacing it), which must succeed; its warnings.
fn estimate_to(input: &Path, poses: &Path, args: &[&str]) -> String {
    let out = ["--out", poses.to_str().unwrap(), "--force"];
    let o = estimate(input, &[&out[..], args].concat());
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{stderr}");
    stderr
}

/// VQF's reference outputs for a fixture, from the Python package.
fn reference(raw: &Path, dir: &Path) -> serde_json::Value {
    let out = dir.join("reference.json");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tools/broad_reference.py");
    let o = Command::new("python3")
        .arg(script)
        .arg(raw)
        .arg(&out)
        .arg("--offline")
        .output()
        .unwrap_or_else(|e| panic!("python3 is needed for the VQF reference: {e}"));
    assert!(
        o.status.success(),
        "VQF reference failed (install it with `python3 -m pip install vqf==2.1.2`):\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&std::fs::read(out).unwrap()).unwrap()
}

fn quat(v: &serde_json::Value) -> UnitQuaternion<f64> {
    let c: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3]))
}

/// Gravity's direction in the hand's frame: what inclination is, whatever the heading.
fn up(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.inverse() * Vector3::z()
}

/// A CSV (after `#` comments) as rows of named fields.
fn table(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &std::collections::HashMap<String, String>, key: &str) -> Option<f64> {
    row.get(key).and_then(|v| v.parse().ok())
}

/// The point a row gives in the columns `keys`, where all three are numbers.
fn point(row: &std::collections::HashMap<String, String>, keys: [&str; 3]) -> Option<Vector3<f64>> {
    Some(Vector3::new(
        num(row, keys[0])?,
        num(row, keys[1])?,
        num(row, keys[2])?,
    ))
}

#[test]
fn the_vqf_port_matches_the_python_reference_sample_for_sample() {
    let dir = tempfile::tempdir().unwrap();
    let raw = fixture(TRIALS[0], "raw");
    let r = reference(&raw, dir.path());
    let samples = fixture_samples(&raw);
    let mut vqf = vqf_rs::VQF::new(r["Ts"].as_f64().unwrap(), None, None, None);
    let (mut worst_angle, mut worst_bias, mut rest_differs) = (0.0f64, 0.0f64, 0usize);
    let quats = r["quat6D"].as_array().unwrap();
    assert_eq!(quats.len(), samples.len());
    for (k, s) in samples.iter().enumerate() {
        vqf.update(s.gyro.into(), s.accel.into(), None);
        let q = vqf.quat_6d();
        let ours = UnitQuaternion::from_quaternion(Quaternion::new(q.0, q.1, q.2, q.3));
        worst_angle = worst_angle.max(ours.angle_to(&quat(&quats[k])));
        let b = vqf.bias_estimate().0;
        let rb = &r["bias"][k];
        for i in 0..3 {
            worst_bias = worst_bias.max((b[i] - rb[i].as_f64().unwrap()).abs());
        }
        rest_differs +=
            usize::from(vqf.rest_detected() != (r["restDetected"][k].as_i64() == Some(1)));
    }
    println!(
        "vqf-rs against Python VQF, {} samples: orientation within {worst_angle:.2e} rad, bias {worst_bias:.2e} rad/s, rest flag differs in {rest_differs}",
        quats.len()
    );
    assert!(worst_angle < 1e-6, "orientation {worst_angle} rad off");
    assert!(worst_bias < 1e-8, "bias {worst_bias} rad/s off");
    assert_eq!(rest_differs, 0);
}

/// Inclination RMS (°) of a pose file's orientations against the optical truth over BROAD's
/// movement samples, and the same for VQF's `key` orientations.
fn inclination(poses: &Path, truth: &Path, r: &serde_json::Value, key: &str) -> (f64, f64) {
    let (p, t) = (table(poses), table(truth));
    assert_eq!(p.len(), t.len());
    let (mut ours, mut vqf, mut n) = (0.0, 0.0, 0usize);
    for (k, (pose, truth)) in p.iter().zip(&t).enumerate() {
        let Some(qw) = num(truth, "qw").filter(|_| truth["movement"] == "1") else {
            continue;
        };
        let optical = UnitQuaternion::from_quaternion(Quaternion::new(
            qw,
            num(truth, "qx").unwrap(),
            num(truth, "qy").unwrap(),
            num(truth, "qz").unwrap(),
        ));
        let est = UnitQuaternion::from_quaternion(Quaternion::new(
            num(pose, "qw").unwrap(),
            num(pose, "qx").unwrap(),
            num(pose, "qy").unwrap(),
            num(pose, "qz").unwrap(),
        ));
        ours += up(&est).angle(&up(&optical)).powi(2);
        vqf += up(&quat(&r[key][k])).angle(&up(&optical)).powi(2);
        n += 1;
    }
    assert!(n > 1000, "{n} movement samples with optical truth");
    let rms = |sq: f64| (sq / n as f64).sqrt().to_degrees();
    (rms(ours), rms(vqf))
}

#[test]
fn on_a_real_imu_the_tilt_is_vqfs_live_and_offline_vqfs_offline() {
    let dir = tempfile::tempdir().unwrap();
    for trial in TRIALS {
        let (raw, truth) = (fixture(trial, "raw"), fixture(trial, "truth"));
        let r = reference(&raw, dir.path());
        for (mode, key) in [("live", "quat6D"), ("offline", "offline_quat6D")] {
            let poses = dir.path().join(format!("{trial}.{mode}.csv"));
            estimate_to(&raw, &poses, &["--mode", mode]);
            let (ours, vqf) = inclination(&poses, &truth, &r, key);
            println!("{trial} {mode}: inclination RMS {ours:.3}° (VQF reference {vqf:.3}°)");
            assert!(
                ours <= vqf + 0.01,
                "{trial} {mode}: {ours:.3}° against VQF's {vqf:.3}°"
            );
            assert!(ours < 1.0, "{trial} {mode}: {ours:.3}°");
        }
    }
}

#[test]
fn on_a_real_imu_rests_are_found_and_the_position_comes_back_at_each_break() {
    let dir = tempfile::tempdir().unwrap();
    for trial in TRIALS {
        let (raw, truth) = (fixture(trial, "raw"), fixture(trial, "truth"));
        let poses = dir.path().join(format!("{trial}.csv"));
        let stderr = estimate_to(&raw, &poses, &[]);
        let (p, t) = (table(&poses), table(&truth));
        let (mut rest, mut found, mut moving, mut called_still) = (0, 0, 0, 0);
        let mut unreliable = 0;
        for (pose, truth) in p.iter().zip(&t) {
            let still = pose["still"] == "1";
            unreliable += usize::from(pose["position_reliable"] == "0");
            if num(pose, "t").unwrap() < 2.0 {
                continue;
            }
            if truth["rest"] == "1" {
                rest += 1;
                found += usize::from(still);
            } else if truth["movement"] == "1" {
                moving += 1;
                called_still += usize::from(still);
            }
        }
        let found = found as f64 / rest as f64;
        let false_still = called_still as f64 / moving as f64;
        // The breaks: where the truth rests after the first motion; the position there, against
        // where the IMU truly is relative to where it started (it goes back near its start).
        let start = t
            .iter()
            .find_map(|tr| point(tr, ["px", "py", "pz"]))
            .unwrap();
        let first_motion = t.iter().position(|tr| tr["movement"] == "1").unwrap();
        let mut worst_break: f64 = 0.0;
        for k in first_motion..p.len().saturating_sub(1) {
            let ends_rest = t[k]["rest"] == "1" && t[k + 1]["rest"] != "1";
            if !ends_rest {
                continue;
            }
            let est = point(&p[k], ["x", "y", "z"]).unwrap();
            let truly = point(&t[k], ["px", "py", "pz"]).unwrap() - start;
            // Headings differ between the frames; the distance from the start does not.
            worst_break = worst_break.max((est.norm() - truly.norm()).abs());
        }
        println!(
            "{trial}: rest found {:.1} %, movement called still {:.2} %, position unreliable in {unreliable} samples, worst break end {:.1} cm",
            found * 100.0,
            false_still * 100.0,
            worst_break * 100.0
        );
        assert!(
            found >= 0.9,
            "{trial}: rest found in {:.1} %",
            found * 100.0
        );
        assert!(
            false_still <= 0.01,
            "{trial}: {:.2} % of motion called still",
            false_still * 100.0
        );
        assert!(
            worst_break <= 0.10,
            "{trial}: a break ended {:.1} cm off",
            worst_break * 100.0
        );
        // Motions of tens of seconds: the position says it cannot be followed, and says so.
        assert!(
            unreliable > 1000,
            "{trial}: {unreliable} unreliable samples"
        );
        assert!(stderr.contains("position unreliable"), "{stderr}");
    }
}

/// A disturbed trial: a phone vibrating on the IMU through a two-minute motion.
const VIBRATION: &str = "26_disturbed_phone_vibration_A";

#[test]
fn on_a_real_imu_the_rest_after_a_vibrating_motion_holds_near_the_start() {
    // The motion is too long to follow, so its position is re-anchored where it began; the
    // vibration is taken for a hold under a tremor, which re-anchors before the rest does. The
    // rest must then explain only what came after: spanning the whole 2-minute motion, its
    // error model read metres of error and the estimate ran off 6.6 m at correction speed.
    let dir = tempfile::tempdir().unwrap();
    let (raw, truth) = (fixture(VIBRATION, "raw"), fixture(VIBRATION, "truth"));
    let poses = dir.path().join("poses.csv");
    estimate_to(&raw, &poses, &[]);
    let (p, t) = (table(&poses), table(&truth));
    assert_eq!(p.len(), t.len());
    let at = |k: usize| point(&p[k], ["x", "y", "z"]).unwrap();
    let last_motion = t.iter().rposition(|tr| tr["movement"] == "1").unwrap();
    // The final rest: from the end of BROAD's movement mask to the end of the excerpt (7 s).
    let rest = last_motion + 1..p.len();
    assert!(rest.len() > 1500, "a final rest of {} samples", rest.len());
    let reliable = rest
        .clone()
        .find(|&k| p[k]["position_reliable"] == "1")
        .expect("the position is never reliable again in the final rest");
    let settle = num(&p[reliable], "t").unwrap() - num(&p[rest.start], "t").unwrap();
    let from = at(reliable);
    let wander = (reliable..p.len())
        .map(|k| (at(k) - from).norm())
        .fold(0.0, f64::max);
    let unreliable_after = (reliable..p.len())
        .filter(|&k| p[k]["position_reliable"] != "1")
        .count();
    // BROAD's IMU ends where it began: the distance from the start is frame-free.
    let optical = |k: usize| point(&t[k], ["px", "py", "pz"]).unwrap();
    let end = p.len() - 1;
    let truly = optical(end) - optical(0);
    let off = (at(end).norm() - truly.norm()).abs();
    println!(
        "{VIBRATION}: reliable {settle:.2} s into the final rest, then within {:.1} mm; ends {:.1} cm off",
        wander * 1e3,
        off * 1e2
    );
    assert!(settle < 1.0, "reliable only {settle:.2} s into the rest");
    assert_eq!(unreliable_after, 0, "unreliable again in the rest");
    assert!(
        wander < 0.02,
        "the estimate wandered {:.1} mm at rest",
        wander * 1e3
    );
    assert!(off < 0.10, "the rest ended {:.1} cm off", off * 1e2);
}

#[test]
fn a_profile_file_reads_a_stream_and_a_wrong_one_is_a_named_error() {
    let dir = tempfile::tempdir().unwrap();
    let raw = fixture(TRIALS[0], "raw");
    let poses = dir.path().join("poses.csv");
    // The shipped ICM-42688 file has imu6's scales: the same stream reads the same.
    estimate_to(
        &raw,
        &poses,
        &["--profile", "assets/profiles/icm42688.toml"],
    );
    assert_eq!(
        table(&poses).len(),
        table(&fixture(TRIALS[0], "truth")).len()
    );
    // By name too.
    estimate_to(&raw, &poses, &["--profile", "mpu6050"]);
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string("assets/profiles/icm42688.toml")
            .unwrap()
            .replace("lsb_per_g = 4096.0", "lsb_per_g = 0.0"),
    )
    .unwrap();
    let o = estimate(&raw, &["--profile", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.toml") && err.contains("accel.lsb_per_g"),
        "{err}"
    );
}

#[test]
fn saturated_samples_are_counted_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("clipped.csv");
    let mut text = String::from("# profile imu6\nt,phase,clock_ms,gx,gy,gz,ax,ay,az\n");
    for k in 0..400 {
        // At rest, then 7 samples at the accelerometer's +8 g full scale and 3 at the gyro's.
        let ax = if (300..307).contains(&k) { 32767 } else { 0 };
        let gz = if (350..353).contains(&k) { -32768 } else { 0 };
        text += &format!("{},run,,0,0,{gz},{ax},0,4096\n", k as f64 * 0.005);
    }
    std::fs::write(&raw, text).unwrap();
    let err = estimate_to(&raw, &dir.path().join("p.csv"), &[]);
    assert!(
        err.contains(
            "7 samples with the accelerometer at its ±8.0 g full scale and 3 with the gyro"
        ),
        "{err}"
    );
}

#[test]
fn an_si_stream_reads_as_its_counts_do_and_a_bad_value_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let raw = fixture(TRIALS[0], "raw");
    let samples = fixture_samples(&raw);
    let mut text = String::from(
        "# the fixture's samples in SI units\nt,phase,clock_ms,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n",
    );
    for s in &samples {
        let (g, a) = (s.gyro, s.accel);
        text += &format!(
            "{},run,,{},{},{},{},{},{}\n",
            s.t, g.x, g.y, g.z, a.x, a.y, a.z
        );
    }
    let si = dir.path().join("si.csv");
    std::fs::write(&si, &text).unwrap();
    let mut rms = Vec::new();
    let r = reference(&raw, dir.path());
    for input in [&raw, &si] {
        let poses = dir.path().join("poses.csv");
        estimate_to(input, &poses, &[]);
        rms.push(inclination(&poses, &fixture(TRIALS[0], "truth"), &r, "quat6D").0);
    }
    assert!(
        (rms[0] - rms[1]).abs() < 0.005,
        "counts {:.4}°, SI {:.4}°",
        rms[0],
        rms[1]
    );
    // A value no IMU gives, on line 3 of the file.
    let bad = dir.path().join("bad.csv");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[2] = "0.0,run,,0.0,0.0,nan,0.0,0.0,9.8";
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let o = estimate(&bad, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("bad.csv:3") && err.contains("nan"), "{err}");
}

/// Rate mode on the real IMU: at each rest (the truth's: the 4–11 s before the first motion,
/// and the 8–9 s break after 30 s of rotating or translating, in whatever pose the IMU was
/// left; on the vibration trial its 5 s start and the 7 s after two minutes of vibrating
/// motion), a user re-takes the neutral 1 s in, as the clutch does; the tool target must then
/// hold within 2 mm for the rest of it. No trial tuned rate mode: its dead band was set
/// from tremor amplitudes before it met this data.
#[test]
fn on_a_real_imu_rate_mode_holds_the_tool_still_through_every_break() {
    use glovetwin::estimate::EstimatorKind;
    use glovetwin::robot::Pose;
    use glovetwin::teleop::{MappingConfig, Teleop, TeleopMode};
    for trial in TRIALS.into_iter().chain([VIBRATION]) {
        let samples = fixture_samples(&fixture(trial, "raw"));
        let truth = table(&fixture(trial, "truth"));
        assert_eq!(samples.len(), truth.len());
        let mut estimator = EstimatorKind::Full.build(&SensorProfile::imu6());
        let config = MappingConfig {
            mode: TeleopMode::Rate,
            ..MappingConfig::default()
        };
        let mut teleop = Teleop::new(config, Pose::translation(0.4, 0.0, 0.2));
        let (mut breaks, mut worst, mut worst_turn) = (0, 0.0f64, 0.0f64);
        let mut held: Option<(f64, Pose, nalgebra::UnitQuaternion<f64>)> = None;
        let mut rest_since: Option<f64> = None;
        let mut next_tick = 0.0;
        for (s, row) in samples.iter().zip(&truth) {
            let hand = estimator.update(s);
            let resting = row["rest"] == "1";
            rest_since = if resting {
                rest_since.or(Some(s.t))
            } else {
                None
            };
            if !resting {
                held = None;
                continue;
            }
            if s.t < next_tick {
                continue;
            }
            next_tick = s.t + 0.01;
            match held {
                // 1 s into a rest the user re-takes the neutral.
                None if rest_since.is_some_and(|r| s.t - r >= 1.0) => {
                    teleop.set_mode(TeleopMode::Rate);
                    let out = teleop.update(&hand, false);
                    held = Some((s.t, out.base_from_tool, hand.orientation));
                    breaks += 1;
                }
                Some((_, pose, neutral)) => {
                    let out = teleop.update(&hand, false);
                    let off =
                        (out.base_from_tool.translation.vector - pose.translation.vector).norm();
                    worst = worst.max(off);
                    worst_turn = worst_turn.max(hand.orientation.angle_to(&neutral).to_degrees());
                }
                None => {}
            }
        }
        println!(
            "{trial}: {breaks} rests; the target held within {:.3} mm, the estimate turned at most {worst_turn:.2}° from the neutral",
            worst * 1e3
        );
        assert_eq!(breaks, 2, "{trial}: {breaks} rests");
        assert!(
            worst <= 0.002,
            "{trial}: the target moved {:.2} mm",
            worst * 1e3
        );
    }
}
