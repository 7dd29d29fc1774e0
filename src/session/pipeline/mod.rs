//! The session pipeline: one type that wires the stages once — input (script or glove) →
//! tool target → IK → joint motors → physics → grasp — at their rates, with the outputs
//! (recording, live view) attached and the report collected. `demo`, `teleop` and
//! `replay --resim` are its users; they differ only in their [`Input`].
//!
//! Session time is the physics' own (steps / rate), never the wall clock: the wall clock
//! only paces a session (and times a live glove's lines), so a re-run from the same input
//! gives the same bits.

use std::sync::atomic::Ordering;
use std::time::Instant;

use nalgebra::Vector3;

use crate::record::JointStateMsg;
use crate::robot::{ArmController, ControlOutput, Pose, Robot};
use crate::teleop::Intervention;
use crate::world::{JointTargets, World};

pub use super::options::SessionOptions;

mod clock;
mod error;
mod physics;
mod ticks;

use clock::Clock;
use ticks::Ticks;

pub use error::SessionError;

use super::description::{DESCRIPTION_VERSION, RobotDescription, SessionDescription};
use super::input::live::LiveTiming;
use super::input::{ArmView, Command, Input, SessionInput, SessionStart, TickTiming};
use super::outputs::{SessionOutputs, SessionRecord, TickRecord};
use super::report::SessionReport;
use super::safety::{haptics_from_grasp, haptics_from_safety, keep_worst};

/// Longest time simulated after the script (s).
pub const MAX_TAIL_S: f64 = 3600.0;

/// Pace factors a session accepts: from a thousandth of real time to a million times it.
pub const PACE_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=1e6;

/// Runs a session of `robot` driven by `input` to its end and reports its outcome.
pub fn run(
    robot: Robot,
    options: &SessionOptions,
    input: SessionInput,
) -> Result<SessionReport, SessionError> {
    input.validate()?;
    let session = Session::new(robot, options)?;
    let mut input = input.open(&session.start());
    session.run(input.as_mut())
}

/// One session: the world, the controller and what they report, between the input and the
/// outputs.
pub struct Session<'a> {
    options: &'a SessionOptions,
    wall: Instant,
    world: World,
    controller: ArmController,
    robot_name: String,
    base_from_home_tool: Pose,
    ball_start: Vector3<f64>,
    steps_per_tick: usize,
    /// Session time of the last motor command (live inputs command between ticks too).
    last_command_t: f64,
    /// What limited the commands made between ticks since the last tick, the worst of each
    /// kind: the next tick reports them with its own (a refusal between ticks is still one).
    between_ticks: Vec<Intervention>,
    /// The tick under way: what its later physics steps and its end need.
    tick: TickUnderWay,
}

/// What a tick's command leaves for the physics steps of its period.
#[derive(Clone, Copy, Debug, Default)]
struct TickUnderWay {
    /// The physics step of the period that runs next (0: the tick itself).
    step: usize,
    gripper_closed: bool,
    /// When the tick's messages were written (latency only).
    recorded_at: Option<Instant>,
}

impl<'a> Session<'a> {
    /// Builds the world for `robot` in the options' scene.
    pub fn new(robot: Robot, options: &'a SessionOptions) -> Result<Self, SessionError> {
        let wall = Instant::now();
        // The scene first: a bad physics rate is said as such, not as a bad control rate.
        options.scene.validate()?;
        options.validate()?;
        if !(1.0..=options.scene.physics_hz).contains(&options.control_hz) {
            return Err(SessionError::ControlRate {
                hz: options.control_hz,
                physics_hz: options.scene.physics_hz,
            });
        }
        let controller =
            super::safety::controller_for(&robot, &options.scene, options.ik.options())
                .map_err(SessionError::Safety)?;
        let robot_name = robot.model().name.clone();
        let base_from_home_tool = robot.chain.forward(&robot.config.home);
        let world = World::new(robot, options.scene.clone())?;
        let ball_start = world.world_from_ball().translation.vector;
        let steps_per_tick = (options.scene.physics_hz / options.control_hz)
            .round()
            .max(1.0) as usize;
        Ok(Self {
            options,
            wall,
            world,
            controller,
            robot_name,
            base_from_home_tool,
            ball_start,
            steps_per_tick,
            last_command_t: 0.0,
            between_ticks: Vec::new(),
            tick: TickUnderWay::default(),
        })
    }

