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

use std::collections::VecDeque;

use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::glove::synthetic::{GloveReader, HandTruth, SyntheticOptions, TiltHand};
use crate::glove::{GloveSample, Phase};
use crate::robot::{GripperCommand, Pose};
use crate::scenario::ScriptedDriver;
use crate::teleop::RateConfig;

use super::glove_path::GlovePath;
use super::synthetic::{describe_glove, worse_profile};
use super::{ArmView, Command, GloveSettings, Input, InputRecord, InputReport, SessionStart};
use crate::session::description::{GloveSource, InputDescription};

/// How many times the script's time a steering session runs.
pub const STEERING_TIME_FACTOR: f64 = 3.0;

/// A place counts as reached within this (m)…
const TOLERANCE_M: f64 = 0.006;
/// …with the tool seen moving slower than this (m/s).
const SETTLED_SPEED: f64 = 0.01;
/// A healthy user's visuomotor delay (s).
const REACTION_S: f64 = 0.2;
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

/// One step of what the user does: go to a place, set the gripper, hold there a while.
#[derive(Clone, Debug)]
struct Step {
    /// Where the tool should be (base frame).
    at: Vector3<f64>,
    /// The gripper from here on.
    gripper: GripperCommand,
    /// How long to stay once there (s).
    dwell: f64,
    /// The waypoint's phase, as the glove's truth labels it.
    phase: String,
}

/// A synthetic glove whose user steers in rate mode, generated as the session runs.
pub struct SteeringGloveInput {
    settings: GloveSettings,
    driver: ScriptedDriver,
    path: GlovePath,
    reader: GloveReader,
    hand: TiltHand,
    law: RateConfig,
    /// How far off a place horizontally they accept (m): an imprecise user's scatter.
    slop: f64,
    steps: Vec<Step>,
    /// The step being done, and when its dwell began.
    step: usize,
    dwell_since: Option<f64>,
    /// The tool as the user saw it, oldest first: (session time, base-frame position).
    seen: VecDeque<(f64, Vector3<f64>)>,
    /// What they have learnt to tilt beyond the law on each axis, each way (degrees: `[axis]
    /// [0 for +, 1 for −]`), and since when each axis has been tilted the way it is.
    push: [[f64; 2]; 3],
    tilted_since: [Option<(f64, bool)>; 3],
    /// The next sample's index, and the samples read but not yet delivered (latency).
    index: usize,
    next_t: f64,
    queue: VecDeque<(GloveSample, HandTruth)>,
    loss: SmallRng,
    read: usize,
    /// The last sample's time (s): the hand moves on by what the jittered reads say.
    last_read: Option<f64>,
    /// Samples of the calibration burst (a profile with one) before the hand's time starts.
    motion_start: f64,
}

impl SteeringGloveInput {
    /// The user and their glove, at rest at neutral; nothing is read before the session runs.
    pub fn new(settings: GloveSettings, driver: ScriptedDriver, start: &SessionStart) -> Self {
        let profile = worse_profile(&settings);
        let options = SyntheticOptions {
            seed: settings.noise_seed,
            noise: settings.noise,
            quantise: true,
        };
        let mut reader = GloveReader::new(&profile, options);
        let slow = settings.limits.slowdown;
        let hand = TiltHand::at_neutral(WRIST_OMEGA / slow);
        let mut queue = VecDeque::new();
        let mut motion_start = 0.0;
        if profile.calibration_reads > 0 && profile.calibration_hz > 0.0 {
            for i in 0..profile.calibration_reads {
                let truth = hand.truth(i as f64 / profile.calibration_hz, "calibration");
                queue.push_back((reader.read(&truth, Phase::Calibration), truth));
            }
            motion_start = profile.calibration_reads as f64 / profile.calibration_hz;
        }
        let steps = plan(&driver, start);
        Self {
            path: GlovePath::new(&settings, start),
            law: settings.mapping.rate,
            slop: settings.aim[0].hypot(settings.aim[1]),
            loss: SmallRng::seed_from_u64(settings.noise_seed ^ 0x1055_5A3B_1E50_0001),
            reader,
            hand,
            steps,
            step: 0,
            dwell_since: None,
            seen: VecDeque::new(),
            push: [[0.0; 2]; 3],
            tilted_since: [None; 3],
            index: 0,
            next_t: motion_start,
            queue,
            read: 0,
            last_read: None,
            motion_start,
            settings,
            driver,
        }
    }

    /// Reads the glove up to session time `t`: the hand moved on toward what the user asks at
    /// each sample.
    fn read_until(&mut self, t: f64) {
        let rate = self.reader.profile().rate_hz.max(1e-9);
        while self.next_t <= t + 1e-9 {
            let nominal = self.motion_start + self.index as f64 / rate;
            let now = nominal
                + if self.index > 0 {
                    self.reader.jitter()
                } else {
                    0.0
                };
            let dt = self.last_read.map_or(0.0, |l| now - l);
            self.last_read = Some(now);
            let (tilt, fingers, label) = self.decide(now, dt);
            self.hand.advance(dt, &tilt, fingers);
            let mut truth = self.hand.truth(now, &label);
            let tremor = &self.settings.tremor;
            if tremor.is_active() {
                truth = tremor.shake_from(&truth, self.motion_start + self.settings.rest);
            }
            let sample = self.reader.read(&truth, Phase::Run);
            let loss = self.settings.conditions.sample_loss;
            if loss <= 0.0 || self.loss.random::<f64>() >= loss {
                self.queue.push_back((sample, truth));
            }
            self.read += 1;
            self.index += 1;
            self.next_t = self.motion_start + self.index as f64 / rate;
        }
    }

