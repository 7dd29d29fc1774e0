//! The bounded fuzz harness: every target of `glovetwin::fuzz` under proptest, on inputs
//! mutated from the fixtures (bit flips, byte writes, inserted and deleted runs, cuts,
//! splices) and on plain random bytes. A case passes when the target returns; a panic, an
//! abort or a case over the time limit fails the test with the input proptest shrank to.
//!
//! `GLOVETWIN_FUZZ_CASES=N` runs N cases per target instead of the default (docs/testing.md gives
//! a longer run, and the cargo-fuzz targets in `fuzz/` run the same functions unbounded).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn fixture(path: &str) -> Vec<u8> {
    let full = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

/// Cases per target: `GLOVETWIN_FUZZ_CASES`, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("GLOVETWIN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One edit of a seed input; positions are fractions of its length so they stay inside it.
#[derive(Clone, Debug)]
enum Edit {
    FlipBit(u32, u8),
    SetByte(u32, u8),
    /// Writes a little-endian u64 (a record length, a count, a time) at a position.
    SetU64(u32, u64),
    Insert(u32, Vec<u8>),
    Delete(u32, u16),
    Truncate(u32),
    /// Copies a run of the input to another place (a duplicated record or element).
    Splice(u32, u32, u16),
}

fn edit() -> impl Strategy<Value = Edit> {
    let wild = prop_oneof![
        Just(0u64),
        Just(u64::MAX),
        Just(1 << 40),
        any::<u32>().prop_map(u64::from),
        any::<u64>()
    ];
    prop_oneof![
        (any::<u32>(), 0u8..8).prop_map(|(p, b)| Edit::FlipBit(p, b)),
        (any::<u32>(), any::<u8>()).prop_map(|(p, v)| Edit::SetByte(p, v)),
        (any::<u32>(), wild).prop_map(|(p, v)| Edit::SetU64(p, v)),
        (any::<u32>(), prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(p, v)| Edit::Insert(p, v)),
        (any::<u32>(), any::<u16>()).prop_map(|(p, n)| Edit::Delete(p, n)),
        any::<u32>().prop_map(Edit::Truncate),
        (any::<u32>(), any::<u32>(), any::<u16>()).prop_map(|(a, b, n)| Edit::Splice(a, b, n)),
    ]
}

fn at(fraction: u32, len: usize) -> usize {
    (fraction as u64 * len as u64 / (u32::MAX as u64 + 1)) as usize
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for e in edits {
        let len = b.len().max(1);
        match e {
            Edit::FlipBit(p, bit) if !b.is_empty() => b[at(*p, len)] ^= 1 << bit,
            Edit::SetByte(p, v) if !b.is_empty() => b[at(*p, len)] = *v,
            Edit::SetU64(p, v) => {
                let i = at(*p, len).min(b.len().saturating_sub(8));
                let n = 8.min(b.len() - i);
                b[i..i + n].copy_from_slice(&v.to_le_bytes()[..n]);
            }
            Edit::Insert(p, v) => {
                let i = at(*p, len).min(b.len());
                b.splice(i..i, v.iter().copied());
            }
            Edit::Delete(p, n) => {
                let i = at(*p, len).min(b.len());
                let j = (i + *n as usize).min(b.len());
                b.drain(i..j);
            }
            Edit::Truncate(p) => b.truncate(at(*p, len)),
            Edit::Splice(from, to, n) => {
                let i = at(*from, len).min(b.len());
                let j = (i + *n as usize).min(b.len());
                let run = b[i..j].to_vec();
                let k = at(*to, len).min(b.len());
                b.splice(k..k, run);
            }
            _ => {}
        }
    }
    b
}

/// Runs `target` on `cases` inputs: mostly mutated seeds, some random bytes. `name` is the
/// calling test's full path (`concat!(module_path!(), "::NAME")`, as rusty-fork wants it): the
/// cases run in a child process of this test binary filtered to it, so that an abort or a hang
/// fails the case instead of the whole run.
fn fuzz(name: &'static str, seeds: &[Vec<u8>], default_cases: u32, target: fn(&[u8])) {
    let config = Config {
        cases: cases(default_cases),
        fork: true,
        test_name: Some(name),
        // A case that runs this long is a hang, not a slow input.
        timeout: 20_000,
        failure_persistence: None,
        ..Config::default()
    };
    let seeds = seeds.to_vec();
    let input = prop_oneof![
        9 => (0..seeds.len(), prop::collection::vec(edit(), 1..6))
            .prop_map(move |(s, edits)| apply(&seeds[s], &edits)),
        1 => prop::collection::vec(any::<u8>(), 0..4096),
    ];
    let mut runner = TestRunner::new(config);
    let result = runner.run(&input, |data| {
        target(&data);
        Ok(())
    });
    if let Err(e) = result {
        panic!("fuzz target {name}: {e}");
    }
}