    /// The hand's start frame in the world, as the recording draws it: at the home tool point,
    /// with the base's axes (the mapping moves the tool along them).
    fn world_from_hand_start(&self) -> Pose {
        let world_from_base = self.world.world_from_base();
        let world_from_home_tool = world_from_base * self.base_from_home_tool;
        Pose::from_parts(world_from_home_tool.translation, world_from_base.rotation)
    }

    /// Where the session starts, for an input to anchor on.
    pub fn start(&self) -> SessionStart {
        let xy = self
            .options
            .anchor
            .unwrap_or([self.ball_start.x, self.ball_start.y]);
        let base_from_world = self.world.world_from_base().inverse();
        let others = self.world.world_from_other_balls();
        let goals = std::iter::once(self.ball_start)
            .chain(others.iter().map(|p| p.translation.vector))
            .map(|p| base_from_world.transform_point(&p.into()).coords)
            .collect();
        SessionStart {
            world_from_base: *self.world.world_from_base(),
            base_from_home_tool: self.base_from_home_tool,
            anchor: Vector3::new(xy[0], xy[1], self.ball_start.z),
            goals,
            wall: self.wall,
        }
    }

    fn describe(&self, input: &dyn Input) -> SessionDescription {
        let robot = self.world.robot();
        SessionDescription {
            version: DESCRIPTION_VERSION,
            session: self.options.kind.clone(),
            control_hz: self.options.control_hz,
            tail: self.options.tail,
            anchor: self.options.anchor,
            scene: self.options.scene.clone(),
            robot: RobotDescription {
                name: robot.model().name.clone(),
                urdf_origin: robot.urdf.origin.clone(),
                config: robot.config.clone(),
            },
            input: input.describe(),
            notes: self.options.notes.clone(),
            ik: self.options.ik,
        }
    }

    /// Runs the session to its end (or until stopped) and reports its outcome.
    ///
    /// The loop is the driver: it owns the one clock (`Clock`: none for a batch, the wall
    /// clock for a live link) and hands `step` one physics step at a time, which sees
    /// session time only (the link's arrival stamps were converted to session time at its
    /// edge). A session ends, or stops, only between ticks.
    pub fn run(mut self, input: &mut dyn Input) -> Result<SessionReport, SessionError> {
        let options = self.options;
        let mut out = SessionOutputs::open(
            options.record.as_deref(),
            options.live_view.clone(),
            &self.describe(input),
            self.world.robot(),
            &options.scene,
        );
        let end = match options.duration {
            Some(d) => d,
            None => input.end(options.tail.max(0.0)).unwrap_or(f64::INFINITY),
        };
        // A live link never runs ahead of the wall clock.
        let live = input.live().is_some_and(|h| h.wall_clock());
        let clock = Clock::new(self.wall, options.pace, live);
        let mut ticks = Ticks::new(options.criteria, self.joint_names(), clock.is_live());
        let mut interrupted = false;
        loop {
            if self.tick.step == 0 {
                if self.world.time() >= end - 1e-9 {
                    break;
                }
                if options
                    .stop
                    .as_ref()
                    .is_some_and(|s| s.load(Ordering::Relaxed))
                {
                    interrupted = true;
                    break;
                }
            }
            let late_us = clock.wait_until(self.world.time());
            if !self.step(late_us, input, &mut out, &mut ticks) {
                break;
            }
        }
        Ok(self.report(input, out, ticks, interrupted))
    }

