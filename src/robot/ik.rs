//! Inverse kinematics: a tool pose target → arm joint values.
//!
//! Levenberg–Marquardt (damped least squares with adaptive damping) on a weighted pose error,
//! projected onto the joint limits after every step, warm-started from the given joints, with
//! seeded random restarts when a start gets stuck. It never returns NaN: when the target cannot
//! be reached it returns the closest pose it found (in the weighted error) and says so.

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3, Vector6};
use rand::{Rng, SeedableRng, rngs::SmallRng};

use super::kinematics::Chain;
use super::model::Pose;
pub use crate::teleop::IkWeights;

/// Tuning of [`IkSolver`]: iteration budget, convergence tolerances and random restarts. More
/// restarts rescue bad seeds but cost time on every unreachable target.
#[derive(Clone, Copy, Debug)]
pub struct IkOptions {
    /// Levenberg–Marquardt iterations per start (the warm start and each restart); default 100.
    pub max_iterations: usize,
    /// Converged when the weighted position error is below this (m)…
    pub position_tolerance: f64,
    /// …and the weighted rotation error below this (rad).
    pub rotation_tolerance: f64,
    /// Random restarts tried after the warm start fails.
    pub restarts: usize,
    /// Seed of the restart generator, reseeded on every solve: the same target and start give the
    /// same answer.
    pub seed: u64,
    /// Gain of the secondary task for redundant chains (0: none): once the target is reached,
    /// the joints step this fraction of the way towards mid-range, inside the Jacobian's null
    /// space, so the tool does not move. Keeps a 7-DOF arm's elbow away from its limits over a
    /// long session instead of drifting wherever the warm start left it.
    pub null_space_gain: f64,
    /// Wall-clock budget of one solve (`None`: only the iteration budget): when it runs out the
    /// best pose found so far is returned, marked unreachable if it has not converged. A
    /// control loop wants an answer in time more than a perfect one; a replay wants the same
    /// answer every time, which a clock cannot give, so sessions leave this off and rely on the
    /// bounded iterations of [`IkOptions::tracking`].
    pub time_budget: Option<Duration>,
}

impl IkOptions {
    /// For a control loop following a moving target from the arm's current joints: no random
    /// restarts (a restart lands on whatever branch it finds, and the arm would swing over to
    /// it mid-session), at most 100 iterations, and the null-space pull towards mid-range.
    /// The answer stays on the branch of the start; a target off that branch gets the closest
    /// pose on it.
    pub fn tracking() -> Self {
        Self {
            restarts: 0,
            null_space_gain: 0.05,
            ..Self::default()
        }
    }
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            position_tolerance: 1e-4,
            rotation_tolerance: 1e-3,
            restarts: 40,
            seed: 0x9e37_79b9,
            null_space_gain: 0.0,
            time_budget: None,
        }
    }
}

/// How a session's controller solves IK each tick, kept in a recording's description so a
/// resim solves the same way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IkMode {
    /// [`IkOptions::tracking`]: one branch, no restarts, the null-space pull (version 4 on).
    #[default]
    Tracking,
    /// [`IkOptions::default`]: random restarts whenever the warm start fails, no null-space
    /// pull. How sessions recorded before description version 4 solved, and resimulate.
    Restarts,
}

impl IkMode {
    /// The solver options of this mode.
    pub fn options(self) -> IkOptions {
        match self {
            Self::Tracking => IkOptions::tracking(),
            Self::Restarts => IkOptions::default(),
        }
    }
}

/// Whether an [`IkSolution`] reaches its target within the tolerances.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum IkStatus {
    /// Both weighted errors are below the [`IkOptions`] tolerances.
    Converged,
    /// No joint vector within the limits reaches the target: `q` is the closest found.
    Unreachable,
}

/// The result of one IK solve: finite joint values within the limits, and how close they get.
#[derive(Clone, Debug, serde::Serialize)]
pub struct IkSolution {
    /// Arm joint values (rad or m) in the chain's (`arm_joints`) order, within the URDF limits;
    /// never NaN.
    pub q: Vec<f64>,
    /// Converged, or unreachable with `q` the closest found.
    pub status: IkStatus,
    /// Weighted position error left (m).
    pub position_error: f64,
    /// Weighted rotation error left (rad).
    pub rotation_error: f64,
    /// Levenberg–Marquardt iterations spent, over every start tried.
    pub iterations: usize,
    /// Random restarts used: 0 when the warm start converged, [`IkOptions::restarts`] when none
    /// did.
    pub restarts: usize,
}

