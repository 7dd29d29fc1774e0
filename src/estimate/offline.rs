//! Offline estimation: the whole stream is known, so each motion between two still phases can
//! be corrected after the fact. The live `full` pass finds the still phases; then, for every
//! motion, the velocity error the closing ZUPT reveals and the acceleration error its rest reads
//! are explained by [`super::zupt`]'s model (constant, ramp, body-frame offset turning with the
//! hand), the modelled velocity error is taken off every sample of the motion, and the
//! position is integrated again from the corrected velocity. Orientation is that of a second
//! live pass that starts with the accelerometer offset the first pass learnt. A motion ends
//! where the stillness window that found its rest began (the window was quiet from there): on
//! the synthetic 2010 board's `reach-turn-lift`, ending it at the rest's first sample left 17 cm
//! at the end, mean of 14 gloves (the window's 0.67 s of leak explained as motion); 2.2 cm
//! from the window's start.
//! (Removing the velocity error as a linear ramp — a constant acceleration error — left the
//! hard `reach-turn-tilt` 3.6 cm off as shipped, against 2.0 cm with the model; seed 1.)

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::zupt::MotionShape;
use super::{Estimator, FullEstimator, FullOptions, HandEstimate};
use crate::glove::GloveSample;

/// Runs `full` over `samples` and returns the offline-corrected estimates, one per sample.
pub fn estimate_offline(samples: &[GloveSample], options: FullOptions) -> Vec<HandEstimate> {
    let mut live_options = options;
    // The offline pass corrects positions itself; the live ZUPT corrections would double it.
    live_options.accel_bias_gain = 0.0;
    // Two passes: the first learns the accelerometer offset from the rests after turns, the
    // second runs with it from the first sample, so that the start tilt and every motion see
    // it. (One pass, with the offset as the live pass had learnt it by each sample: reach
    // endpoints up to 4.98 cm as shipped over 14 seeds and 6.7 cm/min of drift in mixed
    // motion; two passes: 2.57 cm and 5.3 cm/min, for twice the time.)
    let mut first = FullEstimator::new(live_options);
    for s in samples {
        first.update(s);
    }
    let mut live = FullEstimator::new(live_options).with_accel_offset(first.accel_offset());
    // Each estimate with the accelerometer offset the live pass took off its sample: the
    // orientation was found with it.
    let mut out = Vec::with_capacity(samples.len());
    let mut offsets = Vec::with_capacity(samples.len());
    let mut reported = Vec::with_capacity(samples.len());
    for s in samples {
        let mut e = live.update(s);
        offsets.push(live.accel_offset());
        // Positions are integrated with the navigation orientation, as live; what is reported
        // is put back at the end.
        reported.push(std::mem::replace(
            &mut e.orientation,
            live.nav_orientation(),
        ));
        out.push(e);
    }
    // Gravity as this accelerometer reads it at rest, as the live pass uses. Standard gravity
    // left the difference (0.05 m/s² for a 0.5 % scale error) to integrate over any motion no
    // rest closes: on datasheet-grade streams offline ended 2.6-3.2 m off.
    let gravity = Vector3::new(0.0, 0.0, live.rest_gravity());
    // Start-frame linear acceleration of each sample, from the live orientation.
    let accel: Vec<Vector3<f64>> = samples
        .iter()
        .zip(&out)
        .zip(&offsets)
        .map(|((s, e), offset)| {
            if e.still || !e.calibrated {
                Vector3::zeros()
            } else {
                e.orientation * (s.accel - offset) - gravity
            }
        })
        .collect();
    // Motions: maximal runs of calibrated, non-still samples.
    let mut i = 0;
    let mut position = Vector3::zeros();
    while i < out.len() {
        if out[i].still || !out[i].calibrated {
            out[i].position = position;
            out[i].velocity = Vector3::zeros();
            i += 1;
            continue;
        }
        let start = i;
        while i < out.len() && !out[i].still {
            i += 1;
        }
        let end = i; // first still sample after the motion (or the end of the stream)
        if out[start..end].iter().any(|e| !e.position_reliable) {
            // Too long without a rest for the live pass to follow, and no error model explains
            // tens of seconds of motion after the fact either: the whole motion holds where it
            // began, and says so.
            for e in &mut out[start..end] {
                e.position = position;
                e.velocity = Vector3::zeros();
                e.position_reliable = false;
            }
            continue;
        }
        let closed = end < out.len();
        // The stillness window that found the rest was quiet from its first sample: the motion
        // ended there, and what the live pass integrated since was leak (see `zupt_onset`).
        let close = if closed {
            quiet_from(samples, start, end, options.still_window)
        } else {
            end
        };
        // Integrate the raw velocity over the motion, up to the sample that closes it.
        let mut v = vec![Vector3::zeros(); close - start + 1];
        for k in start..close {
            let j = k - start;
            let prev_a = if k > 0 {
                accel[k - 1]
            } else {
                Vector3::zeros()
            };
            let dt = if k > 0 {
                samples[k].t - samples[k - 1].t
            } else {
                0.0
            };
            v[j + 1] = v[j] + (prev_a + accel[k]) * 0.5 * dt;
        }
        let t0 = if start > 0 {
            samples[start - 1].t
        } else {
            samples[start].t
        };
        let t1 = if closed {
            samples[close].t
        } else {
            samples[close - 1].t
        };
        let span = (t1 - t0).max(1e-9);
        let error = closed.then(|| {
            let shape = motion_shape(samples, &out, start, close);
            let a_end = rest_reading(samples, &out, &offsets, close, end, gravity);
            shape.explain(span, v[close - start], a_end, &options.zupt_priors)
        });
        let mut shape = MotionShape::new(start_from_body(&out, start));
        let mut prev_v = Vector3::zeros();
        let mut prev_t = t0;
        for k in start..close {
            let j = k - start;
            shape.add(
                &out[k].orientation.to_rotation_matrix().into_inner(),
                samples[k].t - prev_t,
            );
            let error_v = error
                .map(|e| e.velocity_at(samples[k].t - t0, span, &shape))
                .unwrap_or_default();
            let corrected = v[j + 1] - error_v;
            position += (prev_v + corrected) * 0.5 * (samples[k].t - prev_t);
            prev_v = corrected;
            prev_t = samples[k].t;
            out[k].position = position;
            out[k].velocity = corrected;
        }
        if closed {
            position += prev_v * 0.5 * (samples[close].t - prev_t);
        }
        for e in &mut out[close..end] {
            e.position = position;
            e.velocity = Vector3::zeros();
            e.still = true;
        }
    }
    report_orientation(
        samples,
        &mut out,
        reported,
        &options,
        live.start_gyro_offset(),
    );
    out
}

