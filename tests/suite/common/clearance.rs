//! What the clearance tests share: a scripted press into the table, `demo` runs with a scene
//! and a scenario, how near a recording's arm came to an obstacle, and its interventions.

use std::path::Path;
use std::process::Command;

use glovetwin::analysis;
use glovetwin::record::{self, JointStateMsg, SafetyMsg};
use glovetwin::robot::{ClearanceModel, MeshProxy};
use glovetwin::session::safety;
use glovetwin::teleop::InterventionKind;

/// Home, over a spot 12 cm beside the ball, then 37 cm straight down in 0.3 s (through the
/// table top, 25 cm below the ball's centre), held there.
pub const PRESS: &str = r#"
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
pub struct Nearest {
    pub arm: f64,
    pub gripper: f64,
    pub arm_target: f64,
    pub gripper_target: f64,
}

pub fn nearest_to(recording: &Path, obstacle: &str) -> Nearest {
    let rec = record::read(recording).unwrap_or_else(|e| panic!("{e}"));
    let robot = analysis::recorded_robot(&rec).unwrap();
    let scene = analysis::recorded_scene(&rec).unwrap();
    let table: Vec<_> = safety::obstacles(&scene)
        .into_iter()
        .filter(|o| o.name == obstacle)
        .collect();
    assert_eq!(
        table.len(),
        1,
        "no obstacle '{obstacle}' in the recorded scene"
    );
    // Measured on the meshes themselves, not the guard's convex hulls (which read nearer).
    let model = ClearanceModel::with_meshes_as(&robot, MeshProxy::TriMesh).unwrap();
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
pub fn demo(dir: &Path, label: &str, scene: &str, scenario: Option<&str>) -> std::path::PathBuf {
    demo_with(dir, label, scene, scenario, &[])
}

/// As [`demo`], with more arguments for `demo` (a robot: `--config FILE`).
pub fn demo_with(
    dir: &Path,
    label: &str,
    scene: &str,
    scenario: Option<&str>,
    extra: &[&str],
) -> std::path::PathBuf {
    let scene_path = dir.join(format!("{label}-scene.toml"));
    std::fs::write(&scene_path, scene).unwrap();
    let out = dir.join(format!("{label}.mcap"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_glovetwin"));
    cmd.args(["demo", "--direct", "--scene"])
        .arg(&scene_path)
        .arg("--record")
        .arg(&out)
        .args(extra);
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

/// The recording's `/safety` messages of `kind`.
pub fn interventions(recording: &Path, kind: InterventionKind) -> Vec<SafetyMsg> {
    let rec = record::read(recording).unwrap();
    let all: Vec<SafetyMsg> = rec.json(record::topics_names::SAFETY).unwrap();
    all.into_iter().filter(|m| m.kind == kind).collect()
}

/// Where the tool is (world frame) `t` seconds into the demo's free reach: a `demo --direct`
/// run in `dir` without keep-outs, its measured joints through FK. The keep-out tests put their
/// box there, across the reach.
pub fn free_reach_tool_at(dir: &Path, t: f64) -> nalgebra::Point3<f64> {
    let free = demo(dir, "free", "", None);
    let rec = record::read(&free).unwrap();
    let robot = analysis::recorded_robot(&rec).unwrap();
    let scene = analysis::recorded_scene(&rec).unwrap();
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS).unwrap();
    let j = joints.iter().find(|j| j.t >= t).unwrap();
    let base_from_tool = robot
        .chain
        .forward(&j.position[..robot.config.arm_joints.len()]);
    scene.world_from_base() * nalgebra::Point3::from(base_from_tool.translation.vector)
}

/// A scene's `[[keep_out]]` box called "box", 8 cm on a side, centred at `c`.
pub fn keep_out_box(c: &nalgebra::Point3<f64>) -> String {
    format!(
        "[[keep_out]]\nname = \"box\"\nshape = \"box\"\ncenter = [{}, {}, {}]\nsize = [0.08, 0.08, 0.08]\n",
        c.x, c.y, c.z
    )
}
