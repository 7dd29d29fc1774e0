//! The scripted demo session: scenario → tool target → IK → joint motors → physics → grasp.

use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use crate::robot::{ArmController, GripperCommand, IkOptions, Robot};
use crate::scenario::{Scenario, ScriptedDriver};
use crate::world::{
    GraspCriteria, GraspMonitor, GraspObservation, GraspSummary, JointTargets, SceneConfig, World,
    WorldError,
};

#[derive(Clone, Debug)]
pub struct DemoOptions {
    pub scene: SceneConfig,
    pub scenario: Scenario,
    /// Where the scenario is anchored (x, y); default: the ball's place. Anchoring it
    /// elsewhere makes the arm close on nothing.
    pub anchor: Option<[f64; 2]>,
    pub control_hz: f64,
    /// Time simulated after the scenario ends, to see whether the ball stays put (s).
    pub tail: f64,
    pub criteria: GraspCriteria,
}

impl DemoOptions {
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scene: SceneConfig::default(),
            scenario,
            anchor: None,
            control_hz: 100.0,
            tail: 0.5,
            criteria: GraspCriteria::default(),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct DemoReport {
    pub robot: String,
    pub scenario: String,
    pub ball_start: [f64; 3],
    pub ball_end: [f64; 3],
    pub grasp: GraspSummary,
    pub sim_time: f64,
    pub wall_time: f64,
    pub real_time_factor: f64,
    pub physics_steps: u64,
    pub physics_hz: f64,
    pub control_hz: f64,
    /// Control ticks whose target the IK could not reach.
    pub ik_unreachable_ticks: usize,
    pub control_ticks: usize,
    /// Largest tool position error left by the IK (m), i.e. how far the closest reachable pose
    /// was from the target.
    pub max_ik_position_error: f64,
    /// Largest distance between the target and the achieved tool position (m).
    pub max_tracking_error: f64,
    /// When that largest tracking error happened (s).
    pub max_tracking_error_at: f64,
    /// Largest displacement of the ball in the tool frame while grasped and lifted, from where
    /// it sat when the lift began (m): how far it slipped in the fingers.
    pub max_slip: f64,
    /// Deepest finger-ball overlap seen (m).
    pub max_penetration: f64,
    /// Every body stayed finite, bounded and slower than the explosion limits.
    pub world_sane: bool,
    /// Arm joints at the end (config order).
    pub final_arm_q: Vec<f64>,
}

/// Runs the demo to the end and reports its outcome.
pub fn run(robot: Robot, options: &DemoOptions) -> Result<DemoReport, WorldError> {
    let wall = Instant::now();
    if !(1.0..=options.scene.physics_hz).contains(&options.control_hz) {
        return Err(WorldError::Scene(format!(
            "control rate {} Hz must be between 1 Hz and the physics rate",
            options.control_hz
        )));
    }
    let mut controller = ArmController::new(&robot, IkOptions::default());
    let robot_name = robot.model().name.clone();
    let base_from_home_tool = robot.chain.forward(&robot.config.home);
    let mut world = World::new(robot, options.scene.clone())?;
    let world_from_base = *world.world_from_base();
    let base_from_world = world_from_base.inverse();

    let ball_start = world.world_from_ball().translation.vector;
    let anchor_xy = options.anchor.unwrap_or([ball_start.x, ball_start.y]);
    let anchor = Vector3::new(anchor_xy[0], anchor_xy[1], ball_start.z);
    let driver = ScriptedDriver::new(
        options.scenario.clone(),
        anchor,
        world_from_base * base_from_home_tool,
    );

    let steps_per_tick = (options.scene.physics_hz / options.control_hz)
        .round()
        .max(1.0) as usize;
    let dt = world.dt();
    let tick_dt = dt * steps_per_tick as f64;
    let end = driver.scenario().duration() + options.tail.max(0.0);
    let mut monitor = GraspMonitor::new(options.criteria);
    let mut report_ticks = 0usize;
    let mut unreachable = 0usize;
    let mut max_ik_error = 0.0f64;
    let mut max_tracking = 0.0f64;
    let mut max_tracking_at = 0.0f64;
    let mut sane = true;
    let mut max_slip = 0.0f64;
    let mut max_penetration = 0.0f64;
    // The ball in the tool frame when the current lift began.
    let mut lifted_ball_in_tool: Option<Vector3<f64>> = None;

    while world.time() < end - 1e-9 {
        let t = world.time();
        let target = driver.sample(t);
        let state = world.state();
        let base_from_tool = base_from_world * target.world_from_tool;
        let out = controller.update(
            &base_from_tool,
            &target.weights,
            target.gripper,
            &state.arm_q,
            tick_dt,
        );
        report_ticks += 1;
        if !out.ik.converged() {
            unreachable += 1;
        }
        max_ik_error = max_ik_error.max(out.ik.position_error);
        let achieved = controller.solver().chain().forward(&state.arm_q);
        let tracking = (achieved.translation.vector - base_from_tool.translation.vector).norm();
        if tracking > max_tracking {
            max_tracking = tracking;
            max_tracking_at = t;
        }
        let gripper_closed = target.gripper == GripperCommand::Closed;
        world.command(&JointTargets {
            arm: out.arm,
            fingers: out.fingers,
        });
        for _ in 0..steps_per_tick {
            world.step();
            let contacts = world.finger_contacts();
            monitor.observe(&GraspObservation {
                t: world.time(),
                gripper_closed,
                all_fingers_in_contact: !contacts.is_empty() && contacts.iter().all(|&c| c),
                lift: world.ball_lift(),
                ball: world.world_from_ball().translation.vector.into(),
            });
            let pen = world.finger_penetration();
            max_penetration = max_penetration.max(pen);
            if !world.is_sane() {
                sane = false;
                break;
            }
        }
        if !sane {
            break;
        }
        // Slip: the ball's place in the tool frame, tracked from the start of each lift.
        let after = world.state();
        let world_from_tool = world_from_base * controller.solver().chain().forward(&after.arm_q);
        let ball_in_tool = world_from_tool
            .inverse_transform_point(&after.world_from_ball.translation.vector.into())
            .coords;
        let lifted = monitor.is_lifted();
        match (lifted, lifted_ball_in_tool) {
            (true, None) => lifted_ball_in_tool = Some(ball_in_tool),
            (true, Some(start)) => max_slip = max_slip.max((ball_in_tool - start).norm()),
            (false, _) => lifted_ball_in_tool = None,
        }
    }
    let final_state = world.state();
    let ball_end = final_state.world_from_ball.translation.vector;
    let wall_time = wall.elapsed().as_secs_f64();
    let sim_time = world.time();
    Ok(DemoReport {
        robot: robot_name,
        scenario: driver.scenario().name.clone(),
        ball_start: [ball_start.x, ball_start.y, ball_start.z],
        ball_end: [ball_end.x, ball_end.y, ball_end.z],
        grasp: monitor.into_summary(),
        sim_time,
        wall_time,
        real_time_factor: if wall_time > 0.0 {
            sim_time / wall_time
        } else {
            f64::INFINITY
        },
        physics_steps: (sim_time / dt).round() as u64,
        physics_hz: options.scene.physics_hz,
        control_hz: options.control_hz,
        ik_unreachable_ticks: unreachable,
        control_ticks: report_ticks,
        max_ik_position_error: max_ik_error,
        max_tracking_error: max_tracking,
        max_tracking_error_at: max_tracking_at,
        max_slip,
        max_penetration,
        world_sane: sane,
        final_arm_q: final_state.arm_q,
    })
}
