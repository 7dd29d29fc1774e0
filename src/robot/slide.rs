//! The least change to a step that keeps a set of linear limits: the Euclidean projection of a
//! step onto the intersection of half-spaces `normal · x ≥ bound` and a box. The clearance
//! guard's slide ([`super::guard`]): the damper's limits, linearised at the step's start, and
//! each joint kept within what it was already allowed this tick.
//!
//! Solved by a primal active-set method (Nocedal and Wright, *Numerical Optimization*,
//! Algorithm 16.3), which suits this problem's shape on three counts:
//!
//! - **Every iterate keeps every limit.** It starts from the step of zero (every bound is ≤ 0,
//!   so standing still keeps them all) and never leaves the feasible set, so a solve cut short
//!   still gives a safe step, only a shorter one.
//! - **Nearly parallel limits cost nothing.** Both fingers over one table move with the same
//!   joints, so their limits are nearly parallel. Hildreth's dual coordinate ascent, the
//!   textbook projection, zig-zags between such limits: tried first, it ended more than half
//!   of the guard's slides in the traced campaign misses still outside a limit after 2000
//!   sweeps. The active set holds one of the two and the other never blocks.
//! - **It is small and dense.** A guard step has ≤ 10 joints and a handful of limits that
//!   matter; each iteration solves a system the size of the active set. Clarabel, an
//!   interior-point QP solver, gave the same answers to 1e-6 but took 106 µs a solve (median,
//!   13 iterations of a sparse factorisation), which took the safety layer's p99 from 49 to
//!   297 µs a tick on assist6 (2026-12-25; the aim is 100). OSQP and Clarabel are built for
//!   large sparse problems; the dense active-set solvers of the field (quadprog) are GPL.

use nalgebra::{DMatrix, DVector};

/// One linear limit on the step: `normal · x ≥ bound`.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfSpace {
    /// The limit's normal (one entry per joint).
    pub normal: DVector<f64>,
    /// The least `normal · x` allowed.
    pub bound: f64,
}

/// A step shorter than this share of the step asked for is no step (the active set's
/// optimum has been reached).
const NO_STEP: f64 = 1e-12;
/// A step whose cosine with a row is above minus this runs along the row.
const PARALLEL: f64 = 1e-9;
/// A multiplier above this (negated, in units of the step) keeps its limit in the active set.
const DROP_BELOW: f64 = -1e-12;

