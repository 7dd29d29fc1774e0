//! Grasp assist (shared autonomy): the goal the hand is heading for, inferred from its motion,
//! and the tool target drawn toward that object by confidence × an authority the user sets.
//!
//! - **Goals** are the graspable objects' centres in the arm's base frame, as the session
//!   started: plain data handed in, never read from the world.
//! - **Belief**: after Dragan and Srinivasa's goal prediction with Euclidean costs, P(g | path)
//!   ∝ exp(−β · (path length + ‖now − g‖ − ‖start − g‖)), in 3D (a descent over a ball is
//!   evidence for it). The path length is common to every goal and cancels, so each goal keeps
//!   the sum of the changes of its distance, discounted by a memory counted in metres of the
//!   user's target's travel, not in seconds: what counts is how the recent motion closed in
//!   on each object. To that half the remaining distance
//!   ‖now − g‖ is added ([`PROXIMITY_WEIGHT`]): the model alone judges by progress, and a hand
//!   that stops 3 cm from one ball and 9 cm from its neighbour had closed in on both about as
//!   much (it read 0.54 against 0.46 in the demo); where the hand stopped is what a user who
//!   stops short means. A hand that pauses (a hover, a descent, a rest) keeps its belief; one that turns
//!   away from a goal loses it within a few centimetres.
//! - **Blend** (predict-then-blend): the target's horizontal position moves toward the likely
//!   goal by α = authority × confidence × pull, where confidence rescales the goal's probability
//!   from chance (1/N) to certainty, and the pull is whole within `capture` of the goal and
//!   falls smoothly to nothing at `reach`. The height is the user's, and so is the grip.
//!
//! Trade-offs:
//! - Javdani et al. (IJRR 2018) found hindsight optimisation over the goals better than
//!   predict-then-blend (faster, less input); it needs a cost-to-go per goal and action, which
//!   a position target without a model of the user does not have. Predict-then-blend is what
//!   can be measured and explained here; the pull's gate by distance keeps it from acting far
//!   from any object, where a wrong guess would cost most.
//! - The blended target is a monotone function of the user's target (it moves the way the hand
//!   moves, never back), and it changes only when the user's target does: a still hand keeps
//!   the arm still, with or without the assist.
//! - When the gripper closes the pull freezes where it was: the object is held where the
//!   assist put the tool, and the hand's motion from then on moves it as before (the offset is
//!   kept, never paid back, so a held object is never dragged). The assist then stays off for
//!   the rest of the session: the goals are where the objects *were*.
//! - The session's start, where the user's target is the arm's home, is taken as a re-anchor:
//!   an object near home does not pull the target off it at the first tick.
//! - A re-anchor (a takeover after a stale glove) restarts the user's target where the tool
//!   is, offset included: the assist then cancels its own offset and lets it back in by
//!   [`super::PAYBACK_SHARE`] of the hand's motion, as a rest's correction is paid back: no
//!   step either way.

use nalgebra::{Translation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::MappingError;
use crate::geometry::Pose;

/// How much the remaining distance weighs beside the motion's progress in the belief: enough
/// that a hand stopped 3 cm from one ball and 9 cm from the next means the first (p > 0.95
/// between two), little enough that turning 4 cm away from a goal hands the belief to the
/// one it turns to (it held the old goal at 0.73 with a weight of 1).
pub const PROXIMITY_WEIGHT: f64 = 0.5;

/// Most goals an assist weighs (a scene's graspable objects).
pub const MAX_GOALS: usize = 16;

/// How strongly and how near the assist draws the target toward the likely object. Authority 0
/// (the default) is off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AssistConfig {
    /// The user's share given to the assist: 0 none … 1 full (the target at the object when
    /// the goal is certain and near).
    pub authority: f64,
    /// Horizontal distance (m) from an object within which the pull is whole.
    pub capture: f64,
    /// Horizontal distance (m) beyond which an object does not pull at all.
    pub reach: f64,
    /// The belief's memory (m of the user's target's travel): motion longer ago weighs
    /// e⁻¹ as much per `memory` travelled since.
    pub memory: f64,
    /// How sharply the belief tells goals apart (β, per metre of approach).
    pub rationality: f64,
}

impl Default for AssistConfig {
    fn default() -> Self {
        Self {
            authority: 0.0,
            // Within a ball's radius plus twice the scatter of an imprecise hand (2.5 cm), the
            // pull is whole: at 3 cm, hands 5–8 cm off were left 2–3 cm short and missed.
            capture: 0.05,
            // A whole ball spacing (12 cm): further out a hand passing by is not pulled.
            reach: 0.12,
            memory: 0.15,
            rationality: 100.0,
        }
    }
}

