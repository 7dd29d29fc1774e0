//! Unit tests of the firmware reproduction: each step on hand-made reads (the fixture test is
//! tests/suite/seed_fixture.rs).

use super::*;
use crate::serial::SeedLine;

/// One count of a 5 V / 10-bit ADC in the accelerometer's SI units, m/s².
fn accel_per_count() -> f32 {
    accel_m_s2(1.0)
}

/// A resting read: exactly the calibrated zero levels (337/337/337/405).
fn rest(millis: u32) -> SeedRaw {
    SeedRaw {
        millis,
        gyro_z: 337,
        ax: 337,
        ay: 337,
        az: 405,
        flex_index: 330,
        flex_thumb: 280,
    }
}

/// A unit calibrated on 500 resting reads, as the firmware's setup() does.
fn calibrated(options: SeedOptions) -> SeedFirmware {
    let mut fw = SeedFirmware::new(options);
    let reads = vec![rest(0); 500];
    assert!(fw.calibrate(&reads).is_ok());
    fw.set_previous_millis(0);
    fw
}

/// Feeds `reads` at 64 ms a pass, continuing from `*t`; returns every output.
fn run(
    fw: &mut SeedFirmware,
    t: &mut u32,
    reads: impl IntoIterator<Item = SeedRaw>,
) -> Vec<SeedOutput> {
    reads
        .into_iter()
        .map(|mut r| {
            *t += 64;
            r.millis = *t;
            fw.step(&r)
        })
        .collect()
}

#[test]
fn dead_band_zeroes_small_rates() {
    for rate in [0.0, 0.1, -0.1, 0.2, -0.2] {
        assert_eq!(gyro_dead_band(rate), 0.0, "rate {rate}");
    }
    for rate in [0.2001, -0.2001, 1.0, -3.0] {
        assert_eq!(gyro_dead_band(rate), rate, "rate {rate}");
    }
}

#[test]
fn dead_band_holds_the_angle_for_small_gyro_offsets() {
    // 5 counts ≈ 0.129 rad/s: inside the dead band; 14 counts ≈ 0.361 rad/s: outside.
    let mut fw = calibrated(SeedOptions::as_printed());
    let mut t = 0;
    let outs = run(
        &mut fw,
        &mut t,
        vec![
            SeedRaw {
                gyro_z: 342,
                ..rest(0)
            };
            10
        ],
    );
    assert!(outs.iter().all(|o| o.rate == 0.0 && o.angle == 0.0));
    let outs = run(
        &mut fw,
        &mut t,
        vec![
            SeedRaw {
                gyro_z: 351,
                ..rest(0)
            };
            3
        ],
    );
    assert!(outs.iter().all(|o| o.rate > 0.3 && o.rate < 0.4));
    assert!(outs[2].angle > outs[1].angle && outs[1].angle > outs[0].angle && outs[0].angle > 0.0);
}

#[test]
fn accel_windows_keep_only_the_middle_band() {
    for a in [0.0, 0.3, -0.5, 0.5, 2.0, -2.0, 9.8, -15.0] {
        assert_eq!(accel_window(a), 0.0, "a {a}");
    }
    for a in [0.5001, -0.7, 1.0, -1.9999] {
        assert_eq!(accel_window(a), a, "a {a}");
    }
}

#[test]
fn velocity_is_zeroed_after_five_still_samples() {
    let mut fw = calibrated(SeedOptions::intended());
    let mut t = 0;
    // 7 counts on x ≈ 1.02 m/s²: inside the windows.
    assert!((accel_per_count() * 7.0 - 1.0165).abs() < 1e-3);
    let push = run(&mut fw, &mut t, vec![SeedRaw { ax: 344, ..rest(0) }; 3]);
    assert!(
        push.iter()
            .all(|o| o.accel_world[0] > 1.0 && o.still_count[0] == 0)
    );
    let coast = run(&mut fw, &mut t, vec![rest(0); 6]);
    for (k, o) in coast.iter().enumerate() {
        assert_eq!(o.accel_world[0], 0.0);
        assert_eq!(o.still_count[0], k as u32 + 1);
        if k < 4 {
            assert!(o.velocity[0] > 0.0, "still sample {} keeps coasting", k + 1);
        } else {
            assert_eq!(
                o.velocity[0],
                0.0,
                "still sample {} ends the movement",
                k + 1
            );
        }
    }
    // The 5th still sample still moved the position once, the 6th did not.
    assert!(coast[4].position_cm[0] > coast[3].position_cm[0]);
    assert_eq!(coast[5].position_cm[0], coast[4].position_cm[0]);
    // A non-zero sample restarts the count.
    let again = run(&mut fw, &mut t, [SeedRaw { ax: 344, ..rest(0) }]);
    assert_eq!(again[0].still_count[0], 0);
}

