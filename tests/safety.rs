//! The clearance guard end to end: `glovetwin demo` drives the tool down into the table at
//! over 1 m/s, away from the ball; from the recording's measured joints, the arm's links stay
//! out of the table's margin and the fingers never reach it. The same run with the guard off
//! drives them into it, so the check can fail.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

use std::path::Path;
use std::process::Command;

use glovetwin::record::{self, JointStateMsg};
use glovetwin::robot::clearance::ClearanceModel;
use glovetwin::session::{replay, safety};

/// Home, over a spot 12 cm beside the ball, then 37 cm straight down in 0.3 s (through the
/// table top, 25 cm below the ball's centre), held there.
const PRESS: &str = r#"
name = "press-into-table"
yaw_free = true
[[waypoint]]
t = 0.0
phase = "home"
home = true
gripper = "open"
[[waypoint]]
t = 2.0
phase = "approach"
at = [0.12, 0.0, 0.12]
gripper = "open"
[[waypoint]]
t = 2.3
phase = "press"
at = [0.12, 0.0, -0.25]
gripper = "open"
[[waypoint]]
t = 4.0
phase = "hold"
at = [0.12, 0.0, -0.25]
gripper = "open"
"#;

/// How near the arm's links (not the gripper's) and the gripper's came to the table over a
/// recording: measured, and as the joint targets placed them.
#[derive(Debug)]
struct Nearest {
    arm: f64,
    gripper: f64,
    arm_target: f64,
    gripper_target: f64,
}

fn nearest_to(recording: &Path, obstacle: &str) -> Nearest {
    let rec = record::read(recording).unwrap_or_else(|e| panic!("{e}"));
    let robot = replay::recorded_robot(&rec).unwrap();
    let scene = replay::recorded_scene(&rec).unwrap();
    let table: Vec<_> = safety::obstacles(&scene)
        .into_iter()
        .filter(|o| o.name == obstacle)
        .collect();
    assert_eq!(
        table.len(),
        1,
        "no obstacle '{obstacle}' in the recorded scene"
    );
    let model = ClearanceModel::new(&robot).unwrap();
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS).unwrap();
    assert!(joints.len() > 300, "{} joint states", joints.len());
    let n_arm = robot.config.arm_joints.len();
    let at = |q: &[f64]| {
        let c = model
            .query(
                &robot,
                &robot.dof_vector(&q[..n_arm], &q[n_arm..]),
                &table,
                1.0,
            )
            .unwrap();
        (
            c.arm.map_or(1.0, |n| n.distance),
            c.gripper.map_or(1.0, |n| n.distance),
        )
    };
    let mut n = Nearest {
        arm: 1.0,
        gripper: 1.0,
        arm_target: 1.0,
        gripper_target: 1.0,
    };
    for j in &joints {
        let (a, g) = at(&j.position);
        let (at_, gt) = at(&j.target);
        n.arm = n.arm.min(a);
        n.gripper = n.gripper.min(g);
        n.arm_target = n.arm_target.min(at_);
        n.gripper_target = n.gripper_target.min(gt);
    }
    n
}

/// Runs `demo --direct` with `scene` (TOML) and, when given, `scenario` (TOML), both written
/// into `dir` under `label`; returns the recording.
fn demo(dir: &Path, label: &str, scene: &str, scenario: Option<&str>) -> std::path::PathBuf {
    let scene_path = dir.join(format!("{label}-scene.toml"));
    std::fs::write(&scene_path, scene).unwrap();
    let out = dir.join(format!("{label}.mcap"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_glovetwin"));
    cmd.args(["demo", "--direct", "--scene"])
        .arg(&scene_path)
        .arg("--record")
        .arg(&out);
    if let Some(text) = scenario {
        let path = dir.join(format!("{label}-scenario.toml"));
        std::fs::write(&path, text).unwrap();
        cmd.arg("--scenario").arg(path);
    }
    let o = cmd.output().unwrap();
    assert!(
        out.exists(),
        "no recording: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn press(dir: &Path, safety_on: bool) -> Nearest {
    let scene = format!("[safety]\nenabled = {safety_on}\n");
    let out = demo(dir, &format!("press-{safety_on}"), &scene, Some(PRESS));
    nearest_to(&out, "table")
}

#[test]
fn the_tool_driven_into_the_table_stops_at_the_margin() {
    let dir = tempfile::tempdir().unwrap();
    let on = press(dir.path(), true);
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
    let off = press(dir.path(), false);
    assert!(
        off.gripper == 0.0 && off.gripper_target == 0.0 && off.arm_target < 0.02,
        "without the guard the arm should reach the table: {off:?}"
    );
}

#[test]
fn a_keep_out_box_across_the_reach_is_never_entered() {
    let dir = tempfile::tempdir().unwrap();
    // Where the tool is 1.5 s into the reach without a keep-out: the box goes there.
    let free = demo(dir.path(), "free", "", None);
    let rec = record::read(&free).unwrap();
    let robot = replay::recorded_robot(&rec).unwrap();
    let scene = replay::recorded_scene(&rec).unwrap();
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS).unwrap();
    let j = joints.iter().find(|j| j.t >= 1.5).unwrap();
    let n_arm = robot.config.arm_joints.len();
    let base_from_tool = robot.chain.forward(&j.position[..n_arm]);
    let p = scene.world_from_base() * nalgebra::Point3::from(base_from_tool.translation.vector);
    let keep_out = |enabled: bool| {
        format!(
            "[safety]\nenabled = {enabled}\n[[keep_out]]\nname = \"box\"\nshape = \"box\"\ncenter = [{}, {}, {}]\nsize = [0.08, 0.08, 0.08]\n",
            p.x, p.y, p.z
        )
    };
    let on = nearest_to(
        &demo(dir.path(), "on", &keep_out(true), None),
        "keep-out 'box'",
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
