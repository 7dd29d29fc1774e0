//! The reaching user: a synthetic glove in position mode worn by someone who watches the tool
//! and corrects, as people reach (Meyer et al.'s stochastic optimised sub-movements): a
//! primary movement toward where the tool should go, then, once they see where it went,
//! corrective sub-movements until it is close enough. The scripted hand performs the script
//! blind, at the script's pace, so its time to grasp is the script's whatever happens; this
//! one takes as long as its corrections do, which is what a grasp assist can save.
//!
//! - **What they see:** the tool where the measured joints hold it, `REACTION_S` late, and the
//!   scenario's places anchored on the ball.
//! - **Each sub-movement** is a minimum-jerk move of the hand from rest to rest by what the tool
//!   still lacks, divided by the mapping's scale, lasting `0.5 s + 4 s/m` (Fitts-like: a 35 cm
//!   reach takes 1.9 s, a 2 cm correction 0.6 s). It lands off by a normal scatter of
//!   [`HEALTHY_SCATTER`] of its length on each axis, [`IMPRECISE_SCATTER`] for an imprecise user.
//! - **After each** they wait their reaction time and for the tool to settle, then look: a
//!   place within `TOLERANCE_M` (an imprecise user: [`IMPRECISE_TOLERANCE_M`] horizontally) is
//!   reached; a dwell (a waypoint followed by one at the same place) is held for the script's
//!   time, the hand closing or opening as it begins. Holding the ball, the place a dwell
//!   ends at is taken as reached: they go on from where they are.
//! - **When the arm does not follow** (the tool went less than a third of their last
//!   movement), they rest `WAIT_S` before the next: a target held while the position is
//!   unreliable waits for a rest the estimator recognises, and a user correcting every
//!   reaction time never made one (docs/teleop.md, "The drifting estimate at the ball").
//! - **A grasp that failed** (holding, the ball seen over 5 cm from the tool) is retried, up to
//!   twice: the hand opens and goes back above the ball where it now lies.
//! - **An imprecise user's** first movement toward each place goes for it off by their aim
//!   (`GloveSettings::aim`), as the scripted imprecise hand does at every place; what follows
//!   corrects it.
//! - **A slow and weak user** moves, reacts and dwells `slowdown` times slower, and their hand
//!   goes no farther than its reach from where it started.
//! - **No hand goes farther than [`ARM_REACH_M`]** from where it started: a movement that
//!   would, with the hand more than `RECENTRE_FROM_M` out and the ball not in hand, is made
//!   as a teleoperator makes it, by re-centring under the clutch (see `recentre`); otherwise
//!   it stops at the reach. (Unbounded, a user chasing a tool their drifting estimate led
//!   away went up to 1.4 m.)
//! - **A tremor** is laid over the hand as in the scripted glove.
//!
//! The session runs `STEERING_TIME_FACTOR` times the script's time, as the steering user's
//! does, and re-runs bit for bit from its raw stream.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand_distr::{Distribution, Normal};

use crate::glove::synthetic::{HandKeyframe, HandLimits, HandMotion, HandTruth};
use crate::scenario::ScriptedDriver;

use super::watching::{
    REACTION_S, SAME_PLACE_M, SETTLED_SPEED, SeenTool, Step, TOLERANCE_M, WatchingGloveInput,
    WatchingUser, grip_for, plan,
};
use super::{GloveSettings, SessionStart};

