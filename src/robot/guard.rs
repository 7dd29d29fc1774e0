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
//! With `slide` on (the default), a step the damper limits is first replaced by the nearest
//! step that keeps the damper's limits, linearised at the step's start ([`super::slide`]),
//! when that goes farther along the step asked for: the part of the step into a margin is
//! taken out and the part along it kept, so a target a little inside a margin and to the side
//! still moves the arm sideways. Scaling alone held such an arm still, sideways part and all.
//! The slid step goes through the same damper and end check. The trade-off is cost on the
//! ticks it runs: a measurement of the nearby pairs per joint the step moves (docs/safety.md).
//!
//! The gripper's shapes keep their own, smaller margin from a work surface (the table; 5 mm by
//! default): the fingers grasp on it. From everything else (the floor, keep-outs around the
//! person) the whole arm keeps the full margin.
//!
//! The trade-off: the guard works on the joint targets, so the arm, which lags them by its
//! tracking error, can come nearer than the margin by that error (a few mm at the tool when
//! slowing down) but not into what it keeps clear of.

use std::collections::BTreeMap;

use nalgebra::DVector;

use super::clearance::{ClearanceModel, Obstacle, Pair, PairDistance};
use super::slide::{HalfSpace, least_change};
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
    /// Whether a limited step slides along what limits it instead of only shrinking.
    pub slide: bool,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            margin: 0.02,
            gripper_margin: 0.005,
            own_margin: 0.01,
            slow_zone: 0.05,
            approach_speed: 0.5,
            slide: true,
        }
    }
}

