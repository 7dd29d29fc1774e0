//! What the synthetic users who watch the arm share: the scenario as steps to do, the tool
//! as they saw it (late, by their reaction time), and a glove read sample by sample as the
//! session runs, since what their hand does next depends on what they saw.

use std::collections::VecDeque;

use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::glove::synthetic::{GloveReader, HandTruth, SyntheticOptions};
use crate::glove::{GloveSample, Phase};
use crate::robot::GripperCommand;
use crate::scenario::ScriptedDriver;

use super::glove_path::GlovePath;
use super::synthetic::{describe_glove, worse_profile};
use super::{ArmView, Command, GloveSettings, Input, InputRecord, InputReport, SessionStart};
use crate::session::description::{GloveSource, InputDescription};

/// A place counts as reached within this (m)…
pub(super) const TOLERANCE_M: f64 = 0.006;
/// …with the tool seen moving slower than this (m/s).
pub(super) const SETTLED_SPEED: f64 = 0.01;
/// A healthy user's visuomotor delay (s).
pub(super) const REACTION_S: f64 = 0.2;
/// Two waypoints this near (m) are at the same place: the second continues a dwell.
pub(super) const SAME_PLACE_M: f64 = 1e-3;

/// One step of what the user does: go to a place, set the gripper, hold there a while.
#[derive(Clone, Debug)]
pub(super) struct Step {
    /// Where the tool should be (base frame).
    pub(super) at: Vector3<f64>,
    /// The gripper from here on.
    pub(super) gripper: GripperCommand,
    /// How long to stay once there (s).
    pub(super) dwell: f64,
    /// The waypoint's phase, as the glove's truth labels it.
    pub(super) phase: String,
}

/// The scenario's waypoints as what the user does: each one's place, its gripper, and the time until the next waypoint where that one is at the
/// same place (a dwell).
pub(super) fn plan(driver: &ScriptedDriver, start: &SessionStart) -> Vec<Step> {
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
                (Some(next), Some((t_next, _, _))) if (next - places[i]).norm() < SAME_PLACE_M => {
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

/// A user who watches the arm: what their hand does at each sample, from what they saw.
pub(super) trait WatchingUser {
    /// What they are, for the session's label (`steering`, `reaching`).
    const KIND: &'static str;
    /// The true hand at `now`, `dt` after the last sample.
    fn hand_at(&mut self, now: f64, dt: f64) -> HandTruth;
    /// What they have seen of the arm.
    fn seen(&mut self) -> &mut SeenTool;
}

/// A synthetic glove worn by a user who watches the arm, generated as the session runs.
pub struct WatchingGloveInput<U> {
    settings: GloveSettings,
    driver: ScriptedDriver,
    path: GlovePath,
    glove: OnlineGlove,
    pub(super) user: U,
}

impl<U: WatchingUser> WatchingGloveInput<U> {
    /// `user` wearing the glove of `settings`, its calibration burst (if any) read with the
    /// hand `at_rest`.
    pub(super) fn new(
        settings: GloveSettings,
        driver: ScriptedDriver,
        start: &SessionStart,
        user: U,
        at_rest: &HandTruth,
    ) -> Self {
        Self {
            path: GlovePath::new(&settings, start),
            glove: OnlineGlove::new(&settings, at_rest),
            user,
            settings,
            driver,
        }
    }
}

impl<U: WatchingUser> Input for WatchingGloveInput<U> {
    fn describe(&self) -> InputDescription {
        describe_glove(
            &self.settings,
            GloveSource::Synthetic,
            Some(self.driver.scenario()),
        )
    }

    fn label(&self) -> String {
        format!("{} ({})", self.driver.scenario().name, U::KIND)
    }

    fn end(&self, tail: f64) -> Option<f64> {
        Some(self.settings.rest + self.settings.hand_time(self.driver.scenario().duration()) + tail)
    }

    fn observe(&mut self, view: &ArmView) {
        // Kept for the reaction delay and the speed's window.
        let keep = REACTION_S * self.settings.limits.slowdown + 1.0;
        self.user.seen().add(view, keep);
    }

    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command {
        let latency = self.settings.conditions.latency;
        let user = &mut self.user;
        self.glove
            .read_until(t - latency, &self.settings, |now, dt| user.hand_at(now, dt));
        self.glove.deliver(t, latency, &mut self.path, records);
        let (mapped, _) = self.path.map(t, records);
        self.path
            .command(mapped.base_from_tool, mapped.interventions(), None)
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.glove.read)),
            ..InputReport::default()
        }
    }
}

