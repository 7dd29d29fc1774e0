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
//!   falls smoothly to nothing at `reach`. The grip is the user's.
//! - **Over, not into** (`clearance`, `over`, `beside`): the height is the user's except
//!   beside an object. An open gripper whose target is beside an object but not over it
//!   (from twice `over` out to `beside`, faded smoothly at both edges) is kept `clearance`
//!   above the object's centre, so that the pads pass above it; over any object, nothing
//!   holds the target up.
//! - **Down on one object:** once the open gripper's target has come down over an object
//!   (within `over`, under its clearance), or goes down over it from up to `DOWN_FROM` (2)
//!   times that height (going down at least twice as fast as sideways), the pull is toward
//!   that object whatever the belief says, its confidence growing to certainty within a
//!   centimetre of the hand's motion, and whole out to `DOWN_SPAN` (4) times as far as the
//!   pull's, until the target rises above the height it was taken under, or above the
//!   clearance once it has been under it (fading over the last 2 cm).
//!   Without this, a reaching hand that came in low, or a pull that swung to the object the
//!   hand turned to, swept a pad into the ball: most of the reaching users' misses knocked
//!   the ball off the table before the grasp (docs/teleop.md). Taken only under the
//!   clearance, an imprecise hand going down from over the ball, off by its aim toward the
//!   neighbour, had the pull swing the tool to the neighbour on the way down (every assisted
//!   imprecise reaching miss on seed 7); taken higher whatever the motion, a hand passing
//!   over another ball on its way was caught by it.
//!
//! Trade-offs:
//! - Javdani et al. (IJRR 2018) found hindsight optimisation over the goals better than
//!   predict-then-blend (faster, less input); it needs a cost-to-go per goal and action, which
//!   a position target without a model of the user does not have. Predict-then-blend is what
//!   can be measured and explained here; the pull's gate by distance keeps it from acting far
//!   from any object, where a wrong guess would cost most.
//! - The blended target's horizontal position is a monotone function of the user's target (it
//!   moves the way the hand moves, never back), and it changes only when the user's target
//!   does: a still hand keeps the arm still, with or without the assist. The lift beside an
//!   object is the one motion against the hand's: a hand going down beside a ball sees the
//!   tool go up, as a virtual fixture pushes back.
//! - Down on an object, the pull holds the tool over it, not a wall: a corridor that kept a
//!   target that had come down over an object from leaving it sideways helped the imprecise
//!   reaching user (87 → 94 of 100) and cost the parkinsonian one (70 → 58). It held the tool
//!   at the corridor's edge while a drifting estimate took the hand away, and the user, seeing
//!   the tool held 1.5 cm off the place, never closed the gripper. The pull keeps the tool
//!   over the ball's centre instead, out to 20 cm of the hand's drift: an estimate under a
//!   parkinsonian tremor ran 6–7 cm in a second at the ball, and a pull that let go from
//!   5 to 12 cm put a pad into it (docs/teleop.md). The cost is authority: down on
//!   an object, the way off it sideways is up, or farther than 20 cm.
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

/// Largest `clearance` accepted (m): more would hold the gripper off the table it works on.
pub const MAX_CLEARANCE: f64 = 0.3;

/// Over how much horizontal distance (m) an object's clearance fades out beyond `beside`.
const KEEP_FADE: f64 = 0.02;

/// Over how much height (m) under the height it lets go at the goal a gripper came down on
/// fades back to the belief's.
const DOWN_FADE: f64 = 0.02;

/// How much farther the pull reaches, and is whole, toward the object the open gripper came
/// down on: with assist6's defaults, whole to 20 cm and nothing beyond 48 cm. (At 2.4 times,
/// 2 to 4 fewer tremor users' grasps of 100; at 1, the estimate's drift at the ball took the
/// tool with it.)
const DOWN_SPAN: f64 = 4.0;

/// How many times the clearance above an object's centre an open gripper over it that goes
/// down is taken as coming down on it…
const DOWN_FROM: f64 = 2.0;
/// …going down this many times as fast as it goes sideways.
const DESCENT_SLOPE: f64 = 2.0;