/// How far a healthy user's sub-movement lands off, per axis, as a share of its length.
pub const HEALTHY_SCATTER: f64 = 0.03;
/// …and an imprecise user's.
pub const IMPRECISE_SCATTER: f64 = 0.1;
/// How far off a place, horizontally, an imprecise user takes as reached (m).
pub const IMPRECISE_TOLERANCE_M: f64 = 0.015;
/// A movement the tool followed by less than this share of its length (and at least
/// [`MIN_EXPECTED_M`] long) was not followed…
const UNFOLLOWED_SHARE: f64 = 1.0 / 3.0;
/// …(m)…
const MIN_EXPECTED_M: f64 = 0.01;
/// …and they rest this long (s) before the next.
const WAIT_S: f64 = 1.0;
/// A sub-movement's duration: this much (s)…
const MOVE_BASE_S: f64 = 0.5;
/// …plus this much per metre of hand travel (s/m).
const MOVE_PER_M: f64 = 4.0;
/// How long a dwell that changes the grip takes at least (s).
const GRIP_S: f64 = 0.3;
/// The farthest a hand goes from where it started (m): an adult's arm is 0.6–0.7 m from
/// shoulder to grip, and the start is in front of the body. The demo's reaches need 29–55 cm.
pub const ARM_REACH_M: f64 = 0.6;
/// A move that would go past the reach re-centres the hand under the clutch when the hand is
/// farther than this from the start (m); nearer, the move stops at the reach.
const RECENTRE_FROM_M: f64 = 0.2;
/// How long pressing or releasing the clutch takes (s): longer than a flex glitch, and the
/// whole re-centre far longer than a mode-switch tap (`teleop::TAP_MAX_S`).
const CLUTCH_S: f64 = 0.3;
/// Holding, the ball farther than this from the tool (m) is a grasp that failed…
const LOST_BALL_M: f64 = 0.05;
/// …which they retry this many times at most.
const RETRIES: usize = 2;

/// A synthetic glove whose user reaches and corrects in position mode, generated as the session
/// runs.
pub type ReachingGloveInput = WatchingGloveInput<Reacher>;

/// What the hand is doing: a segment from `t0` (a sub-movement or a dwell), then waiting to see
/// where the tool went.
enum Doing {
    Segment { t0: f64, motion: HandMotion },
    Looking { since: f64 },
}

/// The user: where the hand is, what it is doing, what they have seen.
pub struct Reacher {
    steps: Vec<Step>,
    step: usize,
    /// The step's first movement has been made (an imprecise aim applies to it only).
    aimed: bool,
    /// Where the hand rests (start frame, m) and its grip.
    hand: Vector3<f64>,
    grip: f64,
    doing: Doing,
    seen: SeenTool,
    scale: f64,
    aim: Vector3<f64>,
    scatter: f64,
    tolerance_xy: f64,
    limits: HandLimits,
    rest: f64,
    rng: SmallRng,
    retries: usize,
    /// Where the tool was as their last movement began, and how far it should have taken it.
    expected: Option<(Vector3<f64>, f64)>,
}

/// The reaching user, at rest, wearing the glove of `settings`; nothing is read before the
/// session runs.
pub(super) fn reaching(
    settings: GloveSettings,
    driver: ScriptedDriver,
    start: &SessionStart,
) -> ReachingGloveInput {
    let imprecise = settings.aim != [0.0; 2];
    let scale = if settings.mapping.translation_scale.abs() > 1e-9 {
        settings.mapping.translation_scale
    } else {
        1.0
    };
    let user = Reacher {
        steps: plan(&driver, start),
        step: 0,
        aimed: false,
        hand: Vector3::zeros(),
        grip: 0.0,
        doing: Doing::Looking {
            since: settings.rest,
        },
        seen: SeenTool::default(),
        scale,
        aim: Vector3::new(settings.aim[0], settings.aim[1], 0.0),
        scatter: if imprecise {
            IMPRECISE_SCATTER
        } else {
            HEALTHY_SCATTER
        },
        tolerance_xy: if imprecise {
            IMPRECISE_TOLERANCE_M
        } else {
            TOLERANCE_M
        },
        limits: settings.limits,
        rest: settings.rest,
        rng: SmallRng::seed_from_u64(settings.noise_seed ^ 0x2EAC_4ED0_C0DE_0001),
        retries: 0,
        expected: None,
    };
    let at_rest = user.still(0.0, "calibration");
    WatchingGloveInput::new(settings, driver, start, user, &at_rest)
}

impl WatchingUser for Reacher {
    const KIND: &'static str = "reaching";