impl IkSolution {
    /// Whether `status` is [`IkStatus::Converged`].
    pub fn converged(&self) -> bool {
        self.status == IkStatus::Converged
    }
}

/// Weighted error (target frame) between the current and target tool pose.
///
/// The rotation error is the relative rotation's axis-angle, in the target frame. When exactly
/// one rotation axis is free (weight 0: a top-down grasp that leaves the tool's roll about its
/// own axis free), the twist about that axis is removed first (swing–twist decomposition):
/// otherwise a roll difference near 180° makes the axis-angle of the whole rotation swing
/// wildly, and the constrained axes inherit the noise.
fn weighted_error(
    current: &Pose,
    target: &Pose,
    target_from_base: &Matrix3<f64>,
    w: &IkWeights,
) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dp = target_from_base * dp;
    // The rotation from the current tool frame to the target one, in the current tool frame.
    let relative = current.rotation.inverse() * target.rotation;
    let free: Vec<usize> = (0..3).filter(|&i| w.rotation[i] == 0.0).collect();
    let dr = match free.as_slice() {
        [axis] => {
            // Only the free axis's direction matters: the shortest rotation taking the current
            // axis onto the target's (the swing), moved from the current tool frame into the
            // target frame, where the Jacobian rows are expressed.
            let a = Vector3::ith(*axis, 1.0);
            let swing = UnitQuaternion::rotation_between(&a, &(relative * a))
                .map(|s| s.scaled_axis())
                .unwrap_or_else(|| Vector3::ith((*axis + 1) % 3, std::f64::consts::PI));
            relative.inverse() * swing
        }
        // The axis-angle of the whole relative rotation is the same vector in the current and
        // the target frame (a rotation leaves its own axis in place).
        _ => relative.scaled_axis(),
    };
    Vector6::new(
        dp.x * w.position[0],
        dp.y * w.position[1],
        dp.z * w.position[2],
        dr.x * w.rotation[0],
        dr.y * w.rotation[1],
        dr.z * w.rotation[2],
    )
}

/// Inverse kinematics for one chain: Levenberg–Marquardt on the weighted pose error, projected
/// onto the joint limits, with seeded random restarts; deterministic for given options.
pub struct IkSolver {
    chain: Chain,
    options: IkOptions,
    /// Each joint's mid-range and half range (infinite for an unbounded joint), for the
    /// null-space pull.
    mid: Vec<f64>,
    half: Vec<f64>,
}

struct Attempt {
    q: Vec<f64>,
    cost: f64,
    error: Vector6<f64>,
    iterations: usize,
}

impl IkSolver {
    /// A solver for `chain` (base link to tool frame) with these options.
    pub fn new(chain: Chain, options: IkOptions) -> Self {
        let (mid, half) = chain
            .limits
            .iter()
            .map(|l| {
                if l.is_bounded() {
                    ((l.lower + l.upper) / 2.0, (l.upper - l.lower) / 2.0)
                } else {
                    (0.0, f64::INFINITY)
                }
            })
            .unzip();
        Self {
            chain,
            options,
            mid,
            half,
        }
    }

