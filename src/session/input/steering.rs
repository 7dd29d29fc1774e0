//! The steering user: a synthetic glove worn by someone who drives the arm in rate mode and
//! watches where the tool goes. Rate mode moves the tool at the velocity the hand's tilt asks,
//! so no scripted motion can perform a scenario in it: the user has to close the loop, as a
//! JACO user does with a joystick. This one does what a trained user does.
//!
//! - **What they see:** the tool where the arm really holds it ([`ArmView`]), `REACTION_S`
//!   late (a human's visuomotor delay), and the scenario's places, anchored on the ball as it
//!   lay at the start.
//! - **What they do:** go through the scenario's waypoints in order. Toward a place the hand
//!   asks for a velocity proportional to what is left (`gain`, capped at `top_speed`), tilting
//!   each axis by what rate mode's law needs for it ([`RateConfig::tilt_for`]: past the dead
//!   band, by the law's gain), and back to neutral on an axis with under `TOLERANCE_M` left. A
//!   place is reached when the tool is within `TOLERANCE_M` and seen moving under
//!   `SETTLED_SPEED`; a waypoint followed by one at the same place is a dwell, held for the
//!   script's time at neutral (with the gripper set at its start: the hand closes or opens).
//! - **An imprecise user** is a sloppy one: they take a place as reached once the tool is
//!   within their scatter (the size of their aim error, `GloveSettings::aim`) of it
//!   horizontally, and correct nothing smaller. With their eyes on the tool they do not go for
//!   the wrong place, as a scripted hand does; they stop short, where they first think it
//!   close enough, which is where a grasp assist can help.
//! - **A slow user** (`HandLimits::slowdown`) reacts, tilts and dwells that many times slower,
//!   and asks for that much less speed. A weak user's reach limit does not apply: a tilt needs
//!   no reach, which is what rate mode is for.
//! - **A tremor** is laid over the hand as in position mode.
//!
//! The trade-off against a scripted hand: the session's length is not the script's. It runs
//! [`STEERING_TIME_FACTOR`] times the script's time (slowed down as the user is), which a
//! user who makes it needs about half of; the run is deterministic, so a re-run from the raw
//! stream is bit-exact.

use nalgebra::Vector3;

use crate::glove::synthetic::{HandTruth, TiltHand};
use crate::scenario::ScriptedDriver;
use crate::teleop::RateConfig;

use super::watching::{
    REACTION_S, SETTLED_SPEED, SeenTool, Step, TOLERANCE_M, WatchingGloveInput, WatchingUser,
    grip_for, plan,
};
use super::{GloveSettings, SessionStart};

/// How many times the script's time a steering session runs.
pub const STEERING_TIME_FACTOR: f64 = 3.0;

/// The velocity they ask for per metre left (1/s): with the delay and the arm's lag, the tool
/// comes in without overshooting.
const GAIN: f64 = 1.2;
/// The speed they ask for at most, as a share of the law's top speed.
const TOP_SHARE: f64 = 0.8;
/// How fast their wrist settles on a tilt (rad/s natural frequency: about 0.35 s).
const WRIST_OMEGA: f64 = 12.0;
/// How fast they tilt further on an axis where the tool moves at under half the speed they
/// asked, or less far where it moves at over one and a half times it (degrees per second): a
/// glove that reads the tilt a degree off, or a dead band they misjudge, would otherwise
/// leave the tool stuck just short of its place.
const PUSH_RATE_DEG_S: f64 = 4.0;
/// How long they give a tilt to show its effect before judging it (s): the wrist, the arm's
/// lag and their own delay.
const JUDGE_AFTER_S: f64 = 0.6;
/// The most they tilt beyond what the law says (degrees), and the most short of it.
const MAX_PUSH_DEG: f64 = 8.0;
const MIN_PUSH_DEG: f64 = -4.0;

/// A synthetic glove whose user steers in rate mode, generated as the session runs.
pub type SteeringGloveInput = WatchingGloveInput<Steerer>;

/// The user: what they have seen, what they are doing, what they have learnt.
pub struct Steerer {
    hand: TiltHand,
    law: RateConfig,
    /// How far off a place horizontally they accept (m): an imprecise user's scatter.
    slop: f64,
    /// How many times slower than a healthy user they are; when their rest ends (s).
    slow: f64,
    rest: f64,
    steps: Vec<Step>,
    /// The step being done, and when its dwell began.
    step: usize,
    dwell_since: Option<f64>,
    seen: SeenTool,
    /// What they have learnt to tilt beyond the law on each axis, each way (degrees: `[axis]
    /// [0 for +, 1 for −]`), and since when each axis has been tilted the way it is.
    push: [[f64; 2]; 3],
    tilted_since: [Option<(f64, bool)>; 3],
}