    fn hand_at(&mut self, now: f64, _dt: f64) -> HandTruth {
        Reacher::hand_at(self, now)
    }

    fn seen(&mut self) -> &mut SeenTool {
        &mut self.seen
    }
}

impl Reacher {
    /// The hand at rest where it is, at `t`.
    fn still(&self, t: f64, label: &str) -> HandTruth {
        let mut k = HandKeyframe::at_start(0.0, label);
        k.position = self.hand.into();
        k.grip = self.grip;
        let mut truth = HandMotion {
            name: label.into(),
            keyframes: vec![k],
        }
        .truth(0.0);
        truth.t = t;
        truth
    }

    /// The hand at `now`.
    fn hand_at(&mut self, now: f64) -> HandTruth {
        if now < self.rest {
            return self.still(now, "rest");
        }
        if let Doing::Segment { t0, motion } = &self.doing {
            let mut truth = motion.truth(now - t0);
            truth.t = now;
            if now - t0 < motion.duration() {
                return truth;
            }
            // The segment is over: the hand rests where it ended.
            self.hand = truth.position;
            self.grip = truth.grip;
            self.doing = Doing::Looking { since: now };
        }
        let label = self
            .steps
            .get(self.step)
            .map_or("done".to_string(), |s| s.phase.clone());
        if let Doing::Looking { since } = self.doing
            && now - since >= REACTION_S * self.limits.slowdown
        {
            self.look(now);
        }
        self.still(now, &label)
    }

    /// Where the tool went, seen now: the next segment, if one is due.
    fn look(&mut self, now: f64) {
        let slow = self.limits.slowdown;
        let Some((tool, velocity)) = self.seen.at(now - REACTION_S * slow) else {
            return;
        };
        let Some(step) = self.steps.get(self.step).cloned() else {
            return;
        };
        if velocity.norm() >= SETTLED_SPEED {
            return;
        }
        let expected = self.expected.take();
        if self.missed(now, &tool) {
            return;
        }
        let left = step.at - tool;
        let reached = self.holding_on(&step)
            || (left.xy().norm() < self.tolerance_xy && left.z.abs() < TOLERANCE_M);
        if reached {
            let grip = grip_for(step.gripper);
            self.step += 1;
            self.aimed = false;
            if step.dwell > 0.0 || grip != self.grip {
                let duration = (step.dwell * slow).max(GRIP_S * slow);
                self.start(now, self.hand, grip, duration, &step.phase);
            }
            return;
        }
        // The arm did not follow their last movement: they rest a while before trying again.
        if let Some((from, length)) = expected
            && (tool - from).norm() < length * UNFOLLOWED_SHARE
        {
            self.start(now, self.hand, self.grip, WAIT_S * slow, &step.phase);
            return;
        }
        let aim = if self.aimed {
            Vector3::zeros()
        } else {
            self.aim
        };
        self.aimed = true;
        let d = (left + aim) / self.scale;
        let spread = Normal::new(0.0, self.scatter * d.norm())
            .unwrap_or_else(|_| unreachable!("a scatter ≥ 0 is valid"));
        let miss = Vector3::from_fn(|_, _| spread.sample(&mut self.rng));
        let mut to = self.limits.within_reach(self.hand + d + miss);
        if to.norm() > ARM_REACH_M {
            if self.grip <= 0.5 && self.hand.norm() > RECENTRE_FROM_M {
                self.recentre(now, &step.phase);
                return;
            }
            to *= ARM_REACH_M / to.norm();
        }
        let duration = self.move_time((to - self.hand).norm());
        let length = (to - self.hand).norm() * self.scale;
        self.expected = (length >= MIN_EXPECTED_M).then_some((tool, length));
        self.start(now, to, self.grip, duration, &step.phase);
    }