/// How much of the user's motion (m) takes the goal a gripper came down on from the
/// confidence it had to certainty (exponentially; only motion moves it, so a still hand keeps
/// the arm still).
const DOWN_SURE: f64 = 0.01;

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
    /// Height (m) above an object's centre that the open gripper's target keeps while the
    /// tool is beside the object but not over it, so that the fingers pass above it, not
    /// into it; 0 turns this off (see [`GraspAssist`]).
    pub clearance: f64,
    /// Horizontal distance (m) from an object's centre within which the open gripper is over
    /// it (its pads straddle it) and may go down to it…
    pub over: f64,
    /// …and beyond which it is clear of it, its pads passing beside it.
    pub beside: f64,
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
            // assist6 and the 7 cm ball: the pads reach 2.5 cm below the tool point, so they
            // clear the ball's top with the tool 6 cm above its centre; 1 cm more to spare.
            clearance: 0.07,
            // The open pads are 10 cm apart: a 7 cm ball fits between them within 1.5 cm of
            // the middle.
            over: 0.015,
            // A pad's outer face is 6.2 cm from the tool's axis: 9.7 cm from the ball's centre,
            // it passes clear of the ball. Whole to 10 cm and faded out at 12: an arm on its
            // way down is some way behind its target, and ending the hold at 9.7 to 10.2 cm
            // lost a fifth of the tremor and imprecise reaching users' grasps (seed 7).
            beside: 0.10,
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
        if !(self.clearance.is_finite() && (0.0..=MAX_CLEARANCE).contains(&self.clearance)) {
            return field("assist.clearance", self.clearance, "in [0, 0.3] m");
        }
        if !(self.over.is_finite() && self.over > 0.0) {
            return field("assist.over", self.over, "positive (m)");
        }
        if !(self.beside.is_finite() && self.beside > 2.0 * self.over && self.beside <= 1.0) {
            return field(
                "assist.beside",
                self.beside,
                "above twice assist.over, at most 1 m",
            );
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
    /// The tool target minus the user's (m, base axes): the pull, and up, the lift over an
    /// object beside the tool.
    pub offset: [f64; 3],
    /// The gripper has closed: the pull is frozen and the assist is done.
    pub frozen: bool,
}

