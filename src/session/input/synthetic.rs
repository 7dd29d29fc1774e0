//! The synthetic glove input: a hand wearing a synthetic glove performs the scenario, and the
//! glove's readings go through the estimator, the grip detector and the mapping to the arm.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::glove::synthetic::{
    HandKeyframe, HandMotion, HandTruth, SyntheticOptions, SyntheticSession, generate_shaking,
};
use crate::glove::{GloveSample, SensorProfile};
use crate::robot::{GripperCommand, Pose, Robot};
use crate::scenario::{Scenario, ScriptedDriver};
use crate::world::SceneConfig;

use super::glove_path::GlovePath;
use super::{Command, GloveSettings, Input, InputRecord, InputReport, SessionStart};
use crate::session::description::{GloveDescription, GloveSource, InputDescription};

/// A synthetic glove performing a scenario after `rest` seconds of rest.
pub struct SyntheticGloveInput {
    settings: GloveSettings,
    driver: ScriptedDriver,
    base_from_world: Pose,
    path: GlovePath,
    samples: Vec<GloveSample>,
    truth: Vec<HandTruth>,
    next: usize,
}

impl SyntheticGloveInput {
    /// The glove's whole session is generated up front (deterministic per seed).
    pub fn new(settings: GloveSettings, driver: ScriptedDriver, start: &SessionStart) -> Self {
        let base_from_world = start.world_from_base.inverse();
        let session = hand_session(
            &settings,
            &driver,
            &base_from_world,
            &start.base_from_home_tool,
        );
        let (samples, truth) = lose_samples(session, &settings);
        Self {
            path: GlovePath::new(&settings, start),
            settings,
            driver,
            base_from_world,
            samples,
            truth,
            next: 0,
        }
    }
}

/// The session's samples without those its conditions lose on the way: each drawn with the
/// conditions' `sample_loss` from a generator seeded by the noise seed (the calibration burst
/// included: a lossy link loses those too).
fn lose_samples(
    session: SyntheticSession,
    settings: &GloveSettings,
) -> (Vec<GloveSample>, Vec<HandTruth>) {
    let loss = settings.conditions.sample_loss;
    if loss <= 0.0 {
        return (session.samples, session.truth);
    }
    let mut rng = SmallRng::seed_from_u64(settings.noise_seed ^ 0x1055_5A3B_1E50_0001);
    session
        .samples
        .into_iter()
        .zip(session.truth)
        .filter(|_| rng.random::<f64>() >= loss)
        .unzip()
}

/// Feeds `path` every sample of `samples[*next..]` read by `t − latency` (with its truth, if
/// any): a sample reaches the estimator `latency` seconds after it was read.
pub(super) fn feed_until(
    path: &mut GlovePath,
    samples: &[GloveSample],
    truth: &[HandTruth],
    next: &mut usize,
    t: f64,
    latency: f64,
    records: &mut Vec<InputRecord>,
) {
    while let Some(s) = samples.get(*next).filter(|s| s.t + latency <= t + 1e-9) {
        path.consume(s, truth.get(*next), records);
        *next += 1;
    }
}

impl Input for SyntheticGloveInput {
    fn describe(&self) -> InputDescription {
        describe_glove(
            &self.settings,
            GloveSource::Synthetic,
            Some(self.driver.scenario()),
        )
    }

    fn label(&self) -> String {
        self.driver.scenario().name.clone()
    }

    fn end(&self, tail: f64) -> Option<f64> {
        Some(
            self.settings.rest
                + self.settings.script_time(self.driver.scenario().duration())
                + tail,
        )
    }

    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command {
        feed_until(
            &mut self.path,
            &self.samples,
            &self.truth,
            &mut self.next,
            t,
            self.settings.conditions.latency,
            records,
        );
        let scripted = self.base_from_world
            * self
                .driver
                .sample(self.settings.script_at(t))
                .world_from_tool;
        let (mapped, _) = self.path.map(t, records);
        self.path.command(
            mapped.base_from_tool,
            mapped.interventions(),
            Some(&scripted),
        )
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.samples.len())),
            ..InputReport::default()
        }
    }
}