/// What the guard did to one step.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardStep {
    /// How far the step taken went along the one proposed, as a share of it (1: all of it,
    /// 0: held). A slid step can go most of the way along while turned off it.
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
/// Within this of its margin (m) a pair limits the slide whichever way the step takes it.
const SLIDE_NEAR: f64 = 0.01;
/// The joint nudge (rad or m) of the distances' forward differences: 50 µm at the tool of a
/// 0.5 m arm, well above the distances' rounding and well below their curvature.
const GRADIENT_STEP: f64 = 1e-4;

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

    /// The independent joint values of joints `q` (arm then fingers).
    fn dofs(&self, q: &[f64]) -> Vec<f64> {
        let n_arm = self.robot.config.arm_joints.len().min(q.len());
        self.robot.dof_vector(&q[..n_arm], &q[n_arm..])
    }

    /// Each pair's distance at joints `q` (arm then fingers) within the slow-down cutoff.
    fn distances(&self, q: &[f64]) -> Result<Distances, RobotError> {
        let pairs = self
            .model
            .pairs(&self.robot, &self.dofs(q), &self.obstacles, self.cutoff())?;
        Ok(pairs
            .into_iter()
            .map(|PairDistance { pair, distance }| (pair, distance))
            .collect())
    }

    fn cutoff(&self) -> f64 {
        self.config.margin.max(self.config.own_margin) + self.config.slow_zone
    }

    /// The least distance `pair` must keep from what it is near.
    fn margin(&self, pair: Pair) -> f64 {
        match pair {
            Pair::Obstacle { obstacle, .. }
                if self.model.is_gripper(pair) && self.obstacles[obstacle].work_surface =>
            {
                self.config.gripper_margin
            }
            Pair::Obstacle { .. } => self.config.margin,
            Pair::Own(_) => self.config.own_margin,
        }
    }

    /// How much nearer `pair`, `d0` apart, may come over a tick of `dt` (the damper, m).
    fn allowed(&self, pair: Pair, d0: f64, dt: f64) -> f64 {
        let c = &self.config;
        let room = ((d0 - self.margin(pair)) / c.slow_zone).clamp(0.0, 1.0);
        c.approach_speed * dt * room
    }

    /// The damper: the least share of the step from distances `before` to `after` that keeps
    /// every pair's approach within its allowed speed (the distance taken as linear along the
    /// step; the end check follows), and the pair that set it. Pairs in a fixed order, so that
    /// the pair reported is the same on every run.
    fn damper(&self, before: &Distances, after: &Distances, dt: f64) -> (f64, Option<(Pair, f64)>) {
        let cutoff = self.cutoff();
        let mut scale = 1.0_f64;
        let mut limited_by = None;
        for (&pair, &d1) in after {
            let d0 = before.get(&pair).copied().unwrap_or(cutoff);
            let allowed = self.allowed(pair, d0, dt);
            if d0 - d1 <= allowed {
                continue;
            }
            let share = allowed / (d0 - d1);
            if share < scale {
                scale = share;
                limited_by = Some((pair, d0));
            }
        }
        (scale, limited_by)
    }

    /// The step from `from` to `to` slid along what limits it: the nearest step that keeps
    /// the damper's limit of every pair the step brings nearer (`before` to `after`), each
    /// linearised at `from` (the distances' gradients by forward differences, those pairs
    /// alone measured once per joint), with no joint moving farther, or the other way, than
    /// it was asked to (so the slide never breaks the speed and acceleration limits the step
    /// was already within). A pair more than [`SLIDE_NEAR`] from its margin that the step
    /// takes away, or brings nearer at under half its allowed speed, is left out; should the
    /// slid step bring it nearer faster, the damper, which measures the slid step again,
    /// limits it.
    fn slid(
        &self,
        from: &[f64],
        to: &[f64],
        dt: f64,
        (before, after): (&Distances, &Distances),
    ) -> Result<Vec<f64>, RobotError> {
        let n = from.len();
        // A pair near its margin may be the one a slide turns toward (the other finger, as
        // the step turns the hand); farther out, a pair closing in at under half its allowed
        // speed is far from limiting the step, and a slid step, never longer, rarely makes it.
        let nearing: Vec<(Pair, f64)> = before
            .iter()
            .filter(|&(&pair, &d0)| {
                d0 < self.margin(pair) + SLIDE_NEAR
                    || after.get(&pair).is_some_and(|d1| {
                        d0 - d1 > 0.0 && d0 - d1 >= 0.5 * self.allowed(pair, d0, dt)
                    })
            })
            .map(|(&pair, &d0)| (pair, d0))
            .collect();
        let pairs: Vec<Pair> = nearing.iter().map(|&(pair, _)| pair).collect();
        let step = DVector::from_iterator(n, from.iter().zip(to).map(|(a, b)| b - a));
        let mut normals = vec![DVector::zeros(n); pairs.len()];
        let mut q = from.to_vec();
        // A joint the step does not move stays put in the slide (its box is 0 alone), so
        // its gradient is not needed.
        for j in (0..n).filter(|&j| step[j] != 0.0) {
            q[j] = from[j] + GRADIENT_STEP;
            let nudged =
                self.model
                    .distances_of(&self.robot, &self.dofs(&q), &self.obstacles, &pairs)?;
            q[j] = from[j];
            for ((normal, d1), &(_, d0)) in normals.iter_mut().zip(nudged).zip(&nearing) {
                normal[j] = (d1.unwrap_or(d0) - d0) / GRADIENT_STEP;
            }
        }
        let limits: Vec<HalfSpace> = normals
            .into_iter()
            .zip(&nearing)
            .map(|(normal, &(pair, d0))| HalfSpace {
                normal,
                bound: -self.allowed(pair, d0, dt),
            })
            .collect();
        let lo = step.map(|s| s.min(0.0));
        let hi = step.map(|s| s.max(0.0));
        let x = least_change(&step, &limits, &lo, &hi);
        Ok(from.iter().zip(x.iter()).map(|(a, d)| a + d).collect())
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
        let mut after = self.distances(to)?;
        let (mut scale, mut limited_by) = self.damper(&before, &after, dt);
        let mut to = to.to_vec();
        // How far the whole (slid) step goes along the one proposed, as a share of it.
        let mut along = 1.0;
        // Every limited step slides, not only a held one: an arm that slides from the first
        // slowed step comes down along the table, where one scaled until held can end with
        // both fingers at the margin and no joint motion asked for that keeps them there
        // (only sliding below a quarter of the step, 3 of 11 traced trials the slide freed
        // were trapped again).
        if self.config.slide && scale < 1.0 {
            let slid = self.slid(from, &to, dt, (&before, &after))?;
            let at_slid = self.distances(&slid)?;
            let (slid_scale, slid_by) = self.damper(&before, &at_slid, dt);
            let slid_along = share_along(from, &to, &slid);
            if slid_scale * slid_along > scale {
                to = slid;
                after = at_slid;
                scale = slid_scale;
                along = slid_along;
                limited_by = slid_by.or(limited_by);
            }
        }
        let lerp =
            |s: f64| -> Vec<f64> { from.iter().zip(&to).map(|(a, b)| a + s * (b - a)).collect() };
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
                _ => self.distances(&lerp(scale))?,
            };
            let inside = measured.iter().find(|&(&pair, &d)| {
                let d0 = before.get(&pair).copied().unwrap_or(cutoff);
                d < d0 && d < self.margin(pair).min(d0)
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
        let taken = (scale * along).clamp(0.0, 1.0);
        let limited_by = limited_by.filter(|_| taken < 1.0).map(|(pair, d0)| {
            let (a, b) = self.model.names(pair, &self.obstacles);
            (a.to_string(), b.to_string(), d0)
        });
        // Held: it ends where it started.
        let end = match end {
            Some(end) if scale > 0.0 => end,
            _ => before,
        };
        let step = GuardStep {
            scale: taken,
            limited_by,
        };
        Ok((lerp(scale), step, end))
    }
}

