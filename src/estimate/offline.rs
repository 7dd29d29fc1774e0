//! Offline estimation: the whole stream is known, so each motion between two still phases can
//! be corrected after the fact. The live `full` pass finds the still phases; then, for every
//! motion, the velocity error that the closing ZUPT reveals is removed as a linear ramp over the
//! motion (the signature of a constant acceleration error: bias or a fixed tilt leak), and the
//! position is integrated again from the corrected velocity. Orientation is the live one.

use nalgebra::Vector3;

use super::{Estimator, FullEstimator, FullOptions, HandEstimate};
use crate::glove::GloveSample;

/// Runs `full` over `samples` and returns the offline-corrected estimates, one per sample.
pub fn estimate_offline(samples: &[GloveSample], options: FullOptions) -> Vec<HandEstimate> {
    let mut live_options = options;
    // The offline pass corrects positions itself; the live ZUPT corrections would double it.
    live_options.accel_bias_gain = 0.0;
    let mut live = FullEstimator::new(live_options);
    let mut out: Vec<HandEstimate> = samples.iter().map(|s| live.update(s)).collect();
    // Gravity as this accelerometer reads it at rest, as the live pass uses. Standard gravity
    // left the difference (0.05 m/s² for a 0.5 % scale error) to integrate over any motion no
    // rest closes: on datasheet-grade streams offline ended 2.6-3.2 m off.
    let gravity = Vector3::new(0.0, 0.0, live.rest_gravity());
    // Start-frame linear acceleration of each sample, from the live orientation.
    let accel: Vec<Vector3<f64>> = samples
        .iter()
        .zip(&out)
        .map(|(s, e)| {
            if e.still || !e.calibrated {
                Vector3::zeros()
            } else {
                e.orientation * s.accel - gravity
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
        // Integrate the raw velocity over the motion, up to the closing still sample.
        let mut v = vec![Vector3::zeros(); end - start + 1];
        for k in start..end.min(out.len()) {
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
        let closed = end < out.len();
        let t0 = if start > 0 {
            samples[start - 1].t
        } else {
            samples[start].t
        };
        let t1 = if closed {
            samples[end].t
        } else {
            samples[end - 1].t
        };
        let v_err = if closed {
            v[end - start]
        } else {
            Vector3::zeros()
        };
        let span = (t1 - t0).max(1e-9);
        let mut prev_v = Vector3::zeros();
        let mut prev_t = t0;
        for k in start..end {
            let j = k - start;
            let corrected = v[j + 1] - v_err * ((samples[k].t - t0) / span);
            position += (prev_v + corrected) * 0.5 * (samples[k].t - prev_t);
            prev_v = corrected;
            prev_t = samples[k].t;
            out[k].position = position;
            out[k].velocity = corrected;
        }
        if closed {
            position += prev_v * 0.5 * (samples[end].t - prev_t);
        }
    }
    out
}