/// The description of a glove input.
pub(super) fn describe_glove(
    settings: &GloveSettings,
    source: GloveSource,
    scenario: Option<&Scenario>,
) -> InputDescription {
    InputDescription::Glove(Box::new(GloveDescription {
        source,
        scenario: scenario.cloned(),
        profile: settings.profile.name.clone(),
        estimator: settings.estimator,
        noise_seed: settings.noise_seed,
        noise: settings.noise,
        rest: settings.rest,
        mapping: settings.mapping.clone(),
        format: None,
        calibration: settings.calibration.clone().map(Box::new),
        conditions: settings.conditions,
        sensor: (SensorProfile::by_name(&settings.profile.name).as_ref()
            != Some(&settings.profile))
        .then(|| Box::new(settings.profile.clone())),
        live: None,
        tremor: settings
            .tremor
            .is_active()
            .then(|| Box::new(settings.tremor)),
        aim: (settings.aim != [0.0; 2]).then_some(settings.aim),
        limits: (!settings.limits.is_full()).then_some(settings.limits),
        closed_loop: settings.closed_loop,
    }))
}

/// The hand motion that performs the scenario: each waypoint's tool displacement from home,
/// divided by the mapping's scale, after `rest` seconds of rest; grip follows the gripper
/// command of each waypoint. A weak hand (`limits`) stops where its reach ends, slowed down.
fn hand_session(
    settings: &GloveSettings,
    driver: &ScriptedDriver,
    base_from_world: &Pose,
    base_from_home_tool: &Pose,
) -> SyntheticSession {
    let scale = if settings.mapping.translation_scale.abs() > 1e-9 {
        settings.mapping.translation_scale
    } else {
        1.0
    };
    let mut keyframes = vec![HandKeyframe::at_start(0.0, "rest")];
    // An imprecise hand goes for the script's places `aim` away (its home waypoints stay home).
    let aim = nalgebra::Vector3::new(settings.aim[0], settings.aim[1], 0.0);
    for (t, world_from_tool, gripper) in driver.shifted(aim).waypoint_targets() {
        let d = ((base_from_world * world_from_tool).translation.vector
            - base_from_home_tool.translation.vector)
            / scale;
        let d = settings.limits.within_reach(d);
        keyframes.push(HandKeyframe {
            t: settings.rest + settings.script_time(t),
            position: [d.x, d.y, d.z],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            grip: if gripper == GripperCommand::Closed {
                1.0
            } else {
                0.0
            },
            clutch: false,
            label: "waypoint".into(),
            overlay: Default::default(),
        });
    }
    let motion = HandMotion {
        name: driver.scenario().name.clone(),
        keyframes,
    };
    generate_for(&motion, settings, &worse_profile(settings))
}

/// The profile the synthetic glove's sensors really have: its errors times the conditions'
/// `error_scale` (the estimator keeps the named profile's priors).
pub fn worse_profile(settings: &GloveSettings) -> SensorProfile {
    let mut profile = settings.profile.clone();
    profile.noise = profile.noise.scaled(settings.conditions.error_scale);
    profile
}

/// The synthetic glove session that performs `scenario` for `robot` in `scene`, anchored on
/// the ball's place (or `anchor`): what `glove emulate` plays onto a serial port.
pub fn glove_session(
    robot: &Robot,
    scene: &SceneConfig,
    scenario: &Scenario,
    anchor: Option<[f64; 2]>,
    settings: &GloveSettings,
) -> SyntheticSession {
    let base_from_home_tool = robot.chain.forward(&robot.config.home);
    let world_from_base = scene.world_from_base();
    let ball = anchor.unwrap_or(scene.ball.position);
    let start = SessionStart {
        world_from_base,
        base_from_home_tool,
        anchor: nalgebra::Vector3::new(ball[0], ball[1], scene.ball_rest_z()),
        goals: Vec::new(),
        wall: std::time::Instant::now(),
    };
    hand_session(
        settings,
        &start.driver(scenario),
        &world_from_base.inverse(),
        &base_from_home_tool,
    )
}