/// How far the step from `from` to `taken` goes along the one from `from` to `asked`, as a
/// share of the latter's length.
fn share_along(from: &[f64], asked: &[f64], taken: &[f64]) -> f64 {
    let (mut dot, mut length2) = (0.0, 0.0);
    for ((f, a), t) in from.iter().zip(asked).zip(taken) {
        dot += (a - f) * (t - f);
        length2 += (a - f) * (a - f);
    }
    dot / f64::max(length2, f64::MIN_POSITIVE)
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

    /// The default arm, its joints at home (fingers open), and the height of a slab top `gap`
    /// below its lowest shape there.
    fn over_a_slab(gap: f64) -> (Robot, Vec<f64>, f64) {
        let robot = Robot::default_arm().unwrap();
        let home = [robot.config.home.clone(), robot.config.gripper.open.clone()].concat();
        let probe = Guard::new(&robot, vec![slab(-10.0)], GuardConfig::default()).unwrap();
        let top = arm_distance(&probe, &home) - 10.0 - gap;
        (robot, home, top)
    }

    #[test]
    fn driving_the_arm_down_stops_it_at_the_margin_and_lets_it_back_up() {
        // A slab 5 cm below the arm's lowest shape at home.
        let (robot, home, top) = over_a_slab(0.05);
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
        let (robot, home, top) = over_a_slab(0.03);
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

    #[test]
    fn held_at_the_margin_a_step_down_and_sideways_slides_sideways() {
        let (robot, home, top) = over_a_slab(0.05);
        let guard_with = |slide| {
            let config = GuardConfig {
                slide,
                ..GuardConfig::default()
            };
            Guard::new(&robot, vec![slab(top)], config).unwrap()
        };
        // Pressed down until held at the margin.
        let (shoulder_pan, shoulder) = (0, 1);
        let mut guard = guard_with(true);
        let mut q = home.clone();
        for _ in 0..400 {
            let mut to = q.clone();
            to[shoulder] += 0.01;
            q = guard.step(&q, &to, 0.01).unwrap().0;
        }
        let c = GuardConfig::default();
        let pressed = distances(&guard, &q).1;
        assert!(
            pressed < c.gripper_margin + 1e-3,
            "pressed to {pressed:.4} m"
        );
        // Then each tick asks for more of the same and a turn of the base: the turn is taken,
        // the press is not.
        let press_and_turn = |guard: &mut Guard| {
            let mut at = q.clone();
            let mut least = f64::INFINITY;
            for _ in 0..100 {
                let mut to = at.clone();
                to[shoulder] += 0.01;
                to[shoulder_pan] += 0.005;
                at = guard.step(&at, &to, 0.01).unwrap().0;
                least = least.min(distances(guard, &at).1);
            }
            (
                at[shoulder_pan] - q[shoulder_pan],
                at[shoulder] - q[shoulder],
                least,
            )
        };
        let (turned, pitched, least) = press_and_turn(&mut guard);
        assert!(turned > 0.3, "the base turned {turned:.3} of 0.5 rad");
        assert!(
            pitched < 0.05,
            "the shoulder pitched {pitched:.3} rad further down"
        );
        assert!(
            least >= c.gripper_margin - 1e-4,
            "the gripper came within {least:.4} m"
        );
        // Without the slide the whole step is scaled, so the arm stays held, turn and all.
        let (turned, _, least) = press_and_turn(&mut guard_with(false));
        assert!(
            turned < 0.05,
            "without the slide the base turned {turned:.3} rad"
        );
        assert!(least >= c.gripper_margin - 1e-4);
    }
}
