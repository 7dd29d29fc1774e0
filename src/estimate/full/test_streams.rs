//! What the estimator's tests share: a synthetic session run through it, and means over spans.

use nalgebra::Vector3;

use crate::estimate::{Estimator, FullEstimator, FullOptions, HandEstimate};
use crate::glove::synthetic::SyntheticSession;

/// Each estimate of `session` through a fresh estimator with `options`, beside the true hand
/// position.
pub(super) fn estimate_session(
    session: &SyntheticSession,
    options: FullOptions,
) -> Vec<(HandEstimate, Vector3<f64>)> {
    let mut e = FullEstimator::new(options);
    session
        .samples
        .iter()
        .zip(&session.truth)
        .map(|(s, truth)| (e.update(s), truth.position))
        .collect()
}

/// The mean estimated and true position over `[a, b)` s.
pub(super) fn mean_over(
    e: &[(HandEstimate, Vector3<f64>)],
    (a, b): (f64, f64),
) -> (Vector3<f64>, Vector3<f64>) {
    let part: Vec<_> = e.iter().filter(|(h, _)| h.t >= a && h.t < b).collect();
    let n = part.len().max(1) as f64;
    (
        part.iter().map(|(h, _)| h.position).sum::<Vector3<f64>>() / n,
        part.iter().map(|(_, t)| *t).sum::<Vector3<f64>>() / n,
    )
}