    /// Whether `step` only goes on holding the ball where the step before left it (the
    /// settle after a close, the hold after a lift): a person with the ball in hand waits
    /// there and goes on, and does not re-aim the tool to within [`TOLERANCE_M`] of a place
    /// they were already at. (Re-aiming there, a user whose estimate wanders under a tremor
    /// chased the tool for the rest of the session with the ball in the gripper.)
    fn holding_on(&self, step: &Step) -> bool {
        let before = self.step.checked_sub(1).and_then(|i| self.steps.get(i));
        self.grip > 0.5 && before.is_some_and(|b| (b.at - step.at).norm() < SAME_PLACE_M)
    }

    /// Whether, holding, they see the ball was not taken (it stayed behind): then the hand
    /// opens, and they go back to the place before the step that closed the grip, moved to
    /// where the ball now lies, and grasp again, up to [`RETRIES`] times.
    fn missed(&mut self, now: f64, tool: &Vector3<f64>) -> bool {
        let slow = self.limits.slowdown;
        let ball = self.seen.ball_at(now - REACTION_S * slow);
        let closing = self
            .steps
            .iter()
            .position(|s| s.gripper == crate::robot::GripperCommand::Closed);
        let (Some(ball), Some(closing)) = (ball, closing) else {
            return false;
        };
        if self.grip <= 0.5 || (ball - tool).norm() <= LOST_BALL_M || self.retries >= RETRIES {
            return false;
        }
        // The grasp's places (and those after, relative to it) go where the ball now lies.
        let moved = ball - self.steps[closing].at;
        for s in &mut self.steps[closing.saturating_sub(1)..] {
            s.at += moved;
        }
        self.retries += 1;
        self.step = closing.saturating_sub(1);
        self.aimed = true;
        self.start(now, self.hand, 0.0, GRIP_S * slow, "retry");
        true
    }

    /// Out of reach, they do as a teleoperator does: hold the clutch, bring the hand back to
    /// where it started, let go. The arm holds meanwhile, and the mapping takes up from the
    /// hand's new place at the release, so the tool is where it was and the hand has its reach
    /// again; whatever the estimate had drifted by is left behind with it. (Without it, a
    /// user chasing a tool their drifting estimate led away took their hand 1.4 m from where
    /// it started, which no arm does.) Not while holding: the clutch straightens the index,
    /// which opens the gripper.
    fn recentre(&mut self, now: f64, label: &str) {
        let travel = self.move_time(self.hand.norm());
        let key = |t: f64, at: Vector3<f64>, clutch: bool| {
            let mut k = HandKeyframe::at_start(t, label);
            k.position = at.into();
            k.grip = self.grip;
            k.clutch = clutch;
            k
        };
        let press = CLUTCH_S * self.limits.slowdown;
        let keyframes = vec![
            key(0.0, self.hand, false),
            key(press, self.hand, true),
            key(press + travel, Vector3::zeros(), true),
            key(2.0 * press + travel, Vector3::zeros(), false),
        ];
        // `look` has taken `expected`: the tool is meant to stay, so nothing is expected of it.
        self.doing = Doing::Segment {
            t0: now,
            motion: HandMotion {
                name: label.into(),
                keyframes,
            },
        };
    }

    /// How long a movement of the hand by `distance` (m) takes them (s).
    fn move_time(&self, distance: f64) -> f64 {
        (MOVE_BASE_S + MOVE_PER_M * distance) * self.limits.slowdown
    }