    /// One physics step of the session, in session time: at a tick (the period's first
    /// step) the input's command becomes motor targets; between ticks a live input's news
    /// is acted on at once; then the physics steps, and a period's last step closes its tick
    /// (grasp events, slip). `late_us`: how late a live link's clock ran it. False when the
    /// world became unstable.
    fn step(
        &mut self,
        late_us: Option<f64>,
        input: &mut dyn Input,
        out: &mut SessionOutputs,
        ticks: &mut Ticks,
    ) -> bool {
        let at = self.tick.step;
        if at == 0 {
            if let Some(late_us) = late_us {
                ticks.started_late(late_us, 1e6 / self.options.control_hz);
            }
            self.tick(input, out, ticks);
        } else {
            self.react(input, out, ticks);
        }
        let sane = self.physics_step(self.tick.gripper_closed, ticks);
        // At the first step the targets are this tick's, already recorded; later steps use
        // targets the next tick records.
        let recorded = if at == 0 { self.tick.recorded_at } else { None };
        let traced = ticks
            .trace
            .stepped(self.world.time(), Instant::now(), recorded);
        out.session_records(traced.into_iter().map(SessionRecord::Latency));
        if !sane {
            return false;
        }
        self.tick.step = (at + 1) % self.steps_per_tick;
        if self.tick.step == 0 {
            self.end_tick(input, out, ticks);
        }
        true
    }

    /// Between ticks, before a physics step: an input that reacts to arrivals and has news by
    /// now is acted on at once — glove → estimate → target → IK → motor targets for this
    /// step, not the next tick.
    fn react(&mut self, input: &mut dyn Input, out: &mut SessionOutputs, ticks: &mut Ticks) {
        let t = self.world.time();
        if !input.live().is_some_and(|h| h.news_by(t)) {
            return;
        }
        let mut records = Vec::new();
        let command = input.command(t, &mut records);
        let arm_q = self.world.state().arm_q;
        // The limits hold in the arm's own clock, session time, not the wall clock: on a
        // loaded host the physics falls behind and catches up, and a step sized by wall time
        // then moved the targets up to 1.31x their speed limit in session time.
        let dt = (t - self.last_command_t).max(0.0);
        let control = self.control(&command, &arm_q, dt, t);
        let ik = Instant::now();
        self.apply(&control);
        // Recorded once the motors have their targets: the writes stay off the glove's path.
        out.input_records(&records);
        for i in command.interventions.iter().chain(&control.interventions) {
            keep_worst(&mut self.between_ticks, i);
        }
        let Some(hooks) = input.live() else {
            return;
        };
        if let Some(stages) = hooks.take_trace() {
            ticks.trace.commanded(stages, ik, Instant::now());
        }
        if let Some(arrived) = hooks.last_arrival().filter(|_| ticks.wall_clock) {
            ticks.latency_us.push(arrived.elapsed().as_secs_f64() * 1e6);
        }
    }

    /// The control step, the one place a command becomes motor targets: IK from the arm's
    /// joints `arm_q` over `dt` seconds, at session time `t`.
    fn control(&mut self, command: &Command, arm_q: &[f64], dt: f64, t: f64) -> ControlOutput {
        self.last_command_t = t;
        self.controller.update(
            &command.base_from_tool,
            &command.weights,
            command.gripper,
            arm_q,
            dt,
        )
    }

    fn apply(&mut self, control: &ControlOutput) {
        self.world.command(&JointTargets {
            arm: control.arm.clone(),
            fingers: control.fingers.clone(),
        });
    }

    fn joint_names(&self) -> Vec<String> {
        let c = &self.world.robot().config;
        c.arm_joints
            .iter()
            .chain(&c.finger_joints)
            .cloned()
            .collect()
    }