/// The synthetic glove session of a hand performing `motion` (a motion file's keyframes,
/// relative to where the hand starts) after `settings.rest` seconds at its first pose: what
/// `glove emulate --motion` plays (a weak hand stopping where its reach ends, slowed down).
/// Unlike a scenario, a motion says what the hand does, not where the tool should go, so it
/// can clutch, re-centre and turn the wrist.
pub fn motion_session(motion: &HandMotion, settings: &GloveSettings) -> SyntheticSession {
    let mut motion = motion.clone();
    for k in &mut motion.keyframes {
        k.t = settings.rest + settings.script_time(k.t);
        k.position = settings
            .limits
            .within_reach(nalgebra::Vector3::from(k.position))
            .into();
    }
    generate_for(&motion, settings, &settings.profile)
}

/// The glove stream of `motion` as `settings`' glove reads it through `profile`: its noise
/// seed, and the hand's tremor from the end of its rest.
fn generate_for(
    motion: &HandMotion,
    settings: &GloveSettings,
    profile: &SensorProfile,
) -> SyntheticSession {
    let options = SyntheticOptions {
        seed: settings.noise_seed,
        noise: settings.noise,
        quantise: true,
    };
    generate_shaking(motion, &settings.tremor, settings.rest, profile, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::EstimatorKind;
    use crate::glove::synthetic::HandLimits;

    fn session(limits: HandLimits) -> SyntheticSession {
        let robot = Robot::default_arm().unwrap();
        let mut glove = GloveSettings::new(SensorProfile::imu6_datasheet(), EstimatorKind::Full, 0);
        glove.limits = limits;
        glove_session(
            &robot,
            &SceneConfig::default(),
            &Scenario::default_scenario().unwrap(),
            None,
            &glove,
        )
    }

    /// The true hand's position at `t` (the truth sample nearest it).
    fn at(s: &SyntheticSession, t: f64) -> nalgebra::Vector3<f64> {
        let i = s.truth.partition_point(|h| h.t < t).min(s.truth.len() - 1);
        s.truth[i].position
    }

    #[test]
    fn a_slow_weak_hand_stops_where_its_reach_ends_slowed_down() {
        let full = session(HandLimits::FULL);
        let weak = session(HandLimits::SLOW_WEAK);
        let reach = HandLimits::SLOW_WEAK.reach.unwrap();
        let rest = 3.0;
        let (last_full, last_weak) = (full.truth.last().unwrap().t, weak.truth.last().unwrap().t);
        assert!(
            (last_weak - rest - 1.5 * (last_full - rest)).abs() < 0.02,
            "{last_full} {last_weak}"
        );
        // Script times 2 s (the hover) and 4 s (down at the ball): the full hand goes beyond
        // the weak one's reach at the ball, and the weak one stops at it, the same way.
        let (f, w) = (at(&full, rest + 2.0), at(&weak, rest + 3.0));
        assert!(f.norm() < reach && (w - f).norm() < 1e-3, "{w} against {f}");
        let (f, w) = (at(&full, rest + 4.0), at(&weak, rest + 6.0));
        assert!(f.norm() > reach + 0.02, "{f}");
        assert!(
            (w - f * (reach / f.norm())).norm() < 1e-3,
            "{w} against {f}"
        );
        let farthest = weak
            .truth
            .iter()
            .map(|h| h.position.norm())
            .fold(0.0, f64::max);
        assert!(farthest <= reach + 1e-9, "{farthest}");
    }

    #[test]
    fn a_hand_too_weak_or_too_slow_to_model_is_refused_by_name() {
        let mut glove = GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, 0);
        assert!(glove.validate().is_ok());
        for (reach, slowdown) in [
            (Some(0.01), 1.0),
            (Some(f64::INFINITY), 1.0),
            (Some(0.3), 0.5),
            (None, 5.0),
            (Some(f64::NAN), 1.0),
        ] {
            glove.limits = HandLimits { reach, slowdown };
            let e = glove.validate().unwrap_err().to_string();
            assert!(e.contains("reach") && e.contains("slowdown"), "{e}");
        }
    }
}