    /// A segment from the hand's rest to `to` with grip `grip`, over `duration` from `now`.
    fn start(&mut self, now: f64, to: Vector3<f64>, grip: f64, duration: f64, label: &str) {
        let mut from = HandKeyframe::at_start(0.0, label);
        from.position = self.hand.into();
        from.grip = self.grip;
        let mut end = HandKeyframe::at_start(duration, label);
        end.position = to.into();
        end.grip = grip;
        self.doing = Doing::Segment {
            t0: now,
            motion: HandMotion {
                name: label.into(),
                keyframes: vec![from, end],
            },
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::EstimatorKind;
    use crate::glove::SensorProfile;
    use crate::robot::Pose;
    use crate::scenario::Scenario;
    use crate::session::input::ArmView;

    /// The user's time to do every step with an arm that puts the tool exactly where the hand
    /// says (scale 1, no lag), and the largest miss of a place they took as reached.
    fn perform(aim: [f64; 2], seed: u64) -> (f64, f64) {
        let done = perform_with(aim, seed, &Arm::default());
        (done.t, done.worst)
    }

    /// What the arm does beside putting the tool where the hand says.
    #[derive(Default)]
    struct Arm {
        /// The tool this far off the hand's place while the hand holds (as a drifting
        /// estimate puts it).
        wander: Vector3<f64>,
        /// Over this time (s) the tool stays where it was (as a target held while the
        /// position is unreliable).
        held: Option<(f64, f64)>,
        /// Over this time (s) the tool goes this fast (m/s) away from where the hand puts it
        /// while the clutch is not held (as a drifting estimate takes it).
        drift: Option<(f64, f64, Vector3<f64>)>,
    }

    /// How the user did.
    struct Done {
        /// The time to do every step (s).
        t: f64,
        /// The largest miss of a place they took as reached (m).
        worst: f64,
        /// The phases in which the hand moved while holding.
        moved_holding: Vec<String>,
        /// The longest the hand rested while the tool was held (s).
        rest_held: f64,
        /// How often the clutch was pressed, and the farthest the hand went from its start (m).
        clutches: usize,
        farthest: f64,
    }

    /// The user doing every step with `arm`.
    fn perform_with(aim: [f64; 2], seed: u64, arm: &Arm) -> Done {
        let home = Pose::from_parts(
            nalgebra::Translation3::new(0.3, 0.0, 0.4),
            nalgebra::UnitQuaternion::identity(),
        );
        let mut start = SessionStart::at_home(home);
        start.anchor = Vector3::new(0.45, 0.05, 0.03);
        let mut settings = GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, seed);
        settings.closed_loop = true;
        settings.aim = aim;
        let driver = start.driver(&Scenario::default_scenario().unwrap());
        let mut user = reaching(settings, driver, &start).user;
        let ball = user.steps.iter().find(|s| s.phase == "close").unwrap().at;
        let mut done = Done {
            t: 0.0,
            worst: 0.0,
            moved_holding: Vec::new(),
            rest_held: 0.0,
            clutches: 0,
            farthest: 0.0,
        };
        // What the mapping adds to the hand's place: the drift, less what the clutch took up.
        let (mut offset, mut clutched, mut last_tool) = (Vector3::zeros(), false, None);
        let mut last = Vector3::zeros();
        let mut still_since = 0.0;
        let mut held_tool = None;
        for i in 0..(60.0 * 200.0) as usize {
            let t = i as f64 / 200.0;
            let before = user.step;
            let hand = user.hand_at(t);
            let holding = user.grip > 0.5;
            let phase = user.steps.get(user.step).map(|s| s.phase.clone());
            let moved = (hand.position - last).norm() > 1e-9;
            if holding && moved {
                let m = &mut done.moved_holding;
                m.extend(phase.filter(|p| m.last() != Some(p)));
            }
            last = hand.position;
            let off = if holding {
                arm.wander
            } else {
                Vector3::zeros()
            };
            done.farthest = done.farthest.max(hand.position.norm());
            let clutch = hand.fingers[1] > 0.5 && hand.fingers[0] < 0.5;
            done.clutches += usize::from(clutch && !clutched);
            clutched = clutch;
            match last_tool {
                // Clutched, the tool stays where it was whatever the hand does.
                Some(at) if clutch => offset = at - home.translation.vector - hand.position - off,
                _ => {
                    if let Some((_, _, v)) = arm.drift.filter(|(a, b, _)| (*a..*b).contains(&t)) {
                        offset += v / 200.0;
                    }
                }
            }
            let mut tool = home.translation.vector + hand.position + off + offset;
            last_tool = Some(tool);
            if let Some((from, _)) = arm.held.filter(|(a, b)| (*a..*b).contains(&t)) {
                tool = *held_tool.get_or_insert(tool);
                if moved {
                    still_since = t;
                }
                done.rest_held = done.rest_held.max(t - still_since.max(from));
            }
            if user.step > before {
                let at = user.steps[before].at;
                done.worst = done.worst.max((at - tool).xy().norm());
            }
            if i % 2 == 0 {
                let view = ArmView {
                    t,
                    base_from_tool: Pose::from_parts(tool.into(), home.rotation),
                    // Held, the ball goes with the tool.
                    ball: if user.grip > 0.5 { tool } else { ball },
                };
                user.seen.add(&view, 1.5);
            }
            if user.step == user.steps.len() {
                done.t = t;
                return done;
            }
        }
        panic!(
            "not done in 60 s: at step {} of {}",
            user.step,
            user.steps.len()
        );
    }

    #[test]
    fn a_user_who_looks_reaches_every_place_and_a_sloppy_aim_costs_corrections() {
        let (healthy_t, healthy_miss) = perform([0.0; 2], 1);
        // Each place to 6 mm; the script's 13.5 s plus the looking.
        assert!(healthy_miss < TOLERANCE_M, "{healthy_miss}");
        assert!((14.0..22.0).contains(&healthy_t), "{healthy_t}");
        // Aiming 4 cm off, each place costs a correction or two, to within 1.5 cm.
        let (imprecise_t, imprecise_miss) = perform([0.03, -0.027], 1);
        assert!(imprecise_miss < IMPRECISE_TOLERANCE_M, "{imprecise_miss}");
        assert!(
            imprecise_t > healthy_t + 1.0,
            "{imprecise_t} vs {healthy_t}"
        );
    }

    #[test]
    fn holding_the_ball_they_go_on_from_where_the_tool_is_without_re_aiming_it() {
        // The tool 1.2 cm above where the hand puts it once the hand holds: the settle after
        // the close and the hold after the lift are at the place just reached, so the hand
        // stays still there and next moves for the lift (by what the lift still lacks) and the
        // carry; re-aiming at the settle would have moved it down first.
        let arm = Arm {
            wander: Vector3::new(0.0, 0.0, 0.012),
            ..Arm::default()
        };
        let moved = perform_with([0.0; 2], 1, &arm).moved_holding;
        assert_eq!(moved, ["lift", "carry", "lower"], "{moved:?}");
    }

    #[test]
    fn a_tool_that_drifts_away_is_chased_within_an_arms_reach_by_re_centring() {
        // Without a drift the reaches need no clutch.
        let done = perform_with([0.0; 2], 1, &Arm::default());
        assert_eq!(done.clutches, 0);
        assert!(done.farthest < ARM_REACH_M, "{:.2} m", done.farthest);
        // The tool drifting 10 cm/s away along −y from early in the reach for 8 s: chasing
        // it would take the hand 0.8 m beyond where the reach needs it; they re-centre under
        // the clutch and finish.
        let arm = Arm {
            drift: Some((2.5, 10.5, Vector3::new(0.0, -0.1, 0.0))),
            ..Arm::default()
        };
        let done = perform_with([0.0; 2], 1, &arm);
        assert!(
            done.clutches >= 1,
            "never re-centred (the hand went {:.2} m)",
            done.farthest
        );
        assert!(
            done.farthest <= ARM_REACH_M + 1e-9,
            "the hand went {:.2} m",
            done.farthest
        );
        assert!(done.worst < TOLERANCE_M, "{}", done.worst);
    }

    #[test]
    fn when_the_arm_does_not_follow_they_rest_before_trying_again_and_go_on_after() {
        // The tool held for 6 s from early in the reach: the user's corrections get nothing,
        // and they rest a second between them (time for the estimator to see a rest, which is
        // what ends such a hold), instead of correcting every reaction time.
        let arm = Arm {
            held: Some((2.5, 8.5)),
            ..Arm::default()
        };
        let done = perform_with([0.0; 2], 1, &arm);
        assert!(done.rest_held >= WAIT_S - 0.01, "{:.2} s", done.rest_held);
        assert!(done.worst < TOLERANCE_M, "{}", done.worst);
    }
}