    /// One control tick: command, IK, recording, motor targets, the physics steps of one
    /// control period, grasp events and slip. False when the world became unstable.
    fn tick(&mut self, input: &mut dyn Input, out: &mut SessionOutputs, ticks: &mut Ticks) {
        let t = self.world.time();
        let tick_start = Instant::now();
        let state = self.world.state();
        let achieved = self.controller.solver().chain().forward(&state.arm_q);
        let base_from_ball = self.world.world_from_base().inverse() * state.world_from_ball;
        input.observe(&ArmView {
            t,
            base_from_tool: achieved,
            ball: base_from_ball.translation.vector,
        });
        let mut records = Vec::new();
        let command = input.command(t, &mut records);
        let tick_dt = self.world.dt() * self.steps_per_tick as f64;
        let dt = if input.live().is_some() {
            (t - self.last_command_t).clamp(0.0, tick_dt)
        } else {
            tick_dt
        };
        let control = self.control(&command, &state.arm_q, dt, t);
        let ik_at = Instant::now();
        let compute_us = tick_start.elapsed().as_secs_f64() * 1e6;
        out.input_records(&records);
        out.tick(t);
        let mut all = std::mem::take(&mut self.between_ticks);
        all.extend(
            command
                .interventions
                .iter()
                .chain(&control.interventions)
                .cloned(),
        );
        let edges = ticks.safety.observe(t, &all);
        out.session_records(edges.iter().cloned().map(SessionRecord::Safety));
        let last_event = ticks.monitor.summary().events.last().map(|e| e.kind);
        let timing = TickTiming {
            loop_us: compute_us,
            overruns: ticks.overruns,
        };
        if let Some(hooks) = input.live() {
            haptics_from_safety(&edges)
                .into_iter()
                .for_each(|h| hooks.feedback(h));
            hooks.status(t, last_event, timing, ticks.safety.active());
        }
        ticks
            .figures
            .observe(t, &control, &achieved, &command.base_from_tool);
        if out.is_active() {
            let tick = self.tick_record(t, &state, &command, &control, compute_us, ticks);
            out.session_records([SessionRecord::Tick(Box::new(tick))]);
        }
        let recorded_at = out.is_active().then(Instant::now);
        let traced = ticks.trace.recorded(recorded_at);
        out.session_records(traced.into_iter().map(SessionRecord::Latency));
        self.apply(&control);
        if let Some(stages) = input.live().and_then(|h| h.take_trace()) {
            ticks.trace.commanded(stages, ik_at, Instant::now());
        }
        self.tick.gripper_closed = command.gripper == crate::robot::GripperCommand::Closed;
        self.tick.recorded_at = recorded_at;
    }

    /// The end of a tick, after its period's physics steps: new grasp events recorded (and
    /// felt, on a live glove), and the ball's slip in the fingers.
    fn end_tick(&mut self, input: &mut dyn Input, out: &mut SessionOutputs, ticks: &mut Ticks) {
        let events = &ticks.monitor.summary().events;
        if events.len() > ticks.events_recorded {
            let new = &events[ticks.events_recorded..];
            out.session_records(new.iter().cloned().map(SessionRecord::Grasp));
            if let Some(hooks) = input.live() {
                haptics_from_grasp(new)
                    .into_iter()
                    .for_each(|h| hooks.feedback(h));
            }
            ticks.events_recorded = events.len();
        }
        self.measure_slip(ticks, self.tick.gripper_closed);
    }

    /// The tick as the outputs record it.
    fn tick_record(
        &mut self,
        t: f64,
        state: &crate::world::WorldState,
        command: &Command,
        control: &ControlOutput,
        compute_us: f64,
        ticks: &Ticks,
    ) -> TickRecord {
        let joints = JointStateMsg {
            effort: self.world.motor_efforts(),
            t,
            names: ticks.joint_names.to_vec(),
            position: state
                .arm_q
                .iter()
                .chain(&state.fingers_q)
                .copied()
                .collect(),
            // Fingers have no recorded velocity: 0, as JSON has no NaN.
            velocity: state
                .arm_qd
                .iter()
                .copied()
                .chain(state.fingers_q.iter().map(|_| f64::NAN))
                .map(|v| if v.is_finite() { v } else { 0.0 })
                .collect(),
            target: control
                .arm
                .iter()
                .chain(&control.fingers)
                .copied()
                .collect(),
        };
        let v = state.ball_velocity;
        TickRecord {
            t,
            base_frame: self.world.robot().config.base_link.clone(),
            base_from_tool: command.base_from_tool,
            ik: control.ik.clone(),
            inverse_condition: control.inverse_condition,
            compute_us,
            marker: ticks.safety.marker(),
            joints,
            links: self.world.link_poses(),
            world_from_ball: state.world_from_ball,
            ball_velocity: [v.x, v.y, v.z],
            world_from_other_balls: state.world_from_other_balls.clone(),
            world_from_hand_start: self.world_from_hand_start(),
            finger_contacts: state.finger_contacts.clone(),
            finger_forces: state.finger_forces.clone(),
        }
    }

