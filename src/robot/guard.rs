//! The clearance guard: each control tick, the step of the arm's joint targets is scaled down as
//! any pair it brings nearer approaches its margin, and held at the margin, never past it.
//!
//! Per pair (see [`super::clearance`]), a velocity damper (Faverjon and Tournassoud's): within
//! the slow-down zone a pair may come nearer at most at `approach_speed × (d − margin) /
//! slow_zone`, so the approach slows smoothly and stops at the margin (exponentially: each tick
//! takes the same share of what is left), and the speed allowed is continuous in the distance
//! (a pair that starts to close in deep inside the zone is slowed, not stopped dead). A step
//! that brings a pair nearer faster is scaled down to that speed. A step that takes a pair
//! away, or keeps its distance, is not limited, so an arm held at its margin can always move
//! out. A pair already inside its margin
//! (a shape that starts there, or a target that moved) may not get nearer. The scaled step is
//! then checked at its end: where a pair the step brings nearer ends inside its margin (a
//! step's middle is not the line between its ends in Cartesian space), the step is halved
//! until none does, or not taken.
//!
//! The gripper's shapes keep their own, smaller margin from a work surface (the table; 5 mm by
//! default): the fingers grasp on it. From everything else (the floor, keep-outs around the
//! person) the whole arm keeps the full margin.
//!
//! The trade-off: the guard works on the joint targets, so the arm, which lags them by its
//! tracking error, can come nearer than the margin by that error (a few mm at the tool when
//! slowing down) but not into what it keeps clear of.

use std::collections::BTreeMap;

use super::clearance::{ClearanceModel, Obstacle, Pair, PairDistance};
use super::{Robot, RobotError};

/// The guard's distances (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardConfig {
    /// Kept between the arm's links and every obstacle.
    pub margin: f64,
    /// Kept between the gripper's links and a work surface (the table): smaller, since the
    /// fingers grasp on it.
    pub gripper_margin: f64,
    /// Kept between the arm's own non-adjacent links.
    pub own_margin: f64,
    /// Beyond the margin, the zone in which motion towards it slows down.
    pub slow_zone: f64,
    /// The fastest any pair may come nearer, at the slow-down zone's outer edge (m/s).
    pub approach_speed: f64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            margin: 0.02,
            gripper_margin: 0.005,
            own_margin: 0.01,
            slow_zone: 0.05,
            approach_speed: 0.5,
        }
    }
}

/// What the guard did to one step.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardStep {
    /// The share of the proposed step taken (1: all of it, 0: held).
    pub scale: f64,
    /// The pair that limited the step, its two sides' names and its distance at the step's
    /// start (m), when one did.
    pub limited_by: Option<(String, String, f64)>,
}

/// Scales joint-target steps by clearance (see the module's doc).
pub struct Guard {
    robot: Robot,
    model: ClearanceModel,
    obstacles: Vec<Obstacle>,
    config: GuardConfig,
    /// The distances at the joints the last step ended at: the next tick's step starts there,
    /// so its start needs no query (one clearance query per unlimited tick instead of two).
    last_end: Option<(Vec<f64>, Distances)>,
}

/// Each pair's distance within the cutoff.
type Distances = BTreeMap<Pair, f64>;

/// Halvings of a step whose end is inside a margin before it is not taken.
const HALVINGS: usize = 6;
/// The longest joint motion (rad or m) guarded as one piece: about 1 cm at the tool of a
/// 0.5 m arm. A session's steps are shorter (the slew limit: 2 rad/s × 10 ms = 0.02 rad).
pub const MAX_SUBSTEP: f64 = 0.02;

impl Guard {
    /// A guard for `robot` keeping clear of `obstacles` (in its base frame).
    pub fn new(
        robot: &Robot,
        obstacles: Vec<Obstacle>,
        config: GuardConfig,
    ) -> Result<Self, RobotError> {
        Ok(Self {
            robot: robot.clone(),
            model: ClearanceModel::new(robot)?,
            obstacles,
            config,
            last_end: None,
        })
    }

    /// The clearance model (shapes and own pairs).
    pub fn model(&self) -> &ClearanceModel {
        &self.model
    }

    /// The obstacles kept clear of.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The joint targets to take instead of `to` when they are at `from` over a tick of `dt`
    /// seconds, and what the guard did. Both are the arm's joints then the fingers' (config
    /// order): the fingers' motion is guarded with the arm's, so closing cannot push them into
    /// a keep-out either. A step longer than
    /// [`MAX_SUBSTEP`] in any joint is taken in pieces, each guarded, up to the first one
    /// limited: a long step's ends can both be clear with the arm passing through something
    /// between them.
    pub fn step(
        &mut self,
        from: &[f64],
        to: &[f64],
        dt: f64,
    ) -> Result<(Vec<f64>, GuardStep), RobotError> {
        let longest = from
            .iter()
            .zip(to)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let pieces = (longest / MAX_SUBSTEP).ceil().max(1.0) as usize;
        let mut q = from.to_vec();
        let mut at_q = match self.last_end.take() {
            Some((end, distances)) if end == from => distances,
            _ => self.distances(from)?,
        };
        let mut taken = 0.0;
        for k in 1..=pieces {
            let s = k as f64 / pieces as f64;
            let goal: Vec<f64> = from.iter().zip(to).map(|(a, b)| a + s * (b - a)).collect();
            let (next, piece, at_next) = self.substep(&q, &goal, dt / pieces as f64, at_q)?;
            q = next;
            at_q = at_next;
            taken += piece.scale / pieces as f64;
            if piece.scale < 1.0 {
                self.last_end = Some((q.clone(), at_q));
                let step = GuardStep {
                    scale: taken,
                    ..piece
                };
                return Ok((q, step));
            }
        }
        self.last_end = Some((q.clone(), at_q));
        let step = GuardStep {
            scale: 1.0,
            limited_by: None,
        };
        Ok((q, step))
    }