/// Puts the reported orientation on every estimate: offline VQF's (see [`super::offline_vqf`])
/// for a glove with a full gyro (its rate less `offset`, the start rest's), in the live pass's
/// start frame; the live pass's otherwise.
fn report_orientation(
    samples: &[GloveSample],
    out: &mut [HandEstimate],
    live: Vec<UnitQuaternion<f64>>,
    options: &FullOptions,
    offset: Vector3<f64>,
) {
    for (e, q) in out.iter_mut().zip(&live) {
        e.orientation = *q;
    }
    let full_gyro = samples.iter().all(|s| s.gyro_axes.iter().all(|&a| a));
    let Some(k0) = out.iter().position(|e| e.calibrated) else {
        return;
    };
    if !options.vqf || !full_gyro || samples.len() < 2 {
        return;
    }
    let period = (samples[samples.len() - 1].t - samples[0].t) / (samples.len() - 1) as f64;
    // The start rest's offset taken off, as live: VQF clips its bias at 2 °/s.
    let gyro: Vec<Vector3<f64>> = samples.iter().map(|s| s.gyro - offset).collect();
    let accel: Vec<Vector3<f64>> = samples.iter().map(|s| s.accel).collect();
    let earth_from_hand = super::offline_vqf::orientations(&gyro, &accel, period);
    if earth_from_hand.len() != out.len() {
        return;
    }
    // VQF's earth frame turned about the vertical onto the start frame, where live aligned.
    let start_from_earth = twist_about_z(&(out[k0].orientation * earth_from_hand[k0].inverse()));
    for (e, q) in out.iter_mut().zip(&earth_from_hand).skip(k0) {
        e.orientation = start_from_earth * q;
    }
}

/// The part of `q` that turns about z (swing-twist decomposition): what is left of a rotation
/// between two gravity-aligned frames once their tilts agree.
fn twist_about_z(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let c = q.quaternion();
    let twist = nalgebra::Quaternion::new(c.w, 0.0, 0.0, c.k);
    if twist.norm() < 1e-12 {
        // A half turn about a horizontal axis: no twist to speak of.
        return UnitQuaternion::identity();
    }
    UnitQuaternion::from_quaternion(twist)
}

/// The orientation a motion starting at sample `start` began from (`start_from_body`).
fn start_from_body(out: &[HandEstimate], start: usize) -> Matrix3<f64> {
    out[start.saturating_sub(1)]
        .orientation
        .to_rotation_matrix()
        .into_inner()
}

/// The rotation integrals of the motion `start..end`, for its error model.
fn motion_shape(
    samples: &[GloveSample],
    out: &[HandEstimate],
    start: usize,
    end: usize,
) -> MotionShape {
    let mut shape = MotionShape::new(start_from_body(out, start));
    for k in start..end {
        let dt = if k > 0 {
            samples[k].t - samples[k - 1].t
        } else {
            0.0
        };
        shape.add(&out[k].orientation.to_rotation_matrix().into_inner(), dt);
    }
    shape
}

/// The first sample of the motion `start..end` inside the stillness window that found the rest
/// at `end` (`end` itself where none is).
fn quiet_from(samples: &[GloveSample], start: usize, end: usize, window: f64) -> usize {
    let t_end = samples[end].t;
    (start..end)
        .find(|&k| t_end - samples[k].t <= window)
        .unwrap_or(end)
}

/// The start-frame acceleration the rest read over the stillness window `from..=end` that found
/// it (as the live pass reads it: before the tilt correction of the rest moves the
/// orientation, with the offset the motion was integrated with). With the hand still it is the
/// acceleration error the motion ended with.
fn rest_reading(
    samples: &[GloveSample],
    out: &[HandEstimate],
    offsets: &[Vector3<f64>],
    from: usize,
    end: usize,
    gravity: Vector3<f64>,
) -> Vector3<f64> {
    let (sum, n) = (from..=end).filter(|&k| out[k].calibrated).fold(
        (Vector3::zeros(), 0usize),
        |(sum, n), k| {
            let f = samples[k].accel - offsets[k];
            (sum + (out[k].orientation * f - gravity), n + 1)
        },
    );
    if n == 0 {
        Vector3::zeros()
    } else {
        sum / n as f64
    }
}
