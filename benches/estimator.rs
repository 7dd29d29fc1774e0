//! Estimator throughput (samples per second on one core: the hot loop of replay and batch
//! evaluation) beside VQF's own (vqf-rs, the filter `full` reports the orientation of), and the
//! accuracy table of `glovetwin glove accuracy`.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glovetwin::estimate::evaluation::accuracy::{evaluate, markdown, sessions, summarise};
use glovetwin::estimate::{EstimatorKind, FullOptions, estimate_offline};
use glovetwin::glove::SensorProfile;
use glovetwin::glove::synthetic::{SyntheticOptions, generate};

fn bench(c: &mut Criterion) {
    println!("{}", markdown(&summarise(&evaluate(1, true))));
    let motion = sessions()
        .into_iter()
        .find(|m| m.name == "motion-60s")
        .unwrap_or_else(|| panic!("session"));
    let mut group = c.benchmark_group("estimator");
    for profile in [SensorProfile::imu6(), SensorProfile::seed2010()] {
        let session = generate(
            &motion,
            &profile,
            SyntheticOptions {
                seed: 1,
                ..Default::default()
            },
        );
        group.throughput(Throughput::Elements(session.samples.len() as u64));
        for kind in [EstimatorKind::Full, EstimatorKind::Seed] {
            group.bench_function(format!("{}_{}_live", kind.name(), profile.name), |b| {
                b.iter(|| {
                    let mut e = kind.build(&profile);
                    for s in &session.samples {
                        black_box(e.update(s));
                    }
                })
            });
        }
        if profile.gyro.iter().all(Option::is_some) {
            // The peer: VQF alone (vqf-rs, default parameters) on the same samples, which
            // `full` runs inside it for the orientation it reports.
            group.bench_function(format!("vqf_rs_{}_live", profile.name), |b| {
                b.iter(|| {
                    let mut v = vqf_rs::VQF::new(1.0 / profile.rate_hz, None, None, None);
                    for s in &session.samples {
                        v.update(s.gyro.into(), s.accel.into(), None);
                        black_box(v.quat_6d());
                    }
                })
            });
        }
        group.bench_function(format!("full_{}_offline", profile.name), |b| {
            b.iter(|| {
                black_box(estimate_offline(
                    &session.samples,
                    FullOptions::for_profile(&profile),
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