#[test]
fn recordings() {
    let seeds = [fixture("tests/fixtures/recordings/quick-grasp.mcap")];
    fuzz(
        concat!(module_path!(), "::recordings"),
        &seeds,
        300,
        glovetwin::fuzz::recording,
    );
}

#[test]
fn urdfs() {
    let seeds = [
        fixture("robots/assist6/assist6.urdf"),
        fixture("tests/fixtures/urdf/two_link.urdf"),
        fixture("tests/fixtures/urdf/meshes.urdf"),
    ];
    fuzz(
        concat!(module_path!(), "::urdfs"),
        &seeds,
        1000,
        glovetwin::fuzz::urdf,
    );
}

#[test]
fn collada_meshes() {
    let dae = [fixture("tests/fixtures/urdf/triangle.dae")];
    fuzz(
        concat!(module_path!(), "::collada_meshes"),
        &dae,
        300,
        |d| glovetwin::fuzz::mesh("dae", d),
    );
}

#[test]
fn stl_meshes() {
    let stl = [fixture("tests/fixtures/pkg/meshkit/meshes/cube.stl")];
    fuzz(concat!(module_path!(), "::stl_meshes"), &stl, 300, |d| {
        glovetwin::fuzz::mesh("stl", d)
    });
}

#[test]
fn obj_meshes() {
    let obj = [fixture("tests/fixtures/urdf/tetra.obj")];
    fuzz(concat!(module_path!(), "::obj_meshes"), &obj, 300, |d| {
        glovetwin::fuzz::mesh("obj", d)
    });
}

#[test]
fn glove_logs() {
    let raw = fixture("tests/fixtures/seed2010/seed2010-reach-turn-grasp.raw.csv");
    // The first 600 rows keep each case quick; the whole file is in the corpus of `fuzz/`.
    let head: Vec<u8> = raw
        .split_inclusive(|&b| b == b'\n')
        .take(600)
        .flatten()
        .copied()
        .collect();
    // A six-face procedure (every 10th read, to keep cases quick), for the calibration fit.
    use glovetwin::glove::synthetic::{SyntheticOptions, generate};
    use glovetwin::glove::{ProcedureOptions, six_face_motion};
    let profile = glovetwin::glove::SensorProfile::imu6_datasheet();
    let s = generate(
        &six_face_motion(ProcedureOptions::default()),
        &profile,
        SyntheticOptions::default(),
    );
    let reads: Vec<_> = s
        .samples
        .iter()
        .step_by(10)
        .map(|x| x.raw.clone())
        .collect();
    let mut six = Vec::new();
    glovetwin::glove::write_raw_csv(&mut six, &reads, &profile.name).unwrap();
    fuzz(
        concat!(module_path!(), "::glove_logs"),
        &[head, six],
        300,
        glovetwin::fuzz::glove_csv,
    );
}

#[test]
fn truth_files() {
    let truth = [fixture(
        "tests/fixtures/seed2010/seed2010-reach-turn-grasp.truth.csv",
    )];
    fuzz(
        concat!(module_path!(), "::truth_files"),
        &truth,
        1000,
        glovetwin::fuzz::truth_csv,
    );
}

#[test]
fn serial_lines() {
    let seed = fixture("tests/fixtures/seed2010/seed2010-reach-turn-grasp.serial.txt");
    let raw: String = (0..40u32)
        .map(|k| {
            glovetwin::serial::RawLine {
                seq: k,
                t_us: 1_000_000 + k * 5_000,
                gyro: [1, -2, 3],
                accel: [10, -20, 16384],
                flex: vec![500, 400],
            }
            .encode()
        })
        .collect();
    fuzz(
        concat!(module_path!(), "::serial_lines"),
        &[seed[..seed.len().min(4000)].to_vec(), raw.into_bytes()],
        1000,
        glovetwin::fuzz::serial,
    );
}

#[test]
fn settings_files() {
    let seeds = [
        fixture("robots/assist6/assist6.toml"),
        fixture("tests/fixtures/recordings/quick-grasp.toml"),
        fixture("assets/scenarios/reach-grasp-lift.toml"),
        b"physics_hz = 1000\nsolver_iterations = 4\n[ball]\nradius = 0.03\nfriction = 0.5\n"
            .to_vec(),
        glovetwin::glove::SensorCalibration::identity("imu6")
            .to_toml(&[])
            .into_bytes(),
    ];
    fuzz(
        concat!(module_path!(), "::settings_files"),
        &seeds,
        500,
        glovetwin::fuzz::settings,
    );
}
