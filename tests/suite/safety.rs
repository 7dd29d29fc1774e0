//! The clearance guard end to end: `glovetwin demo` drives the tool down into the table at
//! over 1 m/s, away from the ball; from the recording's measured joints, the arm's links stay
//! out of the table's margin and the fingers never reach it. The same run with the guard off
//! drives them into it, so the check can fail.

use crate::common;

use std::path::Path;
use std::process::Command;

use glovetwin::record::SafetyEdge;
use glovetwin::session::safety;
use glovetwin::teleop::InterventionKind;

use crate::common::clearance::{
    Nearest, PRESS, demo, free_reach_tool_at, interventions, keep_out_box, nearest_to,
};

fn press(dir: &Path, safety_on: bool) -> (Nearest, std::path::PathBuf) {
    let scene = format!("[safety]\nenabled = {safety_on}\n");
    let out = demo(dir, &format!("press-{safety_on}"), &scene, Some(PRESS));
    (nearest_to(&out, "table"), out)
}

#[test]
fn the_tool_driven_into_the_table_stops_at_the_margin() {
    let dir = tempfile::tempdir().unwrap();
    let (on, recording) = press(dir.path(), true);
    eprintln!("guard on: {on:?}");
    // The guard's promise is on the targets: the scene's default margins, 2 cm for the arm's
    // links and 5 mm for the fingers.
    assert!(
        on.arm_target >= 0.02 - 1e-4 && on.gripper_target >= 0.005 - 1e-4,
        "{on:?}"
    );
    // The arm lags its targets by its tracking error: the links keep most of their margin and
    // nothing touches the table.
    assert!(on.arm >= 0.015 && on.gripper > 0.0, "{on:?}");
    // The user sees it: a collision intervention that starts as the tool nears the table,
    // names the table, holds, and ends with its duration; `eval` counts it.
    let hits = interventions(&recording, InterventionKind::Collision);
    let start = hits.iter().find(|m| m.edge == SafetyEdge::Start);
    let end = hits.iter().find(|m| m.edge == SafetyEdge::End);
    assert!(
        start.is_some_and(|m| m.t > 2.0 && m.t < 2.6 && m.cause.contains("table")),
        "{hits:?}"
    );
    assert!(
        end.is_some_and(|m| m.scale == 0.0 && m.duration > 1.0),
        "{hits:?}"
    );
    let eval = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["eval", "--json"])
        .arg(&recording)
        .output()
        .unwrap();
    let scores: serde_json::Value = serde_json::from_slice(&eval.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&eval.stderr)));
    let counted = &scores["sessions"][0]["safety"]["collision"];
    assert!(counted["episodes"].as_u64() >= Some(1), "{scores}");
    assert!(counted["seconds"].as_f64() > Some(1.0), "{scores}");
    let (off, recording) = press(dir.path(), false);
    assert!(
        off.gripper == 0.0 && off.gripper_target == 0.0 && off.arm_target < 0.02,
        "without the guard the arm should reach the table: {off:?}"
    );
    assert!(interventions(&recording, InterventionKind::Collision).is_empty());
}

#[test]
fn a_keep_out_box_across_the_reach_is_never_entered() {
    let dir = tempfile::tempdir().unwrap();
    // Where the tool is 1.5 s into the reach without a keep-out: the box goes there.
    let p = free_reach_tool_at(dir.path(), 1.5);
    let keep_out = |enabled: bool| format!("[safety]\nenabled = {enabled}\n{}", keep_out_box(&p));
    let on_recording = demo(dir.path(), "on", &keep_out(true), None);
    let on = nearest_to(&on_recording, "keep-out 'box'");
    let named = interventions(&on_recording, InterventionKind::Collision);
    assert!(
        named.iter().any(|m| m.cause.contains("keep-out 'box'")),
        "the keep-out is not named on /safety: {named:?}"
    );
    let off = nearest_to(
        &demo(dir.path(), "off", &keep_out(false), None),
        "keep-out 'box'",
    );
    eprintln!("keep-out: guard on {on:?}, off {off:?}");
    assert!(
        off.gripper == 0.0 || off.arm == 0.0,
        "without the guard the arm should pass through the box: {off:?}"
    );
    // From a keep-out the whole arm, gripper included, keeps the full 2 cm margin.
    assert!(
        on.arm_target >= 0.02 - 1e-4 && on.gripper_target >= 0.02 - 1e-4,
        "{on:?}"
    );
    assert!(
        on.arm > 0.01 && on.gripper > 0.01,
        "the arm came near the keep-out: {on:?}"
    );
}

/// The tool targets of a wrist turning through its singularity: xArm6's joint 5 from +0.5 to
/// −0.5 rad in 2 s (its axes 4 and 6 line up at 0), the other joints at home; each target
/// tilted by `miss` rad about the tool's x axis, so the path passes that near the singularity.
fn through_the_wrist(robot: &glovetwin::robot::Robot, miss: f64) -> Vec<glovetwin::robot::Pose> {
    let tilt = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), miss);
    (0..=300)
        .map(|i| {
            let s = (i as f64 / 200.0).min(1.0);
            let mut q = robot.config.home.clone();
            q[4] = 0.5 - s;
            let p = robot.chain.forward(&q);
            glovetwin::robot::Pose::from_parts(p.translation, p.rotation * tilt)
        })
        .collect()
}