impl AssistConfig {
    /// Whether the assist acts at all.
    pub fn is_on(&self) -> bool {
        self.authority > 0.0
    }

    pub(super) fn validate(&self) -> Result<(), MappingError> {
        let field = |field, value, wanted| {
            Err(MappingError::Field {
                field,
                value,
                wanted,
            })
        };
        if !(0.0..=1.0).contains(&self.authority) {
            return field("assist.authority", self.authority, "in [0, 1]");
        }
        if !(self.capture.is_finite() && self.capture >= 0.0) {
            return field("assist.capture", self.capture, ">= 0 m");
        }
        if !(self.reach.is_finite() && self.reach > self.capture) {
            return field(
                "assist.reach",
                self.reach,
                "finite and above assist.capture",
            );
        }
        if !(self.memory.is_finite() && self.memory > 0.0) {
            return field("assist.memory", self.memory, "positive (m)");
        }
        if !(self.rationality.is_finite() && self.rationality > 0.0) {
            return field("assist.rationality", self.rationality, "positive (1/m)");
        }
        Ok(())
    }
}

/// What the assist did at one update (`/assist/goal`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AssistState {
    /// Session time (s).
    pub t: f64,
    /// The goals: the objects' centres as the session started (m, base frame; the ball
    /// first, then the scene's other balls).
    pub goals: Vec<[f64; 3]>,
    /// The probability of each goal, in the same order.
    pub belief: Vec<f64>,
    /// The likeliest goal, if one is likelier than the rest.
    pub goal: Option<usize>,
    /// How far the target moved toward that goal (0 none … 1 at it).
    pub blend: f64,
    /// The tool target minus the user's (m, base axes).
    pub offset: [f64; 3],
    /// The gripper has closed: the pull is frozen and the assist is done.
    pub frozen: bool,
}

/// The grasp assist's state: the goals, the belief's costs, and the offset it holds.
#[derive(Clone, Debug)]
pub struct GraspAssist {
    config: AssistConfig,
    /// The objects' centres (m, base frame).
    goals: Vec<Vector3<f64>>,
    /// Per goal: the discounted sum of the changes of its distance from the user's target.
    cost: Vec<f64>,
    last_user: Option<Vector3<f64>>,
    /// Cancels the offset a re-anchor took into the user's target; paid back as the hand
    /// moves. `reanchored` until the update after a re-anchor sets it.
    carry: Vector2<f64>,
    reanchored: bool,
    /// The blend's offset at the last update, and whether the gripper froze it.
    pull: Vector2<f64>,
    frozen: bool,
    state: AssistState,
}

impl GraspAssist {
    /// An assist over `goals` (objects' centres, base frame; at most [`MAX_GOALS`] are
    /// weighed, the rest ignored).
    pub fn new(config: AssistConfig, goals: &[Vector3<f64>]) -> Self {
        let goals: Vec<Vector3<f64>> = goals.iter().take(MAX_GOALS).copied().collect();
        let n = goals.len();
        Self {
            config,
            cost: vec![0.0; n],
            state: AssistState {
                t: 0.0,
                goals: goals.iter().map(|g| (*g).into()).collect(),
                belief: vec![1.0 / n.max(1) as f64; n],
                goal: None,
                blend: 0.0,
                offset: [0.0; 3],
                frozen: false,
            },
            goals,
            last_user: None,
            carry: Vector2::zeros(),
            // The session starts where the user's target is: a pull there would be a step.
            reanchored: true,
            pull: Vector2::zeros(),
            frozen: false,
        }
    }

    /// The state after the latest update.
    pub fn state(&self) -> &AssistState {
        &self.state
    }

    /// The tool target for the user's `user` target at `t`; `gripping` once the gripper is
    /// commanded closed (the pull freezes then, for good).
    pub fn update(&mut self, t: f64, user: &Pose, gripping: bool) -> Pose {
        let here = user.translation.vector;
        let u = here.xy();
        let motion = self.last_user.map_or(0.0, |last| (here - last).norm());
        if let Some(last) = self.last_user.filter(|_| motion > 0.0) {
            let keep = (-motion / self.config.memory).exp();
            for (c, g) in self.cost.iter_mut().zip(&self.goals) {
                *c = keep * *c + (here - g).norm() - (last - g).norm();
            }
        }
        self.last_user = Some(here);
        // The carry is paid back by the whole motion, a descent too.
        let pay = (super::PAYBACK_SHARE * motion).min(self.carry.norm());
        if pay > 0.0 {
            self.carry -= self.carry.normalize() * pay;
        }
        self.frozen |= gripping;
        let belief = self.belief(&here);
        let (goal, blend) = if self.frozen {
            (self.state.goal, self.state.blend)
        } else {
            let (goal, blend, pull) = self.blend(&u, &belief);
            self.pull = pull;
            (goal, blend)
        };
        if std::mem::take(&mut self.reanchored) {
            self.carry = -self.pull;
        }
        let offset = self.pull + self.carry;
        self.state = AssistState {
            t,
            goals: std::mem::take(&mut self.state.goals),
            belief,
            goal,
            blend,
            offset: [offset.x, offset.y, 0.0],
            frozen: self.frozen,
        };
        let mut p = user.translation.vector;
        p.x += offset.x;
        p.y += offset.y;
        Pose::from_parts(Translation3::from(p), user.rotation)
    }