    /// The chain it solves for; its [`Chain::forward`] gives the `base_from_tool` of a solution.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Solves for `base_from_tool_target`, starting from `q_start` (the arm's current joints).
    pub fn solve(
        &self,
        base_from_tool_target: &Pose,
        weights: &IkWeights,
        q_start: &[f64],
    ) -> IkSolution {
        let n = self.chain.dof();
        let mut start: Vec<f64> = (0..n)
            .map(|i| {
                q_start
                    .get(i)
                    .copied()
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0)
            })
            .collect();
        self.chain.clamp(&mut start);
        let target_ok = base_from_tool_target
            .translation
            .vector
            .iter()
            .all(|v| v.is_finite())
            && base_from_tool_target
                .rotation
                .coords
                .iter()
                .all(|v| v.is_finite());
        if !target_ok {
            let error = Vector6::repeat(f64::INFINITY);
            return self.finish(
                Attempt {
                    q: start,
                    cost: f64::INFINITY,
                    error,
                    iterations: 0,
                },
                0,
                false,
            );
        }
        let deadline = self.options.time_budget.map(|b| Instant::now() + b);
        let mut rng = SmallRng::seed_from_u64(self.options.seed);
        let (mut best, converged) =
            self.descend(base_from_tool_target, weights, start.clone(), deadline);
        let mut total_iterations = best.iterations;
        if converged {
            let best = self.toward_mid_range(base_from_tool_target, weights, best);
            return self.finish(best, 0, true);
        }
        for restart in 1..=self.options.restarts {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                best.iterations = total_iterations;
                return self.finish(best, restart - 1, false);
            }
            for (qi, limits) in start.iter_mut().zip(&self.chain.limits) {
                let (lo, hi) = if limits.is_bounded() {
                    (limits.lower, limits.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                *qi = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
            let (attempt, converged) =
                self.descend(base_from_tool_target, weights, start.clone(), deadline);
            total_iterations += attempt.iterations;
            if converged || attempt.cost < best.cost {
                best = attempt;
            }
            if converged {
                best.iterations = total_iterations;
                return self.finish(best, restart, true);
            }
        }
        best.iterations = total_iterations;
        self.finish(best, self.options.restarts, false)
    }

    /// One damped-least-squares step from `q` towards `target`: Δq = Jᵀ(JJᵀ + λ²I)⁻¹e on the
    /// weighted error, with damping `lambda` (m), the result clamped into the joint limits.
    /// Unlike [`Self::solve`] it does not iterate: near a singularity the damping bounds the
    /// step (|Δq| ≤ |e| / 2λ) where the converged answer may lie on another branch.
    pub fn damped_step(&self, target: &Pose, w: &IkWeights, q: &[f64], lambda: f64) -> Vec<f64> {
        let n = self.chain.dof();
        let mut q: Vec<f64> = q
            .iter()
            .copied()
            .chain(std::iter::repeat(0.0))
            .take(n)
            .collect();
        self.chain.clamp(&mut q);
        let target_from_base = target.rotation.inverse().to_rotation_matrix().into_inner();
        let mut jacobian = DMatrix::zeros(6, n);
        let current = self.chain.forward_with_jacobian(&q, &mut jacobian);
        let error = weighted_error(&current, target, &target_from_base, w);
        if error.iter().any(|v| !v.is_finite()) {
            return q;
        }
        let jw = weighted_jacobian(&jacobian, &target_from_base, &weight_rows(w));
        let mut a = &jw * jw.transpose();
        for i in 0..6 {
            // A tiny floor keeps the unweighted (all-zero) rows invertible.
            a[(i, i)] += lambda * lambda + 1e-12;
        }
        let Some(chol) = a.cholesky() else {
            return q;
        };
        let dq = jw.transpose() * chol.solve(&DVector::from_column_slice(error.as_slice()));
        for (i, qi) in q.iter_mut().enumerate() {
            if dq[i].is_finite() {
                *qi = self.chain.limits[i].clamp(*qi + dq[i]);
            }
        }
        q
    }

    fn finish(&self, a: Attempt, restarts: usize, converged: bool) -> IkSolution {
        let position_error = a.error.fixed_rows::<3>(0).norm();
        let rotation_error = a.error.fixed_rows::<3>(3).norm();
        IkSolution {
            q: a.q,
            status: if converged {
                IkStatus::Converged
            } else {
                IkStatus::Unreachable
            },
            position_error,
            rotation_error,
            iterations: a.iterations,
            restarts,
        }
    }

    fn is_converged(&self, e: &Vector6<f64>) -> bool {
        e.fixed_rows::<3>(0).norm() < self.options.position_tolerance
            && e.fixed_rows::<3>(3).norm() < self.options.rotation_tolerance
    }

    /// One Levenberg–Marquardt descent from `q`, until converged, stuck, out of iterations or
    /// past `deadline`.
    fn descend(
        &self,
        target: &Pose,
        w: &IkWeights,
        mut q: Vec<f64>,
        deadline: Option<Instant>,
    ) -> (Attempt, bool) {
        let n = self.chain.dof();
        let target_from_base = target.rotation.inverse().to_rotation_matrix().into_inner();
        let mut jacobian = DMatrix::zeros(6, n);
        let current = self.chain.forward_with_jacobian(&q, &mut jacobian);
        let mut error = weighted_error(&current, target, &target_from_base, w);
        let mut cost = error.norm_squared();
        let mut lambda = 1e-3;
        let mut trial = vec![0.0; n];
        let wrow = weight_rows(w);
        let mut iterations = 0;
        while iterations < self.options.max_iterations {
            if self.is_converged(&error) || deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            iterations += 1;
            let jw = weighted_jacobian(&jacobian, &target_from_base, &wrow);
            let jt = jw.transpose();
            let gradient: DVector<f64> = &jt * DVector::from_column_slice(error.as_slice());
            let normal = &jt * &jw;
            let mut improved = false;
            while lambda < 1e8 {
                let mut a = normal.clone();
                for i in 0..n {
                    a[(i, i)] += lambda * (1.0 + normal[(i, i)]);
                }
                let Some(chol) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let dq = chol.solve(&gradient);
                if dq.iter().any(|v| !v.is_finite()) {
                    lambda *= 10.0;
                    continue;
                }
                for i in 0..n {
                    trial[i] = self.chain.limits[i].clamp(q[i] + dq[i]);
                }
                let candidate = self.chain.forward(&trial);
                let candidate_error = weighted_error(&candidate, target, &target_from_base, w);
                let candidate_cost = candidate_error.norm_squared();
                if candidate_cost < cost {
                    q.copy_from_slice(&trial);
                    self.chain.forward_with_jacobian(&q, &mut jacobian);
                    error = candidate_error;
                    cost = candidate_cost;
                    lambda = (lambda * 0.3).max(1e-9);
                    improved = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break; // A local minimum (or a limit) that no damping gets out of.
            }
        }
        let converged = self.is_converged(&error);
        (
            Attempt {
                q,
                cost,
                error,
                iterations,
            },
            converged,
        )
    }

    /// For a redundant chain at a converged `best`: one step towards the joints' mid-range
    /// inside the null space of the weighted Jacobian (the tool stays put to first order), then
    /// a few iterations to take the second-order drift back out. Kept only if it still
    /// converges and moves the joints nearer mid-range.
    fn toward_mid_range(&self, target: &Pose, w: &IkWeights, best: Attempt) -> Attempt {
        let gain = self.options.null_space_gain;
        let n = self.chain.dof();
        if gain <= 0.0 || n == 0 {
            return best;
        }
        let target_from_base = target.rotation.inverse().to_rotation_matrix().into_inner();
        let mut jacobian = DMatrix::zeros(6, n);
        self.chain.forward_with_jacobian(&best.q, &mut jacobian);
        let jw = weighted_jacobian(&jacobian, &target_from_base, &weight_rows(w));
        let svd = jw.clone().svd(true, true);
        let rank = svd.singular_values.iter().filter(|s| **s > 1e-6).count();
        if rank >= n {
            return best;
        }
        let Ok(pinv) = svd.pseudo_inverse(1e-6) else {
            return best;
        };
        let (mid, half) = (&self.mid, &self.half);
        let mean_half = half.iter().sum::<f64>() / n as f64;
        // The gradient of Σ ((q − mid) / half)², scaled so a joint of average range moves
        // `gain` of its way to mid-range: tight joints are pulled harder.
        let pull = DVector::from_iterator(
            n,
            (0..n).map(|i| {
                if half[i].is_finite() && half[i] > 0.0 {
                    gain * (mid[i] - best.q[i]) * (mean_half / half[i]).powi(2)
                } else {
                    0.0
                }
            }),
        );
        let projector = DMatrix::identity(n, n) - &pinv * &jw;
        let dq = projector * pull;
        let trial: Vec<f64> = (0..n)
            .map(|i| self.chain.limits[i].clamp(best.q[i] + dq[i]))
            .collect();
        let (moved, converged) = self.descend(target, w, trial, None);
        let spread = |q: &[f64]| -> f64 {
            (0..n)
                .filter(|&i| half[i].is_finite() && half[i] > 0.0)
                .map(|i| ((q[i] - mid[i]) / half[i]).powi(2))
                .sum()
        };
        if converged && spread(&moved.q) < spread(&best.q) {
            Attempt {
                iterations: best.iterations + moved.iterations,
                ..moved
            }
        } else {
            best
        }
    }
}

/// The six rows' weights: position x, y, z, then rotation x, y, z.
pub(super) fn weight_rows(w: &IkWeights) -> [f64; 6] {
    [
        w.position[0],
        w.position[1],
        w.position[2],
        w.rotation[0],
        w.rotation[1],
        w.rotation[2],
    ]
}

/// The Jacobian of the weighted error, in the target frame, from the chain's base-frame one.
fn weighted_jacobian(
    jacobian: &DMatrix<f64>,
    target_from_base: &Matrix3<f64>,
    wrow: &[f64; 6],
) -> DMatrix<f64> {
    let n = jacobian.ncols();
    let mut jw = DMatrix::zeros(6, n);
    for c in 0..n {
        let lin =
            target_from_base * Vector3::new(jacobian[(0, c)], jacobian[(1, c)], jacobian[(2, c)]);
        let ang =
            target_from_base * Vector3::new(jacobian[(3, c)], jacobian[(4, c)], jacobian[(5, c)]);
        for r in 0..3 {
            jw[(r, c)] = lin[r] * wrow[r];
            jw[(r + 3, c)] = ang[r] * wrow[r + 3];
        }
    }
    jw
}
