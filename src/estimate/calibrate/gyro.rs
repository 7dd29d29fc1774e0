//! Gyro scale and cross-axis from the turns between holds: each turn takes the gravity
//! direction the calibrated accelerometer read before it to the one it read after, so the
//! integrated rate must too. Each turn gives two constraints (a turn about gravity itself is
//! invisible); the six-face procedure's seven turns give fourteen for nine unknowns.
//!
//! Solved by Levenberg–Marquardt over the nine matrix terms with a numerical Jacobian, with a
//! weak prior towards the identity so that a term the turns do not observe stays put instead
//! of wandering. Nine parameters and a few thousand samples: a hand-written solver of ~40
//! lines is cheaper than a dependency that must track our nalgebra version.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

use crate::glove::GloveSample;

/// Weight of the prior towards the identity (per unit of matrix term, in the residuals' unit of
/// radians): a 0.5 % scale error over a 90° turn moves gravity by 0.008 rad; the prior's cost
/// for it is 0.00005, so it never masks a term the turns observe.
const PRIOR_WEIGHT: f64 = 0.01;
const MAX_ITERATIONS: usize = 30;

/// One turn between two holds.
pub(super) struct Turn<'a> {
    /// From the last sample of the first hold to the first of the next.
    pub samples: &'a [GloveSample],
    /// Zero-rate offset during the turn: the mean of the two holds' rates.
    pub bias: Vector3<f64>,
    /// Gravity's direction in the body frame before and after (unit vectors).
    pub up_before: Vector3<f64>,
    /// After.
    pub up_after: Vector3<f64>,
}

impl Turn<'_> {
    /// Where `up_before` ends up after integrating `matrix · (ω − bias)` over the turn.
    fn predicted_up(&self, matrix: &Matrix3<f64>) -> Vector3<f64> {
        // `before_from_now`: body rates compose on the right.
        let mut before_from_now = UnitQuaternion::identity();
        for pair in self.samples.windows(2) {
            let dt = pair[1].t - pair[0].t;
            if !(dt > 0.0 && dt.is_finite()) {
                continue;
            }
            let rate = matrix * ((pair[0].gyro + pair[1].gyro) * 0.5 - self.bias);
            before_from_now *= UnitQuaternion::from_scaled_axis(rate * dt);
        }
        before_from_now.inverse() * self.up_before
    }
}

fn matrix_of(p: &DVector<f64>) -> Matrix3<f64> {
    Matrix3::identity() + Matrix3::from_fn(|r, c| p[r * 3 + c])
}

fn residuals(turns: &[Turn], p: &DVector<f64>) -> DVector<f64> {
    let m = matrix_of(p);
    let mut r = DVector::zeros(turns.len() * 3 + 9);
    for (i, turn) in turns.iter().enumerate() {
        let e = turn.predicted_up(&m) - turn.up_after;
        r.fixed_rows_mut::<3>(i * 3).copy_from(&e);
    }
    for k in 0..9 {
        r[turns.len() * 3 + k] = PRIOR_WEIGHT * p[k];
    }
    r
}

/// RMS angle between predicted and measured gravity after each turn (°).
pub(super) fn rms_error_deg(turns: &[Turn], matrix: &Matrix3<f64>) -> f64 {
    if turns.is_empty() {
        return 0.0;
    }
    let sq: f64 = turns
        .iter()
        .map(|t| t.predicted_up(matrix).angle(&t.up_after).powi(2))
        .sum();
    (sq / turns.len() as f64).sqrt().to_degrees()
}

/// The gyro correction matrix that best explains the turns.
pub(super) fn fit_matrix(turns: &[Turn]) -> Matrix3<f64> {
    let mut p = DVector::zeros(9);
    let mut r = residuals(turns, &p);
    let mut cost = r.norm_squared();
    let mut mu = 1e-6;
    for _ in 0..MAX_ITERATIONS {
        let h = 1e-7;
        let mut j = DMatrix::zeros(r.len(), 9);
        for k in 0..9 {
            let mut q = p.clone();
            q[k] += h;
            j.set_column(k, &((residuals(turns, &q) - &r) / h));
        }
        let jt = j.transpose();
        let mut normal = &jt * &j;
        for k in 0..9 {
            normal[(k, k)] *= 1.0 + mu;
        }
        let Some(chol) = normal.cholesky() else {
            break;
        };
        let step = chol.solve(&(-(&jt * &r)));
        let trial = &p + &step;
        let r_trial = residuals(turns, &trial);
        let trial_cost = r_trial.norm_squared();
        if trial_cost < cost {
            p = trial;
            r = r_trial;
            let gain = cost - trial_cost;
            cost = trial_cost;
            mu = (mu * 0.3).max(1e-12);
            if step.norm() < 1e-10 || gain < 1e-18 {
                break;
            }
        } else {
            mu *= 10.0;
            if mu > 1e6 {
                break;
            }
        }
    }
    matrix_of(&p)
}