/// The steering user, at rest at neutral, wearing the glove of `settings`; nothing is read
/// before the session runs.
pub(super) fn steering(
    settings: GloveSettings,
    driver: ScriptedDriver,
    start: &SessionStart,
) -> SteeringGloveInput {
    let slow = settings.limits.slowdown;
    let user = Steerer {
        hand: TiltHand::at_neutral(WRIST_OMEGA / slow),
        law: settings.mapping.rate,
        slop: settings.aim[0].hypot(settings.aim[1]),
        slow,
        rest: settings.rest,
        steps: plan(&driver, start),
        step: 0,
        dwell_since: None,
        seen: SeenTool::default(),
        push: [[0.0; 2]; 3],
        tilted_since: [None; 3],
    };
    let at_rest = user.hand.truth(0.0, "calibration");
    WatchingGloveInput::new(settings, driver, start, user, &at_rest)
}

impl WatchingUser for Steerer {
    const KIND: &'static str = "steering";

    fn hand_at(&mut self, now: f64, dt: f64) -> HandTruth {
        Steerer::hand_at(self, now, dt)
    }

    fn seen(&mut self) -> &mut SeenTool {
        &mut self.seen
    }
}

impl Steerer {
    /// The hand at `now`, `dt` after the last sample, moved on toward what the user asks.
    fn hand_at(&mut self, now: f64, dt: f64) -> HandTruth {
        let (tilt, fingers, label) = self.decide(now, dt);
        self.hand.advance(dt, &tilt, fingers);
        self.hand.truth(now, &label)
    }

    /// What the user asks of the hand at `now`, `dt` after the last sample: a tilt (rotation
    /// vector from neutral, rad), the fingers, and the step's phase.
    fn decide(&mut self, now: f64, dt: f64) -> (Vector3<f64>, [f64; 2], String) {
        let slow = self.slow;
        let seen = self.seen.at(now - REACTION_S * slow);
        let closed = grip_for;
        let before = self.step.checked_sub(1).map(|i| &self.steps[i]);
        let held = before.map_or(0.0, |s| closed(s.gripper));
        let (Some(step), Some((tool, velocity)), true) =
            (self.steps.get(self.step), seen, now >= self.rest)
        else {
            let label = if now < self.rest { "rest" } else { "done" };
            return (Vector3::zeros(), [held; 2], label.into());
        };
        let (left, phase) = (step.at - tool, step.phase.clone());
        if let Some(since) = self.dwell_since {
            let fingers = [closed(step.gripper); 2];
            if now - since >= step.dwell * slow {
                self.step += 1;
                self.dwell_since = None;
            }
            return (Vector3::zeros(), fingers, phase);
        }
        let close = left.xy().norm() < TOLERANCE_M + self.slop && left.z.abs() < TOLERANCE_M;
        if close && velocity.norm() < SETTLED_SPEED {
            self.dwell_since = Some(now);
            return (Vector3::zeros(), [closed(step.gripper); 2], phase);
        }
        let top = self.law.max_speed * TOP_SHARE / slow;
        let mut v = left * GAIN;
        if v.norm() > top {
            v *= top / v.norm();
        }
        (
            self.tilt_for(now, dt, &left, &v, &velocity),
            [held; 2],
            phase,
        )
    }

    /// The tilt (rotation vector, rad) that asks for the velocity `v` with `left` still to go
    /// and the tool seen moving at `velocity`: on each axis what the law needs for its speed,
    /// plus what the user has learnt it takes (and learns at `now`, `dt` on).
    fn tilt_for(
        &mut self,
        now: f64,
        dt: f64,
        left: &Vector3<f64>,
        v: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        let slow = self.slow;
        // The law: pitch (about y) → x, roll (about x) → −y, twist (about z) → z.
        let axes = [(1, 0, 1.0), (0, 1, -1.0), (2, 2, 1.0)];
        let mut tilt = Vector3::zeros();
        for (turn, along, sign) in axes {
            let slop = if along == 2 { 0.0 } else { self.slop };
            if left[along].abs() < (TOLERANCE_M + slop) * 0.5 {
                self.tilted_since[turn] = None;
                continue;
            }
            let way = v[along] > 0.0;
            let since = match self.tilted_since[turn] {
                Some((t0, w)) if w == way => t0,
                _ => {
                    self.tilted_since[turn] = Some((now, way));
                    now
                }
            };
            let push = &mut self.push[turn][usize::from(!way)];
            if now - since > JUDGE_AFTER_S * slow {
                let (asked, got) = (v[along].abs(), velocity[along] * v[along].signum());
                let step = PUSH_RATE_DEG_S * dt / slow;
                if got < 0.5 * asked {
                    *push += step;
                } else if got > 1.5 * asked + 0.005 {
                    *push -= step;
                }
                *push = push.clamp(MIN_PUSH_DEG, MAX_PUSH_DEG);
            }
            let deg = self.law.tilt_for(v[along]) + v[along].signum() * *push;
            tilt[turn] = (sign * deg).to_radians();
        }
        tilt
    }
}