/// What a controller did over [`through_the_wrist`]: the largest joint speed and acceleration
/// of its targets as shares of the limits, the lowest inverse condition number, how far
/// joint 4 turned, and the ticks with a singularity intervention.
#[derive(Debug)]
struct WristRun {
    speed: f64,
    accel: f64,
    iota_min: f64,
    joint4_turn: f64,
    singular_ticks: usize,
    /// How far the tool is from the path's last target at the end (m).
    final_error: f64,
}

fn turn_the_wrist(safety_on: bool, miss: f64) -> WristRun {
    turn_the_wrist_with(safety_on, miss, None)
}

fn turn_the_wrist_with(safety_on: bool, miss: f64, singular_slow: Option<f64>) -> WristRun {
    use glovetwin::robot::{GripperCommand, IkMode, IkWeights, inverse_condition};
    let robot = common::shipped("xarm6");
    let mut scene = glovetwin::world::SceneConfig::default();
    scene.safety.enabled = safety_on;
    if let Some(v) = singular_slow {
        scene.safety.singular_slow = v;
    }
    let accel_per_velocity = scene.safety.joint_accel;
    let mut c = safety::controller_for(&robot, &scene, IkMode::Tracking.options()).unwrap();
    // The glove's weights: the tool's own axis is free.
    let w = IkWeights {
        position: [1.0; 3],
        rotation: [1.0, 1.0, 0.0],
    };
    let targets = through_the_wrist(&robot, miss);
    let dt = 0.01;
    let mut q = robot.config.home.clone();
    for _ in 0..300 {
        q = c.update(&targets[0], &w, GripperCommand::Open, &q, dt).arm;
    }
    let q0 = q.clone();
    let mut v_prev = vec![0.0; q.len()];
    let mut run = WristRun {
        speed: 0.0,
        accel: 0.0,
        iota_min: 1.0,
        joint4_turn: 0.0,
        singular_ticks: 0,
        final_error: 0.0,
    };
    for t in &targets {
        let out = c.update(t, &w, GripperCommand::Open, &q, dt);
        for (i, l) in robot.chain.limits.iter().enumerate() {
            let v = (out.arm[i] - q[i]) / dt;
            run.speed = run.speed.max(v.abs() / l.velocity);
            let a = (v - v_prev[i]) / dt;
            run.accel = run.accel.max(a.abs() / (accel_per_velocity * l.velocity));
            v_prev[i] = v;
        }
        q = out.arm.clone();
        run.iota_min = run.iota_min.min(inverse_condition(&robot.chain, &q, &w));
        run.joint4_turn = run.joint4_turn.max((q[3] - q0[3]).abs());
        run.singular_ticks += out
            .interventions
            .iter()
            .filter(|i| i.kind == glovetwin::teleop::InterventionKind::Singularity)
            .count();
    }
    let last = targets[targets.len() - 1].translation.vector;
    run.final_error = (robot.chain.forward(&q).translation.vector - last).norm();
    run
}

#[test]
fn a_wrist_turned_past_its_singularity_slows_without_a_jerk_a_spin_or_a_halt() {
    for miss in [0.0, 0.02, 0.05] {
        let on = turn_the_wrist(true, miss);
        let limits_only = turn_the_wrist_with(true, miss, Some(0.0));
        let off = turn_the_wrist(false, miss);
        eprintln!(
            "{miss} rad from the singularity: with the layer {on:?}; joint limits only {limits_only:?}; without {off:?}"
        );
        // Within the joints' speed and acceleration limits: never stopped in one tick.
        assert!(on.speed <= 1.0 + 1e-9 && on.accel <= 1.0 + 1e-6, "{on:?}");
        // And no halt: a second after the path's end the tool is at its last target.
        assert!(on.final_error < 0.005, "{on:?}");
        if miss > 0.0 {
            // Beside the singularity the wrist's rolls would spin: slowed, said so.
            assert!(on.singular_ticks > 5, "{on:?}");
            // Without the layer the same path turns the wrist with steps the acceleration
            // limit would not allow: the checks above can fail.
            assert!(off.accel > 5.0, "{off:?}");
        }
    }
    // 0.02 rad beside it, tracking the path exactly spins joint 4 half a turn at full speed; the
    // damped step takes the wrist through the singular region instead.
    let (on, limits_only) = (
        turn_the_wrist(true, 0.02),
        turn_the_wrist_with(true, 0.02, Some(0.0)),
    );
    assert!(
        on.joint4_turn < 1.0 && limits_only.joint4_turn > 2.5,
        "{on:?} {limits_only:?}"
    );
}