    fn report(
        self,
        input: &mut dyn Input,
        out: SessionOutputs,
        mut ticks: Ticks,
        interrupted: bool,
    ) -> SessionReport {
        let mut out = out;
        let edges = ticks.safety.finish(self.world.time());
        out.session_records(edges.into_iter().map(SessionRecord::Safety));
        let (recording, recording_error) = out.finish();
        let final_state = self.world.state();
        let ball_end = final_state.world_from_ball.translation.vector;
        let wall_time = self.wall.elapsed().as_secs_f64();
        let sim_time = self.world.time();
        let from_input = input.report();
        let live_timing = ticks.wall_clock.then(|| {
            let period_us = 1e6 / self.options.control_hz;
            LiveTiming::from_samples(&mut ticks.latency_us, &mut ticks.late_us, period_us)
        });
        let f = ticks.figures;
        let b = self.ball_start;
        SessionReport {
            robot: self.robot_name,
            scenario: input.label(),
            ball_start: [b.x, b.y, b.z],
            ball_end: [ball_end.x, ball_end.y, ball_end.z],
            grasp: ticks.monitor.into_summary(),
            sim_time,
            wall_time,
            real_time_factor: if wall_time > 0.0 {
                sim_time / wall_time
            } else {
                f64::INFINITY
            },
            physics_steps: (sim_time / self.world.dt()).round() as u64,
            physics_hz: self.options.scene.physics_hz,
            control_hz: self.options.control_hz,
            ik_unreachable_ticks: f.unreachable,
            control_ticks: f.ticks,
            max_ik_position_error: f.max_ik_error,
            max_tracking_error: f.max_tracking,
            max_tracking_error_at: f.max_tracking_at,
            max_slip: ticks.slip.max_slip,
            max_penetration: ticks.max_penetration,
            grip_force: ticks.grip.mean(),
            max_mimic_error: ticks.max_mimic_error,
            reach_only: !self.world.robot().config.has_gripper(),
            world_sane: ticks.sane,
            final_arm_q: final_state.arm_q,
            glove: from_input.glove,
            live: from_input.live,
            live_timing,
            safety: ticks.safety.totals(),
            interrupted,
            recording,
            recording_error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{GripperCommand, IkWeights};
    use crate::session::description::InputDescription;
    use crate::session::input::{InputRecord, InputReport};

    /// An input of the test's own: the home pose for one second, gripper open.
    struct Hold {
        target: Pose,
        commands: usize,
    }

    impl Input for Hold {
        fn describe(&self) -> InputDescription {
            InputDescription::Direct {
                scenario: crate::scenario::Scenario::default_scenario().unwrap(),
            }
        }
        fn label(&self) -> String {
            "hold".into()
        }
        fn end(&self, _tail: f64) -> Option<f64> {
            Some(1.0)
        }
        fn command(&mut self, _t: f64, _records: &mut Vec<InputRecord>) -> Command {
            self.commands += 1;
            Command {
                base_from_tool: self.target,
                gripper: GripperCommand::Open,
                weights: IkWeights::FULL,
                interventions: Vec::new(),
            }
        }
        fn report(&self) -> InputReport {
            InputReport::default()
        }
    }

    #[test]
    fn any_input_drives_the_pipeline_at_the_control_rate() {
        let robot = Robot::default_arm().unwrap();
        let home = robot.config.home.clone();
        let options = SessionOptions::default();
        let session = Session::new(robot, &options).unwrap();
        let mut input = Hold {
            target: session.start().base_from_home_tool,
            commands: 0,
        };
        let report = session.run(&mut input).unwrap();
        assert_eq!(input.commands, 100);
        assert_eq!(report.control_ticks, 100);
        assert_eq!(report.physics_steps, 500);
        assert_eq!(report.scenario, "hold");
        assert!(report.world_sane && !report.grasp.success);
        assert_eq!(report.ik_unreachable_ticks, 0);
        // Held at home: the joints stay where they started (the motors sag ~2 mrad under
        // gravity).
        for (q, h) in report.final_arm_q.iter().zip(&home) {
            assert!((q - h).abs() < 1e-2, "{q} vs {h}");
        }
    }

    #[test]
    fn a_control_rate_above_the_physics_rate_is_refused() {
        let options = SessionOptions {
            control_hz: 1000.0,
            ..SessionOptions::default()
        };
        let e = Session::new(Robot::default_arm().unwrap(), &options)
            .err()
            .map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("control rate")));
    }
}