/// The object the open gripper's target came down on (within `over` of it, under its
/// clearance, or going down under [`DOWN_FROM`] times it).
#[derive(Clone, Copy, Debug)]
struct DownOn {
    /// Which goal.
    goal: usize,
    /// The confidence in it: what it had then, growing to certainty with the user's motion.
    sure: f64,
    /// The height over its centre (m) at which it lets go: the one it was taken under, the
    /// clearance once the target has been under that.
    lets_go_at: f64,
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
    carry: Vector3<f64>,
    reanchored: bool,
    /// The blend's offset at the last update (its height the lift over an object beside
    /// the tool), and whether the gripper froze it.
    pull: Vector3<f64>,
    frozen: bool,
    /// The object the open gripper's target came down on, until it rises off it.
    down_on: Option<DownOn>,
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
            carry: Vector3::zeros(),
            // The session starts where the user's target is: a pull there would be a step.
            reanchored: true,
            pull: Vector3::zeros(),
            frozen: false,
            down_on: None,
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
        let step = self.last_user.map_or(Vector3::zeros(), |last| here - last);
        let motion = step.norm();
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
            let likely = self.likeliest(&belief);
            let (goal, blend, pull) = self.steer(&here, likely, &step);
            let lift = self.lift(&(here + pull.push(0.0) + self.carry));
            self.pull = pull.push(lift);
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
            offset: offset.into(),
            frozen: self.frozen,
        };
        let p = user.translation.vector + offset;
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

    /// How far (m) the open gripper's target at `p` must rise to pass above every object it
    /// is beside but not over: `clearance` over the object's centre from twice `over` out to
    /// `beside`, faded smoothly to nothing at `over` and [`KEEP_FADE`] beyond `beside`.
    fn lift(&self, p: &Vector3<f64>) -> f64 {
        let c = &self.config;
        if c.clearance <= 0.0 {
            return 0.0;
        }
        let d = |g: &Vector3<f64>| (p.xy() - g.xy()).norm();
        // Over any object the gripper may go down, whatever else is near: objects 12 cm
        // apart have each other's centres inside their holds.
        let free = self
            .goals
            .iter()
            .map(|g| smoothstep((d(g) - c.over) / c.over))
            .fold(1.0, f64::min);
        self.goals
            .iter()
            .map(|g| {
                let keep = free * smoothstep((c.beside + KEEP_FADE - d(g)) / KEEP_FADE);
                g.z + c.clearance * keep - p.z
            })
            .fold(0.0, f64::max)
    }

    /// The likeliest goal and the confidence in it: its probability rescaled from chance
    /// (1/N) to certainty; none while no goal is likelier than chance.
    fn likeliest(&self, belief: &[f64]) -> Option<(usize, f64)> {
        let n = belief.len();
        let (i, p) = belief
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let chance = 1.0 / n as f64;
        let confidence = if n == 1 {
            1.0
        } else {
            ((p - chance) / (1.0 - chance)).clamp(0.0, 1.0)
        };
        (confidence > 0.0).then_some((i, confidence))
    }

    /// The goal pulled toward, the blend and the offset it makes from the user's target at
    /// `here`: toward the `likely` goal, but toward the one the open gripper came down on
    /// while it is down there. (Under a tremor, and for an imprecise hand going on past the
    /// ball, a centimetre or two of the hand's motion at the grasp height turned the belief to
    /// a neighbour: the pull let go, the tool went sideways, and a pad pushed the ball away.)
    fn steer(
        &mut self,
        here: &Vector3<f64>,
        likely: Option<(usize, f64)>,
        step: &Vector3<f64>,
    ) -> (Option<usize>, f64, Vector2<f64>) {
        let motion = step.norm();
        let u = here.xy();
        let (mut goal, mut blend, mut pull) = match likely {
            Some((i, confidence)) => {
                let (blend, pull) = self.pull_toward(i, confidence, &u, 1.0);
                (Some(i), blend, pull)
            }
            None => (None, 0.0, Vector2::zeros()),
        };
        let c = self.config;
        if c.clearance <= 0.0 {
            return (goal, blend, pull);
        }
        let at = here + pull.push(0.0) + self.carry;
        if self.down_on.is_none() {
            // Under the clearance, over it; up to DOWN_FROM times as high, going down to it.
            let descending = -step.z > DESCENT_SLOPE * step.xy().norm();
            let top = c.clearance * if descending { DOWN_FROM } else { 1.0 };
            self.down_on = likely
                .filter(|&(i, _)| {
                    let g = self.goals[i];
                    (at.xy() - g.xy()).norm() <= c.over && at.z < g.z + top
                })
                .map(|(goal, sure)| DownOn {
                    goal,
                    sure,
                    lets_go_at: top,
                });
        }
        let Some(down) = self.down_on else {
            return (goal, blend, pull);
        };
        let (i, centre) = (down.goal, self.goals[down.goal].z);
        // Once down under the clearance, rising above it lets go, however high it was taken.
        let lets_go_at = if at.z < centre + c.clearance {
            down.lets_go_at.min(c.clearance)
        } else {
            down.lets_go_at
        };
        let top = centre + lets_go_at;
        if at.z >= top {
            self.down_on = None;
            return (goal, blend, pull);
        }
        let now = likely.filter(|l| l.0 == i).map_or(0.0, |l| l.1);
        let sure = 1.0 - (1.0 - down.sure.max(now)) * (-motion / DOWN_SURE).exp();
        self.down_on = Some(DownOn {
            goal: i,
            sure,
            lets_go_at,
        });
        let (down_blend, down_pull) = self.pull_toward(i, sure, &u, DOWN_SPAN);
        let w = smoothstep((top - at.z) / DOWN_FADE);
        if goal != Some(i) {
            blend = 0.0;
        }
        pull += (down_pull - pull) * w;
        blend += (down_blend - blend) * w;
        goal = Some(i);
        (goal, blend, pull)
    }

    /// The blend toward goal `i` held with `confidence`, and the offset it makes from `u`.
    /// The pull is whole within `span` × `capture`, nothing beyond `span` × `reach`.
    fn pull_toward(
        &self,
        i: usize,
        confidence: f64,
        u: &Vector2<f64>,
        span: f64,
    ) -> (f64, Vector2<f64>) {
        let to_goal = self.goals[i].xy() - u;
        let c = &self.config;
        let (capture, reach) = (c.capture * span, c.reach * span);
        // No kink where the pull sets in or becomes whole.
        let pull = smoothstep((reach - to_goal.norm()) / (reach - capture));
        let blend = c.authority * confidence * pull;
        (blend, to_goal * blend)
    }
}

/// 0 below 0, 1 above 1, and between them 3x² − 2x³: a ramp without a kink at either end.
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

#[cfg(test)]
mod tests;