#[test]
fn zero_matrix_quirk_hides_motion_until_the_first_rotation() {
    let reach = || {
        let mut reads = vec![SeedRaw { ax: 344, ..rest(0) }; 4];
        reads.extend(vec![SeedRaw { ax: 330, ..rest(0) }; 4]);
        reads
    };
    let mut quirk = calibrated(SeedOptions::as_printed());
    let mut intent = calibrated(SeedOptions::intended());
    let (mut tq, mut ti) = (0, 0);
    let q = run(&mut quirk, &mut tq, reach());
    let i = run(&mut intent, &mut ti, reach());
    assert!(
        q.iter()
            .all(|o| o.position_cm == [0.0; 3] && o.accel_world == [0.0; 3])
    );
    assert!(i.iter().any(|o| o.position_cm[0] > 1.0));
    assert!(
        i.iter()
            .all(|o| o.position_cm[1] == 0.0 && o.position_cm[2] == 0.0)
    );

    // One turn sets the projection; the same reach then moves the quirky unit too.
    run(
        &mut quirk,
        &mut tq,
        vec![
            SeedRaw {
                gyro_z: 360,
                ..rest(0)
            };
            3
        ],
    );
    let after = run(&mut quirk, &mut tq, reach());
    assert!(
        after
            .iter()
            .any(|o| o.position_cm[0].abs() > 0.1 || o.position_cm[1].abs() > 0.1)
    );
}

#[test]
fn calibration_is_a_float_mean_and_rejects_no_reads() {
    let mut fw = SeedFirmware::new(SeedOptions::as_printed());
    assert!(fw.calibrate(&[]).is_err());
    assert!(!fw.is_calibrated());
    let reads = [
        SeedRaw {
            gyro_z: 337,
            ..rest(0)
        },
        SeedRaw {
            gyro_z: 338,
            ..rest(0)
        },
    ];
    assert!(fw.calibrate(&reads).is_ok());
    assert!(fw.is_calibrated());
    assert_eq!(fw.zero_counts(), [337.5, 337.0, 337.0, 405.0]);
}

#[test]
fn dt_is_the_millis_difference_from_power_on() {
    let mut fw = SeedFirmware::new(SeedOptions::as_printed());
    assert_eq!(fw.step(&rest(225)).dt, 0.225);
    assert_eq!(fw.step(&rest(288)).dt, 0.063);
    fw.set_previous_millis(u32::MAX - 9);
    assert_eq!(fw.step(&rest(10)).dt, 0.02, "millis rollover");
}

#[test]
fn format_line_prints_the_output_like_the_avr() {
    let out = SeedOutput {
        angle: 0.766_222_8,
        position_cm: [-61.130_516, 12.34, 0.0],
        velocity: [0.0; 3],
        accel_world: [0.0; 3],
        rate: 0.0,
        dt: 0.0,
        still_count: [0; 3],
        index: 330,
        thumb: 279,
    };
    assert_eq!(
        format_line(&out),
        "0.7662227630,-61.1305160522,12.3400001525,0.0000000000,330,279\r\n"
    );
}

#[test]
fn parse_line_round_trips_format_line() {
    let mut fw = calibrated(SeedOptions::intended());
    let mut t = 0;
    let mut reads = vec![
        SeedRaw {
            gyro_z: 360,
            ax: 344,
            ay: 331,
            az: 409,
            ..rest(0)
        };
        6
    ];
    reads.extend(vec![
        SeedRaw {
            flex_index: 700,
            flex_thumb: 600,
            ..rest(0)
        };
        3
    ]);
    for out in run(&mut fw, &mut t, reads) {
        let line = format_line(&out);
        let parsed = SeedLine::parse(&line);
        assert!(parsed.is_ok(), "{line:?}: {parsed:?}");
        let Ok(parsed) = parsed else {
            continue;
        };
        let [x, y, z] = parsed.position_cm;
        let (floats, counts) = ([parsed.angle, x, y, z], [parsed.index, parsed.thumb]);
        let expected = [
            out.angle,
            out.position_cm[0],
            out.position_cm[1],
            out.position_cm[2],
        ];
        for (got, want) in floats.iter().zip(expected) {
            let want = f64::from(want);
            assert!(
                (got - want).abs() <= 1e-6_f64.max(1e-6 * want.abs()),
                "{got} vs {want}"
            );
        }
        assert_eq!(counts, [out.index, out.thumb]);
    }
}