    /// What the user asks of the hand at `now`, `dt` after the last sample: a tilt (rotation
    /// vector from neutral, rad), the fingers, and the step's phase.
    fn decide(&mut self, now: f64, dt: f64) -> (Vector3<f64>, [f64; 2], String) {
        let slow = self.settings.limits.slowdown;
        let seen = self.seen_at(now - REACTION_S * slow);
        let closed = |g: GripperCommand| {
            if g == GripperCommand::Closed {
                1.0
            } else {
                0.0
            }
        };
        let before = self.step.checked_sub(1).map(|i| &self.steps[i]);
        let held = before.map_or(0.0, |s| closed(s.gripper));
        let (Some(step), Some((tool, velocity)), true) =
            (self.steps.get(self.step), seen, now >= self.settings.rest)
        else {
            let label = if now < self.settings.rest {
                "rest"
            } else {
                "done"
            };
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
        let slow = self.settings.limits.slowdown;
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

    /// Where the user saw the tool at `t` (the newest view by then) and its velocity over
    /// the 0.1 s before.
    fn seen_at(&self, t: f64) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let upto = self.seen.iter().rposition(|(ts, _)| *ts <= t + 1e-9)?;
        let (t1, p1) = self.seen[upto];
        let earlier = self
            .seen
            .iter()
            .take(upto)
            .rev()
            .find(|(ts, _)| t1 - ts >= 0.1);
        let velocity = earlier.map_or(Vector3::zeros(), |(t0, p0)| (p1 - p0) / (t1 - t0));
        Some((p1, velocity))
    }
}

/// The scenario's waypoints as what the user does: each one's place, its gripper, and the time until the next waypoint where that one is at the
/// same place (a dwell).
fn plan(driver: &ScriptedDriver, start: &SessionStart) -> Vec<Step> {
    let base_from_world = start.world_from_base.inverse();
    let phases: Vec<String> = driver
        .scenario()
        .waypoints
        .iter()
        .map(|w| w.phase.clone())
        .collect();
    let targets = driver.waypoint_targets();
    let places: Vec<Vector3<f64>> = targets
        .iter()
        .map(|(_, world_from_tool, _)| (base_from_world * world_from_tool).translation.vector)
        .collect();
    targets
        .iter()
        .enumerate()
        .map(|(i, (t, _, gripper))| {
            let dwell = match (places.get(i + 1), targets.get(i + 1)) {
                (Some(next), Some((t_next, _, _))) if (next - places[i]).norm() < 1e-3 => {
                    t_next - t
                }
                _ => 0.0,
            };
            Step {
                at: places[i],
                gripper: *gripper,
                dwell,
                phase: phases.get(i).cloned().unwrap_or_default(),
            }
        })
        .collect()
}

impl Input for SteeringGloveInput {
    fn describe(&self) -> InputDescription {
        describe_glove(
            &self.settings,
            GloveSource::Synthetic,
            Some(self.driver.scenario()),
        )
    }

    fn label(&self) -> String {
        format!("{} (steering)", self.driver.scenario().name)
    }

    fn end(&self, tail: f64) -> Option<f64> {
        Some(self.settings.rest + self.settings.hand_time(self.driver.scenario().duration()) + tail)
    }

    fn observe(&mut self, view: &ArmView) {
        self.seen
            .push_back((view.t, view.base_from_tool.translation.vector));
        // Kept for the reaction delay and the speed's window, a second at most.
        let keep = REACTION_S * self.settings.limits.slowdown + 1.0;
        while self.seen.front().is_some_and(|(t, _)| view.t - t > keep) {
            self.seen.pop_front();
        }
    }

    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command {
        let latency = self.settings.conditions.latency;
        self.read_until(t - latency);
        while let Some((s, truth)) = self
            .queue
            .front()
            .filter(|(s, _)| s.t + latency <= t + 1e-9)
        {
            let (s, truth) = (s.clone(), truth.clone());
            self.path.consume(&s, Some(&truth), records);
            self.queue.pop_front();
        }
        let (mapped, _) = self.path.map(t, records);
        let target: Option<Pose> = None;
        self.path.command(
            mapped.base_from_tool,
            mapped.interventions(),
            target.as_ref(),
        )
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.read)),
            ..InputReport::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn the_script_becomes_places_to_go_with_dwells_where_a_waypoint_stays() {
        let home = Pose::from_parts(
            nalgebra::Translation3::new(0.3, 0.0, 0.4),
            nalgebra::UnitQuaternion::identity(),
        );
        let mut start = SessionStart::at_home(home);
        start.anchor = Vector3::new(0.45, 0.0, 0.03);
        let scenario = Scenario::default_scenario().unwrap();
        let steps = plan(&start.driver(&scenario), &start);
        assert_eq!(steps.len(), scenario.waypoints.len());
        let by_phase = |phase: &str| steps.iter().find(|s| s.phase == phase).unwrap();
        // Hover 0.5 s above the ball, close and settle on it (0.5 + 1 s), hold it lifted.
        assert_eq!(by_phase("approach").dwell, 0.5);
        assert_eq!(by_phase("hover").dwell, 0.0);
        assert_eq!(by_phase("descend").dwell, 0.5);
        assert_eq!(by_phase("close").dwell, 1.0);
        assert_eq!(by_phase("close").gripper, GripperCommand::Closed);
        assert_eq!(by_phase("lift").dwell, 1.5);
        let (above, on) = (by_phase("approach").at, by_phase("descend").at);
        assert!((above - on - Vector3::new(0.0, 0.0, 0.12)).norm() < 1e-9);
        assert!((on - start.anchor).norm() < 1e-9, "{on}");
        assert!((steps[0].at - home.translation.vector).norm() < 1e-12);
    }
}