/// The nearest `x` to `step` with every `limit` kept and each entry within `lo..=hi` (each
/// range must hold 0, and every bound be ≤ 0, so that `x = 0` keeps them all). Exact up to
/// rounding when the active-set method converges; after `4 × (limits + 2 × entries)`
/// iterations (cycling, which degenerate limits allow in principle) the last iterate, which
/// keeps every limit too.
pub fn least_change(
    step: &DVector<f64>,
    limits: &[HalfSpace],
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> DVector<f64> {
    let n = step.len();
    let rows = rows(limits, lo, hi);
    let scale = step.norm();
    let mut x = DVector::zeros(n);
    if scale <= 0.0 {
        return x;
    }
    let mut active: Vec<usize> = Vec::new();
    for _ in 0..4 * rows.len() {
        let (p, lambda) = match toward(step, &x, &rows, &active) {
            Some(found) => found,
            None => break,
        };
        if p.norm() <= NO_STEP * scale {
            // At the optimum on the active set: done unless a limit in it pulls x back in.
            let worst = (0..lambda.len())
                .filter(|&i| lambda[i] < DROP_BELOW * scale)
                .min_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
            match worst {
                Some(i) => {
                    active.remove(i);
                    continue;
                }
                None => break,
            }
        }
        // The longest share of `p` that keeps every limit not in the active set.
        let mut alpha = 1.0;
        let mut blocking = None;
        let length = p.norm();
        for (k, (r, c)) in rows.iter().enumerate() {
            // A row the step runs along within rounding does not block it: such a row is in
            // the active rows' span (a fixed joint's two box sides, one already held).
            let along = r.dot(&p);
            if active.contains(&k) || along >= -PARALLEL * r.norm() * length {
                continue;
            }
            let room = ((c - r.dot(&x)) / along).max(0.0);
            if room < alpha {
                alpha = room;
                blocking = Some(k);
            }
        }
        x.axpy(alpha, &p, 1.0);
        if let Some(k) = blocking {
            active.push(k);
        }
    }
    x
}

/// Every limit as a row `r · x ≥ c`: the half-spaces, then the box's sides.
fn rows(limits: &[HalfSpace], lo: &DVector<f64>, hi: &DVector<f64>) -> Vec<(DVector<f64>, f64)> {
    let n = lo.len();
    let mut rows: Vec<(DVector<f64>, f64)> =
        limits.iter().map(|l| (l.normal.clone(), l.bound)).collect();
    for j in 0..n {
        let unit = DVector::from_fn(n, |i, _| if i == j { 1.0 } else { 0.0 });
        rows.push((-&unit, -hi[j]));
        rows.push((unit, lo[j]));
    }
    rows
}

/// From `x`, the step to the nearest point to `step` on the active rows' planes, and the
/// active rows' multipliers there (`x + p − step = Σ λ rᵀ`). `None` where the active rows are
/// (numerically) dependent.
fn toward(
    step: &DVector<f64>,
    x: &DVector<f64>,
    rows: &[(DVector<f64>, f64)],
    active: &[usize],
) -> Option<(DVector<f64>, DVector<f64>)> {
    let g = step - x;
    if active.is_empty() {
        return Some((g, DVector::zeros(0)));
    }
    let n = step.len();
    let a = DMatrix::from_fn(active.len(), n, |i, j| rows[active[i]].0[j]);
    let gram = &a * a.transpose();
    let mu = gram.cholesky()?.solve(&(&a * &g));
    let p = &g - a.transpose() * &mu;
    Some((p, -mu))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    /// The oracle: every subset of the limits (box sides included) taken as equalities, the
    /// nearest point on each found by solving its KKT system, and the nearest of those that
    /// keeps every limit. Exponential, exact, and sharing nothing with the active-set
    /// iteration but the optimality conditions.
    fn by_enumeration(step: &DVector<f64>, rows: &[(DVector<f64>, f64)]) -> DVector<f64> {
        let n = step.len();
        let mut best: Option<DVector<f64>> = None;
        for mask in 0u32..(1 << rows.len()) {
            let active: Vec<&(DVector<f64>, f64)> = (0..rows.len())
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| &rows[i])
                .collect();
            if active.len() > n {
                continue;
            }
            let x = if active.is_empty() {
                step.clone()
            } else {
                // x = step + Aᵀλ with A x = b: (A Aᵀ) λ = b − A step.
                let a = DMatrix::from_fn(active.len(), n, |i, j| active[i].0[j]);
                let b = DVector::from_iterator(active.len(), active.iter().map(|r| r.1));
                let gram = &a * a.transpose();
                let Some(lambda) = gram.lu().solve(&(b - &a * step)) else {
                    continue;
                };
                step + a.transpose() * lambda
            };
            let keeps = rows.iter().all(|(a, b)| a.dot(&x) >= b - 1e-9);
            if keeps
                && best
                    .as_ref()
                    .is_none_or(|y| (&x - step).norm() < (y - step).norm())
            {
                best = Some(x);
            }
        }
        best.expect("x = 0 keeps every limit")
    }

    fn keeps(x: &DVector<f64>, limits: &[HalfSpace], lo: &DVector<f64>, hi: &DVector<f64>) -> bool {
        limits.iter().all(|l| l.normal.dot(x) >= l.bound - 1e-12)
            && (0..x.len()).all(|j| x[j] >= lo[j] - 1e-12 && x[j] <= hi[j] + 1e-12)
    }

    #[test]
    fn the_projection_is_the_nearest_point_that_keeps_every_limit() {
        let mut rng = SmallRng::seed_from_u64(29);
        let n = 4;
        for trial in 0..400 {
            let step = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
            let mut limits: Vec<HalfSpace> = (0..rng.random_range(1..4))
                .map(|_| HalfSpace {
                    normal: DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0)),
                    bound: -rng.random_range(0.0..0.3),
                })
                .collect();
            // Half the trials add a limit nearly parallel to the first, as two fingers over
            // one table give.
            if trial % 2 == 1 {
                let first = limits[0].clone();
                limits.push(HalfSpace {
                    normal: first.normal.map(|v| v + rng.random_range(-1e-6..1e-6)),
                    bound: first.bound * rng.random_range(0.0..1.0),
                });
            }
            // Some entries may not move at all, the others one way only (as the guard's box).
            let lo = DVector::from_fn(n, |_, _| {
                -rng.random_range(0.0..1.0) * rng.random_range(0..2) as f64
            });
            let hi = DVector::from_fn(n, |_, _| rng.random_range(0.0..1.0));
            let x = least_change(&step, &limits, &lo, &hi);
            assert!(
                keeps(&x, &limits, &lo, &hi),
                "trial {trial}: {x} breaks a limit"
            );
            let oracle = by_enumeration(&step, &rows(&limits, &lo, &hi));
            let (ours, best) = ((&x - &step).norm(), (&oracle - &step).norm());
            assert!(
                ours <= best + 1e-9,
                "trial {trial}: {ours} from the step against the oracle's {best}"
            );
            // Nearly parallel limits may leave the nearest point ill-determined along them,
            // not its distance; elsewhere the point is the oracle's.
            if trial % 2 == 0 {
                assert!(
                    (&x - &oracle).norm() < 1e-9,
                    "trial {trial}: {x} against {oracle}"
                );
            }
        }
    }

    #[test]
    fn a_step_into_a_wall_slides_along_it() {
        // Down and sideways into a floor that may not come nearer: the sideways part is kept.
        let step = DVector::from_vec(vec![0.3, -0.4]);
        let floor = HalfSpace {
            normal: DVector::from_vec(vec![0.0, 1.0]),
            bound: 0.0,
        };
        let wide = DVector::from_vec(vec![1.0, 1.0]);
        let x = least_change(&step, std::slice::from_ref(&floor), &-&wide, &wide);
        assert!((x[0] - 0.3).abs() < 1e-12 && x[1].abs() < 1e-12, "{x}");
        // Into a corner of two walls, nothing is left; a step already kept is unchanged.
        let wall = HalfSpace {
            normal: DVector::from_vec(vec![-1.0, 0.0]),
            bound: 0.0,
        };
        let x = least_change(&step, &[floor.clone(), wall], &-&wide, &wide);
        assert!(x.norm() < 1e-12, "{x}");
        let up = DVector::from_vec(vec![0.3, 0.4]);
        assert_eq!(least_change(&up, &[floor], &-&wide, &wide), up);
    }
}