    /// Each pair's distance at joints `q` (arm then fingers) within the slow-down cutoff.
    fn distances(&self, q: &[f64]) -> Result<Distances, RobotError> {
        let n_arm = self.robot.config.arm_joints.len().min(q.len());
        let dofs = self.robot.dof_vector(&q[..n_arm], &q[n_arm..]);
        let pairs = self
            .model
            .pairs(&self.robot, &dofs, &self.obstacles, self.cutoff())?;
        Ok(pairs
            .into_iter()
            .map(|PairDistance { pair, distance }| (pair, distance))
            .collect())
    }

    fn cutoff(&self) -> f64 {
        self.config.margin.max(self.config.own_margin) + self.config.slow_zone
    }

    /// One piece of a step (see [`Guard::step`]) from `from`, where the distances are
    /// `before`; also the distances where it ends.
    fn substep(
        &self,
        from: &[f64],
        to: &[f64],
        dt: f64,
        before: Distances,
    ) -> Result<(Vec<f64>, GuardStep, Distances), RobotError> {
        let cutoff = self.cutoff();
        let at = |q: &[f64]| self.distances(q);
        let after = at(to)?;
        let margin = |pair: Pair| match pair {
            Pair::Obstacle { obstacle, .. }
                if self.model.is_gripper(pair) && self.obstacles[obstacle].work_surface =>
            {
                self.config.gripper_margin
            }
            Pair::Obstacle { .. } => self.config.margin,
            Pair::Own(_) => self.config.own_margin,
        };
        // The damper: the least share of the step that keeps every pair's approach within its
        // allowed speed (the distance taken as linear along the step; the end check follows).
        // Pairs in a fixed order, so that the pair reported is the same on every run.
        let mut scale = 1.0_f64;
        let mut limited_by = None;
        let c = &self.config;
        for (&pair, &d1) in &after {
            let d0 = before.get(&pair).copied().unwrap_or(cutoff);
            let room = ((d0 - margin(pair)) / c.slow_zone).clamp(0.0, 1.0);
            let allowed = c.approach_speed * dt * room;
            if d0 - d1 <= allowed {
                continue;
            }
            let share = allowed / (d0 - d1);
            if share < scale {
                scale = share;
                limited_by = Some((pair, d0));
            }
        }
        let lerp =
            |s: f64| -> Vec<f64> { from.iter().zip(to).map(|(a, b)| a + s * (b - a)).collect() };
        // The end check: no pair the step brings nearer ends inside its margin (or, already
        // inside, nearer than it was).
        let mut end = None;
        // A whole step ends where `after` was measured: no second query for it.
        let mut whole = Some(after);
        for _ in 0..=HALVINGS {
            if scale <= 0.0 {
                break;
            }
            let measured = match whole.take() {
                Some(after) if scale == 1.0 => after,
                _ => at(&lerp(scale))?,
            };
            let inside = measured.iter().find(|&(&pair, &d)| {
                let d0 = before.get(&pair).copied().unwrap_or(cutoff);
                d < d0 && d < margin(pair).min(d0)
            });
            match inside {
                None => {
                    end = Some(measured);
                    break;
                }
                Some((&pair, _)) => {
                    scale *= 0.5;
                    limited_by = Some((pair, before.get(&pair).copied().unwrap_or(cutoff)));
                }
            }
        }
        if end.is_none() || scale < 1.0 / (1 << HALVINGS) as f64 {
            scale = 0.0;
        }
        let limited_by = limited_by.filter(|_| scale < 1.0).map(|(pair, d0)| {
            let (a, b) = self.model.names(pair, &self.obstacles);
            (a.to_string(), b.to_string(), d0)
        });
        // Held: it ends where it started.
        let end = match end {
            Some(end) if scale > 0.0 => end,
            _ => before,
        };
        Ok((lerp(scale), GuardStep { scale, limited_by }, end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Pose;
    use rapier3d::math::Vector;
    use rapier3d::parry::shape::{Cuboid, SharedShape};

    fn slab(top: f64) -> Obstacle {
        Obstacle {
            name: "slab".into(),
            shape: SharedShape::new(Cuboid::new(Vector::new(5.0, 5.0, 0.5))),
            base_from_obstacle: Pose::translation(0.0, 0.0, top - 0.5),
            work_surface: true,
        }
    }

    /// The arm links' (not the gripper's) and the gripper's nearest distances to the guard's
    /// obstacles at arm joints `q`.
    fn distances(guard: &Guard, q: &[f64]) -> (f64, f64) {
        let robot = &guard.robot;
        let n = robot.config.arm_joints.len();
        let dofs = robot.dof_vector(&q[..n], &q[n..]);
        let c = guard
            .model
            .query(robot, &dofs, &guard.obstacles, 100.0)
            .unwrap();
        let d =
            |n: Option<crate::robot::clearance::Nearest>| n.map_or(f64::INFINITY, |n| n.distance);
        (d(c.arm), d(c.gripper))
    }

    /// The nearest of both.
    fn arm_distance(guard: &Guard, q: &[f64]) -> f64 {
        let (a, g) = distances(guard, q);
        a.min(g)
    }

    #[test]
    fn driving_the_arm_down_stops_it_at_the_margin_and_lets_it_back_up() {
        let robot = Robot::default_arm().unwrap();
        let home = [robot.config.home.clone(), robot.config.gripper.open.clone()].concat();
        // A slab 5 cm below the arm's lowest shape at home.
        let probe = Guard::new(&robot, vec![slab(-10.0)], GuardConfig::default()).unwrap();
        let top = arm_distance(&probe, &home) - 10.0 - 0.05;
        let mut guard = Guard::new(&robot, vec![slab(top)], GuardConfig::default()).unwrap();
        assert!((arm_distance(&guard, &home) - 0.05).abs() < 1e-3);
        // Each tick asks for the shoulder to pitch down by 0.01 rad (about 5 mm at the wrist).
        let shoulder = 1;
        let mut q = home.clone();
        let mut nearest = Vec::new();
        let mut shoulder_path = vec![q[shoulder]];
        for _ in 0..400 {
            let mut to = q.clone();
            to[shoulder] += 0.01;
            let (next, _) = guard.step(&q, &to, 0.01).unwrap();
            q = next;
            nearest.push(distances(&guard, &q));
            shoulder_path.push(q[shoulder]);
        }
        let c = GuardConfig::default();
        let least_arm = nearest.iter().map(|d| d.0).fold(f64::INFINITY, f64::min);
        let least_gripper = nearest.iter().map(|d| d.1).fold(f64::INFINITY, f64::min);
        assert!(
            least_arm >= c.margin - 1e-4,
            "the arm came within {least_arm:.4} m"
        );
        assert!(
            least_gripper >= c.gripper_margin - 1e-4,
            "the gripper came within {least_gripper:.4} m"
        );
        // It stopped at one of the margins, not short of them.
        let (arm, gripper) = *nearest.last().unwrap();
        assert!(
            arm < c.margin + 1e-3 || gripper < c.gripper_margin + 1e-3,
            "stopped at {arm:.4} / {gripper:.4} m"
        );
        // Slowing, then holding: the shoulder's steps shrink to nothing, never stopping dead
        // from full speed in one tick.
        let steps: Vec<f64> = shoulder_path.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|s| (-1e-12..=0.01 + 1e-12).contains(s)));
        assert!(
            steps[0] > 0.009 && *steps.last().unwrap() < 1e-4,
            "{:?}",
            &steps[..5]
        );
        let biggest_drop = steps.windows(2).map(|w| w[0] - w[1]).fold(0.0, f64::max);
        assert!(
            biggest_drop < 0.005,
            "a step fell by {biggest_drop} rad in one tick"
        );
        // Held at the margin, the arm can still back away.
        let mut up = q.clone();
        up[shoulder] -= 0.02;
        let (back, step) = guard.step(&q, &up, 0.01).unwrap();
        assert!(step.scale > 0.1, "{step:?}");
        assert!(distances(&guard, &back).1 > gripper + 1e-3);
    }

    #[test]
    fn a_step_into_the_margin_in_one_tick_is_cut_short() {
        let robot = Robot::default_arm().unwrap();
        let home = [robot.config.home.clone(), robot.config.gripper.open.clone()].concat();
        let probe = Guard::new(&robot, vec![slab(-10.0)], GuardConfig::default()).unwrap();
        let top = arm_distance(&probe, &home) - 10.0 - 0.03;
        let mut guard = Guard::new(&robot, vec![slab(top)], GuardConfig::default()).unwrap();
        // One big step that would sink the arm 20 cm into the slab.
        let mut to = home.clone();
        to[1] += 0.6;
        let (q, step) = guard.step(&home, &to, 0.01).unwrap();
        assert!(step.scale < 1.0, "{step:?}");
        let (arm, gripper) = distances(&guard, &q);
        assert!(
            arm >= 0.02 - 1e-4 && gripper >= 0.005 - 1e-4,
            "{arm} {gripper}"
        );
        let (link, other, _) = step.limited_by.unwrap();
        assert_eq!(other, "slab");
        assert!(!link.is_empty());
    }
}
