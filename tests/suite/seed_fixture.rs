//! The `seed` firmware reproduction against the 2010 fixture: calibrate on the 500 `cal`
//! reads, run the 128 `loop` reads, and compare with what the firmware printed.
//!
//! Floats must agree within float32 rounding (relative 1e-6 or absolute 1e-6, whichever is
//! looser; the printed digits past the 7th significant one are AVR noise), flex counts
//! exactly.

use std::path::PathBuf;

use glovetwin::estimate::seed_firmware::{SeedFirmware, SeedOptions, SeedRaw, format_line};
use glovetwin::serial::SeedLine;

const FIXTURE: &str = "seed2010-reach-turn-grasp";
const FIELDS: [&str; 4] = ["angle", "x", "y", "z"];
const TOLERANCE: f64 = 1e-6;

fn fixture_path(suffix: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/seed2010")
        .join(format!("{FIXTURE}.{suffix}"))
}

fn read_fixture(suffix: &str) -> String {
    let path = fixture_path(suffix);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// The raw stream split by phase: (`cal` reads, `loop` reads).
fn raw_reads() -> (Vec<SeedRaw>, Vec<SeedRaw>) {
    let text = read_fixture("raw.csv");
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .expect("raw.csv has a header")
        .split(',')
        .collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("raw.csv lacks column `{name}`"))
    };
    let phase = column("phase");
    let millis = column("millis");
    let adc = ["gyro_z", "ax", "ay", "az", "flex_index", "flex_thumb"].map(column);
    let (mut cal, mut run) = (Vec::new(), Vec::new());
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let int = |i: usize| -> u32 {
            cells[i]
                .parse()
                .unwrap_or_else(|e| panic!("raw.csv data row {}: `{}`: {e}", n + 1, cells[i]))
        };
        let count = |i: usize| u16::try_from(int(adc[i])).expect("10-bit count fits u16");
        let read = SeedRaw {
            millis: int(millis),
            gyro_z: count(0),
            ax: count(1),
            ay: count(2),
            az: count(3),
            flex_index: count(4),
            flex_thumb: count(5),
        };
        match cells[phase] {
            "cal" => cal.push(read),
            "loop" => run.push(read),
            other => panic!("raw.csv data row {}: unknown phase `{other}`", n + 1),
        }
    }
    (cal, run)
}

/// The printed lines, checked to be CRLF-terminated as the firmware sent them.
fn serial_lines() -> Vec<String> {
    let text = read_fixture("serial.txt");
    let lines: Vec<String> = text.split_inclusive('\n').map(str::to_owned).collect();
    for (n, line) in lines.iter().enumerate() {
        assert!(
            line.ends_with("\r\n"),
            "serial line {} is not CRLF-terminated: {line:?}",
            n + 1
        );
    }
    lines
}

/// float32-rounding error of `got` against `want`: |Δ| / max(1, |want|), so ≤ 1e-6 means
/// "relative 1e-6 or absolute 1e-6, whichever is looser".
fn scaled_error(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs().max(1.0)
}

#[derive(Debug, Default)]
struct Worst {
    error: f64,
    line: usize,
    field: &'static str,
    got: f64,
    want: f64,
}

/// Runs the firmware over the fixture; returns the worst float error, the number of
/// flex mismatches and the number of byte-identical lines.
fn replay(options: SeedOptions) -> (Worst, usize, usize) {
    let (cal, run) = raw_reads();
    let printed = serial_lines();
    assert_eq!(cal.len(), 500, "the firmware calibrates on 500 reads");
    assert_eq!(run.len(), printed.len(), "one printed line per loop read");

    let mut firmware = SeedFirmware::new(options);
    firmware
        .calibrate(&cal)
        .expect("calibration reads are not empty");
    let (mut worst, mut flex_mismatches, mut identical) = (Worst::default(), 0, 0);
    for (n, (read, line)) in run.iter().zip(&printed).enumerate() {
        let out = firmware.step(read);
        let printed =
            SeedLine::parse(line).unwrap_or_else(|e| panic!("serial line {}: {e}", n + 1));
        let [x, y, z] = printed.position_cm;
        let (want, want_flex) = ([printed.angle, x, y, z], [printed.index, printed.thumb]);
        let got = [
            out.angle,
            out.position_cm[0],
            out.position_cm[1],
            out.position_cm[2],
        ]
        .map(f64::from);
        for ((field, got), want) in FIELDS.iter().zip(got).zip(want) {
            let error = scaled_error(got, want);
            if error > worst.error {
                worst = Worst {
                    error,
                    line: n + 1,
                    field,
                    got,
                    want,
                };
            }
        }
        if [out.index, out.thumb] != want_flex {
            flex_mismatches += 1;
            eprintln!(
                "line {}: flex {:?} printed {:?}",
                n + 1,
                [out.index, out.thumb],
                want_flex
            );
        }
        identical += usize::from(format_line(&out) == *line);
    }
    (worst, flex_mismatches, identical)
}

#[test]
fn seed_firmware_reproduces_the_printed_serial_output() {
    let (worst, flex_mismatches, identical) = replay(SeedOptions::as_printed());
    println!(
        "seed fixture: worst scaled error {:.3e} at line {} ({}): got {:.10}, printed {:.10}; \
         {identical}/128 lines byte-identical",
        worst.error, worst.line, worst.field, worst.got, worst.want
    );
    assert!(
        worst.error <= TOLERANCE,
        "worst mismatch beyond float32 rounding: {worst:?}"
    );
    assert_eq!(flex_mismatches, 0, "flex counts must be printed exactly");
    assert_eq!(
        identical, 128,
        "every printed line must be reproduced byte for byte"
    );
}

/// The printed code's zero-matrix quirk is what the fixture shows: the intended identity
/// start lets the early reach (before the first turn) into the position and misses.
#[test]
fn identity_start_does_not_reproduce_the_fixture() {
    let (worst, _, _) = replay(SeedOptions::intended());
    println!(
        "identity start: worst scaled error {:.3e} at line {} ({})",
        worst.error, worst.line, worst.field
    );
    assert!(
        worst.error > 1.0,
        "the quirk should matter on this fixture: {worst:?}"
    );
}