    /// The user's target restarts where the tool is (a takeover), offset included: the next
    /// update cancels the offset it would add and lets it back in as the hand moves; the
    /// belief starts afresh (a held object's pull stays frozen).
    pub fn reanchor(&mut self) {
        self.reanchored = true;
        self.last_user = None;
        self.cost.iter_mut().for_each(|c| *c = 0.0);
    }

    /// Each goal's probability with the user's target at `here`: exp(−β·(cost + distance)),
    /// normalised.
    fn belief(&self, here: &Vector3<f64>) -> Vec<f64> {
        let beta = self.config.rationality;
        let cost: Vec<f64> = self
            .cost
            .iter()
            .zip(&self.goals)
            .map(|(c, g)| c + PROXIMITY_WEIGHT * (here - g).norm())
            .collect();
        let least = cost.iter().copied().fold(f64::INFINITY, f64::min);
        let w: Vec<f64> = cost.iter().map(|c| (-beta * (c - least)).exp()).collect();
        let sum: f64 = w.iter().sum();
        w.iter().map(|w| w / sum).collect()
    }

    /// The likeliest goal, the blend toward it and the offset that blend makes from `u`.
    fn blend(&self, u: &Vector2<f64>, belief: &[f64]) -> (Option<usize>, f64, Vector2<f64>) {
        let n = belief.len();
        let Some((i, p)) = belief
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return (None, 0.0, Vector2::zeros());
        };
        let chance = 1.0 / n as f64;
        let confidence = if n == 1 {
            1.0
        } else {
            ((p - chance) / (1.0 - chance)).clamp(0.0, 1.0)
        };
        if confidence <= 0.0 {
            return (None, 0.0, Vector2::zeros());
        }
        let to_goal = self.goals[i].xy() - u;
        let c = &self.config;
        let x = ((c.reach - to_goal.norm()) / (c.reach - c.capture)).clamp(0.0, 1.0);
        // Smoothstep: no kink where the pull sets in or becomes whole.
        let pull = x * x * (3.0 - 2.0 * x);
        let blend = c.authority * confidence * pull;
        (Some(i), blend, to_goal * blend)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Pose::from_parts(Translation3::new(x, y, z), Default::default())
    }

    fn full() -> AssistConfig {
        AssistConfig {
            authority: 1.0,
            ..AssistConfig::default()
        }
    }

    /// Walks the user's target from `from` to `to` in 1 mm steps, returning the last output.
    fn walk(a: &mut GraspAssist, from: [f64; 2], to: [f64; 2], z: f64) -> Pose {
        let d = Vector2::new(to[0] - from[0], to[1] - from[1]);
        let n = (d.norm() / 0.001).ceil().max(1.0) as usize;
        let mut out = at(from[0], from[1], z);
        for k in 0..=n {
            let p = Vector2::new(from[0], from[1]) + d * (k as f64 / n as f64);
            out = a.update(k as f64 * 0.01, &at(p.x, p.y, z), false);
        }
        out
    }

    #[test]
    fn heading_for_one_of_two_objects_believes_it_and_lands_on_it() {
        let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        // The hand comes from the side and stops 2.5 cm short of the first object.
        let out = walk(&mut a, [0.2, -0.05], [0.475, 0.0], 0.1);
        let s = a.state();
        assert_eq!(s.goal, Some(0));
        assert!(s.belief[0] > 0.95, "belief {:?}", s.belief);
        let miss = (out.translation.vector.xy() - goals[0].xy()).norm();
        assert!(miss < 0.003, "the target lands {miss} m from the object");
        assert_eq!(out.translation.z, 0.1, "the height is the user's");
    }

    #[test]
    fn an_object_near_the_start_does_not_pull_the_target_off_it() {
        let goals = [Vector3::new(0.5, 0.0, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        let first = a.update(0.0, &at(0.46, 0.0, 0.2), false);
        assert_eq!(first.translation, at(0.46, 0.0, 0.2).translation);
        // Moving on (here up and down over the object, 1 m in all), the pull comes in.
        let mut out = first;
        for k in 1..=1000 {
            let z = 0.2 + 0.1 * (k as f64 * 0.0314).sin();
            out = a.update(k as f64 * 0.01, &at(0.49, 0.0, z), false);
        }
        assert!((out.translation.x - 0.5).abs() < 1e-3, "{out:?}");
    }

    #[test]
    fn without_authority_or_far_from_every_object_the_target_is_the_users() {
        let goals = [Vector3::new(0.5, 0.0, 0.0)];
        let mut off = GraspAssist::new(AssistConfig::default(), &goals);
        let out = walk(&mut off, [0.2, 0.0], [0.49, 0.0], 0.1);
        assert!((out.translation.x - 0.49).abs() < 1e-12);
        let mut a = GraspAssist::new(full(), &goals);
        let out = walk(&mut a, [0.2, 0.0], [0.37, 0.0], 0.1);
        assert!(
            (out.translation.x - 0.37).abs() < 1e-12,
            "13 cm away is beyond the reach"
        );
    }

    #[test]
    fn a_still_hand_keeps_the_assisted_target_still() {
        let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        walk(&mut a, [0.2, -0.05], [0.47, 0.01], 0.1);
        let out = a.update(4.9, &at(0.47, 0.01, 0.1), false);
        assert!(a.state().blend > 0.5, "{:?}", a.state());
        for k in 0..200 {
            let again = a.update(5.0 + k as f64 * 0.01, &at(0.47, 0.01, 0.1), false);
            assert_eq!(again.translation, out.translation);
        }
    }

    #[test]
    fn turning_away_from_the_goal_cancels_the_pull_within_a_few_centimetres() {
        let goals = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.5, 0.12, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        walk(&mut a, [0.2, -0.05], [0.48, 0.0], 0.1);
        assert!(a.state().blend > 0.9);
        // Heading for the other object: after 4 cm the first no longer pulls.
        walk(&mut a, [0.48, 0.0], [0.48, 0.04], 0.1);
        let s = a.state();
        assert!(
            s.goal != Some(0) || s.blend < 0.05,
            "still pulled to the first: {s:?}"
        );
    }

    #[test]
    fn the_blend_never_turns_the_targets_motion_back() {
        // Along a line through an object, the assisted target moves the way the user's does.
        let goals = [Vector3::new(0.5, 0.0, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        let mut last = f64::NEG_INFINITY;
        for k in 0..=600 {
            let x = 0.3 + k as f64 * 0.0005;
            let out = a.update(k as f64 * 0.01, &at(x, 0.0, 0.1), false);
            assert!(out.translation.x >= last - 1e-12, "backwards at x = {x}");
            last = out.translation.x;
        }
    }

    #[test]
    fn closing_the_gripper_freezes_the_pull_and_the_hand_moves_the_held_object() {
        let goals = [Vector3::new(0.5, 0.0, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        let before = walk(&mut a, [0.3, 0.0], [0.48, 0.02], 0.0);
        let held = a.update(10.0, &at(0.48, 0.02, 0.0), true);
        assert_eq!(held.translation, before.translation);
        // Lifting and carrying 8 cm: the target moves exactly as the hand does.
        let moved = a.update(11.0, &at(0.40, 0.02, 0.12), true);
        let d = moved.translation.vector - held.translation.vector;
        assert!((d - Vector3::new(-0.08, 0.0, 0.12)).norm() < 1e-12, "{d}");
        assert!(a.state().frozen);
    }

    #[test]
    fn a_reanchor_carries_the_offset_without_a_step() {
        let goals = [Vector3::new(0.5, 0.0, 0.0)];
        let mut a = GraspAssist::new(full(), &goals);
        let out = walk(&mut a, [0.3, 0.0], [0.48, 0.02], 0.1);
        assert!(out.translation.x - 0.48 > 0.01, "pulled: {out:?}");
        a.reanchor();
        // The user's target restarts where the tool was.
        let again = a.update(20.0, &out, false);
        assert!((again.translation.vector - out.translation.vector).norm() < 1e-12);
        // Moving on, the pull comes back in, a tenth of the motion at a time.
        let mut last = again;
        for k in 1..=100 {
            let user = at(out.translation.x + k as f64 * 1e-4, 0.02, 0.1);
            let next = a.update(20.0 + k as f64 * 0.01, &user, false);
            let step = (next.translation.vector - last.translation.vector).norm();
            // A step would be the whole offset, over a centimetre.
            assert!(step < 1e-3, "a step of {step} m");
            last = next;
        }
    }

    #[test]
    fn a_bad_setting_is_refused_by_name() {
        let bad = AssistConfig {
            authority: 1.5,
            ..AssistConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("assist.authority"), "{e}");
        let bad = AssistConfig {
            reach: 0.01,
            ..AssistConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