/// A synthetic glove read as the session runs: each sample's hand asked of the user at its
/// time, read through the sensors, and handed to the glove path once the added latency has
/// passed. A sample lost on the way (the conditions' `sample_loss`) never arrives.
pub(super) struct OnlineGlove {
    reader: GloveReader,
    /// The next sample's index and nominal time; the last sample's real (jittered) time.
    index: usize,
    next_t: f64,
    last_read: Option<f64>,
    /// Read, not yet delivered.
    queue: VecDeque<(GloveSample, HandTruth)>,
    loss: SmallRng,
    /// Samples read so far.
    pub(super) read: usize,
    /// When the hand's own time starts: after the calibration burst, if the profile has one.
    pub(super) motion_start: f64,
}

impl OnlineGlove {
    /// The glove of `settings` (its sensors as the conditions make them worse), its
    /// calibration burst read with the hand `at_rest`.
    pub(super) fn new(settings: &GloveSettings, at_rest: &HandTruth) -> Self {
        let profile = worse_profile(settings);
        let options = SyntheticOptions {
            seed: settings.noise_seed,
            noise: settings.noise,
            quantise: true,
        };
        let mut reader = GloveReader::new(&profile, options);
        let mut queue = VecDeque::new();
        let mut motion_start = 0.0;
        if profile.calibration_reads > 0 && profile.calibration_hz > 0.0 {
            for i in 0..profile.calibration_reads {
                let mut truth = at_rest.clone();
                truth.t = i as f64 / profile.calibration_hz;
                queue.push_back((reader.read(&truth, Phase::Calibration), truth));
            }
            motion_start = profile.calibration_reads as f64 / profile.calibration_hz;
        }
        Self {
            reader,
            index: 0,
            next_t: motion_start,
            last_read: None,
            queue,
            loss: SmallRng::seed_from_u64(settings.noise_seed ^ 0x1055_5A3B_1E50_0001),
            read: 0,
            motion_start,
        }
    }

    /// Reads every sample due by session time `t`: `hand(now, dt)` is the true hand at the
    /// sample's time, `dt` after the last one; the settings' tremor is laid over it.
    pub(super) fn read_until(
        &mut self,
        t: f64,
        settings: &GloveSettings,
        mut hand: impl FnMut(f64, f64) -> HandTruth,
    ) {
        let rate = self.reader.profile().rate_hz.max(1e-9);
        while self.next_t <= t + 1e-9 {
            let jitter = if self.index > 0 {
                self.reader.jitter()
            } else {
                0.0
            };
            let now = self.next_t + jitter;
            let dt = self.last_read.map_or(0.0, |l| now - l);
            self.last_read = Some(now);
            let mut truth = hand(now, dt);
            if settings.tremor.is_active() {
                truth = settings
                    .tremor
                    .shake_from(&truth, self.motion_start + settings.rest);
            }
            let sample = self.reader.read(&truth, Phase::Run);
            let loss = settings.conditions.sample_loss;
            if loss <= 0.0 || self.loss.random::<f64>() >= loss {
                self.queue.push_back((sample, truth));
            }
            self.read += 1;
            self.index += 1;
            self.next_t = self.motion_start + self.index as f64 / rate;
        }
    }

    /// Hands `path` every sample read by `t − latency`.
    pub(super) fn deliver(
        &mut self,
        t: f64,
        latency: f64,
        path: &mut GlovePath,
        records: &mut Vec<InputRecord>,
    ) {
        while self
            .queue
            .front()
            .is_some_and(|(s, _)| s.t + latency <= t + 1e-9)
        {
            if let Some((s, truth)) = self.queue.pop_front() {
                path.consume(&s, Some(&truth), records);
            }
        }
    }
}

/// The tool as a user saw it: session time and base-frame position, oldest first, kept as
/// long as their reaction delay and a speed's window need; and the ball, as last seen.
#[derive(Default)]
pub(super) struct SeenTool {
    seen: VecDeque<(f64, Vector3<f64>)>,
    balls: VecDeque<(f64, Vector3<f64>)>,
}

impl SeenTool {
    /// One view, keeping `keep` seconds.
    pub(super) fn add(&mut self, view: &ArmView, keep: f64) {
        self.seen
            .push_back((view.t, view.base_from_tool.translation.vector));
        self.balls.push_back((view.t, view.ball));
        while self.seen.front().is_some_and(|(t, _)| view.t - t > keep) {
            self.seen.pop_front();
            self.balls.pop_front();
        }
    }

    /// Where the ball was at `t` (the newest view by then).
    pub(super) fn ball_at(&self, t: f64) -> Option<Vector3<f64>> {
        let upto = self.balls.iter().rposition(|(ts, _)| *ts <= t + 1e-9)?;
        Some(self.balls[upto].1)
    }

    /// Where the tool was at `t` (the newest view by then) and its velocity over the 0.1 s
    /// before.
    pub(super) fn at(&self, t: f64) -> Option<(Vector3<f64>, Vector3<f64>)> {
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

/// 1 for a closed gripper, 0 for an open one: the grip a hand makes for it.
pub(super) fn grip_for(g: GripperCommand) -> f64 {
    if g == GripperCommand::Closed {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Pose;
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
