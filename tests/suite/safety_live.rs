//! The safety layer through the real pty path: `glove emulate` plays a synthetic raw glove
//! onto a pseudo-terminal, `teleop` reads it, estimates the hand, maps it and drives the arm.
//! The glove drives the tool into the table at 1.2 m/s, reaches through a keep-out box, and
//! turns xArm6's wrist through its singularity; each run checks what the recording's joints
//! did, not what the controller meant to do.

use crate::common;

use std::path::Path;
use std::process::{Command, Stdio};

use glovetwin::analysis;
use glovetwin::record::{self, JointStateMsg};
use glovetwin::teleop::InterventionKind;

use crate::common::clearance::{
    PRESS, free_reach_tool_at, interventions, keep_out_box, nearest_to,
};
use crate::common::pty::live_session;

/// The press through the real path: `glove emulate` performs [`PRESS`] with a synthetic raw
/// glove onto a pseudo-terminal (the hand 37 cm down in 0.3 s), `teleop` reads it, estimates
/// the hand, maps it and drives the arm. The tool target is asked into the table; the arm's targets keep the margins, nothing
/// touches the table, and the hold is on `/safety`.
/// One live session: `glove emulate` with `emulator` arguments on a fresh pty (it starts
/// sending 1.5 s after), `teleop` with `teleop` arguments reading it for `seconds`; returns
/// the recording, in `dir` under `label`.
fn live(
    dir: &Path,
    label: &str,
    emulator: &[&str],
    teleop: &[&str],
    seconds: f64,
) -> std::path::PathBuf {
    let _one_at_a_time = live_session();
    let link = dir.join(format!("{label}-glove"));
    let recording = dir.join(format!("{label}.mcap"));
    let mut glove = common::pty::emulator(&[&["--delay", "1.5"], emulator].concat(), &link);
    let out = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args(["teleop", "--no-foxglove", "--quiet", "--json", "--duration"])
        .arg(seconds.to_string())
        .args(teleop)
        .arg("--port")
        .arg(&link)
        .arg("--record")
        .arg(&recording)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let _ = glove.kill();
    let _ = glove.wait();
    assert!(
        out.status.success(),
        "{label}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    recording
}

/// Writes `text` into `dir` as `name` and returns its path as a string.
fn file(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

/// The press through the real path: `glove emulate` performs [`PRESS`] with a synthetic raw
/// glove onto a pseudo-terminal (the hand 37 cm down in 0.3 s), `teleop` reads it, estimates
/// the hand, maps it and drives the arm. The tool target is asked into the table; the arm's
/// targets keep the margins, nothing touches the table, and the hold is on `/safety`.
#[test]
fn a_glove_driving_the_tool_into_the_table_over_a_pty_stops_at_the_margin() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = file(dir.path(), "press.toml", PRESS);
    // The hand comes down at 1.2 m/s: let the target follow it that fast.
    let recording = live(
        dir.path(),
        "press",
        &["--scenario", &scenario],
        &["--max-tool-speed", "1.5"],
        9.5,
    );
    let near = nearest_to(&recording, "table");
    eprintln!("pty press: {near:?}");
    assert!(
        near.arm_target >= 0.02 - 1e-4 && near.gripper_target >= 0.005 - 1e-4,
        "{near:?}"
    );
    assert!(near.gripper > 0.0 && near.arm > 0.01, "{near:?}");
    // It was asked into the table: the tool target went below the table's top.
    let rec = record::read(&recording).unwrap();
    let scene = analysis::recorded_scene(&rec).unwrap();
    let top = scene.table.center[2] + 0.5 * scene.table.size[2];
    let lowest = glovetwin::analysis::tool_targets(&rec)
        .into_iter()
        .map(|p| (scene.world_from_base() * nalgebra::Point3::from(p)).z)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < top,
        "the target stayed {:.3} m above the table",
        lowest - top
    );
    let hits = interventions(&recording, InterventionKind::Collision);
    assert!(
        hits.iter().any(|m| m.cause.contains("table")),
        "no collision hold on /safety: {hits:?}"
    );
    // A live session's own topics, checked against their schemas by an independent validator.
    let validated = common::json_topics_validated(&recording);
    for topic in ["/safety", "/latency", "/glove/serial"] {
        assert!(
            validated
                .lines()
                .any(|l| l.starts_with(&format!("{topic} "))),
            "{topic} not validated:\n{validated}"
        );
    }
}

/// How far `p` is from an axis-aligned box (0 inside it).
fn outside_box(p: &nalgebra::Point3<f64>, center: &nalgebra::Point3<f64>, size: f64) -> f64 {
    let d = (p - center).abs().add_scalar(-0.5 * size);
    d.map(|v| v.max(0.0)).norm()
}

/// The demo's reach through the real path with an 8 cm keep-out box where the tool is 1.5 s
/// into a free reach: the glove asks the tool through the box, the arm goes round it with the
/// whole margin, and the hold names the box.
#[test]
fn a_glove_reaching_through_a_keep_out_box_over_a_pty_never_enters_it() {
    let dir = tempfile::tempdir().unwrap();
    let center = free_reach_tool_at(dir.path(), 1.5);
    let keep_out = keep_out_box(&center);
    let scene_path = file(dir.path(), "keep-out.toml", &keep_out);
    let recording = live(dir.path(), "keep-out", &[], &["--scene", &scene_path], 10.0);
    let near = nearest_to(&recording, "keep-out 'box'");
    let rec = record::read(&recording).unwrap();
    let scene = analysis::recorded_scene(&rec).unwrap();
    let deepest = glovetwin::analysis::tool_targets(&rec)
        .into_iter()
        .map(|p| {
            outside_box(
                &(scene.world_from_base() * nalgebra::Point3::from(p)),
                &center,
                0.08,
            )
        })
        .fold(f64::INFINITY, f64::min);
    eprintln!("pty keep-out: {near:?}; the tool target came within {deepest:.3} m of the box");
    // The hand asked the tool into the margin (so the guard had something to refuse)…
    assert!(
        deepest < 0.01,
        "the tool target kept {deepest:.3} m from the box"
    );
    // …and the whole arm, gripper included, kept the full 2 cm on its targets; measured, it
    // kept most of it and never touched.
    assert!(
        near.arm_target >= 0.02 - 1e-4 && near.gripper_target >= 0.02 - 1e-4,
        "{near:?}"
    );
    assert!(near.arm > 0.01 && near.gripper > 0.01, "{near:?}");
    let named = interventions(&recording, InterventionKind::Collision);
    assert!(
        named.iter().any(|m| m.cause.contains("keep-out 'box'")),
        "the keep-out is not named on /safety: {named:?}"
    );
}

/// A hand motion that turns xArm6's tool as its wrist joint 5 would turn from home (1.05 rad)
/// to −0.35 rad, through 0 where joints 4 and 6 line up, in seven 0.5 s segments, then holds
/// still for 2.5 s; the hand moves with the tool's point, so only the wrist has to turn.
fn wrist_turn(robot: &glovetwin::robot::Robot) -> String {
    let home = robot.chain.forward(&robot.config.home);
    // Tilted 0.02 rad about the tool's x axis from the first segment on, the path passes just
    // beside the singularity: where an unguarded wrist spins joints 4 and 6 against each other.
    let tilt = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), 0.02);
    let mut text = String::from("name = \"through-the-wrist\"\n");
    for (k, t) in (0..=7)
        .chain([7])
        .zip([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 6.0])
    {
        let mut q = robot.config.home.clone();
        q[4] += (-0.35 - q[4]) * k as f64 / 7.0;
        let p = robot.chain.forward(&q);
        let d = p.translation.vector - home.translation.vector;
        let tool = if k == 0 {
            p.rotation
        } else {
            p.rotation * tilt
        };
        let (roll, pitch, yaw) = (tool * home.rotation.inverse()).euler_angles();
        text += &format!(
            "[[keyframe]]\nt = {t}\nposition = [{}, {}, {}]\nroll_deg = {}\npitch_deg = {}\nyaw_deg = {}\n",
            d.x,
            d.y,
            d.z,
            roll.to_degrees(),
            pitch.to_degrees(),
            yaw.to_degrees()
        );
    }
    text
}

/// What the arm did over a live [`wrist_turn`]: the fastest joint target and measured joint
/// speed as shares of the limits, how far joints 4 and 6 turned, the lowest inverse condition,
/// where joint 5 ended and the position error left; and of the tool target, how far it moved
/// once the hand had stopped and how far its displacement over the turn missed the hand's.
#[derive(Debug)]
struct WristLive {
    target_speed: f64,
    speed: f64,
    turn4: f64,
    turn6: f64,
    iota: f64,
    wrist_end: f64,
    final_error: f64,
    rest_drift: f64,
    displacement_miss: f64,
}

/// The noise seed of the wrist test's glove: the same seed is the same glove, in the six-face
/// procedure its calibration is fitted from and in the session.
const WRIST_GLOVE_SEED: &str = "5";

/// Calibrates the datasheet glove of seed [`WRIST_GLOVE_SEED`] as a user would at the desk: its
/// six-face procedure synthesized, then fitted by `glove calibrate`; returns the calibration.
fn calibrated_datasheet_glove(dir: &Path) -> String {
    let procedure = dir.join("six-face.csv");
    let calibration = dir.join("glove.toml");
    for args in [
        vec![
            "glove",
            "synthesize",
            "six-face",
            "--profile",
            "imu6-datasheet",
            "--seed",
            WRIST_GLOVE_SEED,
            "--out",
            procedure.to_str().unwrap(),
        ],
        vec![
            "glove",
            "calibrate",
            procedure.to_str().unwrap(),
            "--out",
            calibration.to_str().unwrap(),
        ],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    calibration.to_str().unwrap().to_owned()
}

fn wrist_live(
    dir: &Path,
    robot: &glovetwin::robot::Robot,
    calibration: &str,
    safety_on: bool,
) -> WristLive {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/xarm6/xarm6.urdf");
    let motion = file(dir, "wrist.toml", &wrist_turn(robot));
    let label = format!("wrist-{safety_on}");
    let scene = file(
        dir,
        &format!("{label}.toml"),
        &format!("[safety]\nenabled = {safety_on}\n"),
    );
    // The datasheet glove, calibrated: turning 80° in 3.5 s, its scale and cross-axis errors
    // as shipped would leak gravity into the position (30–115 cm by the end of the turn, seeds
    // 0–7), the arm would follow the leak, and that, not the wrist, would decide the run.
    let datasheet = ["--profile", "imu6-datasheet"];
    let recording = live(
        dir,
        &label,
        &[
            &["--motion", &motion, "--seed", WRIST_GLOVE_SEED],
            &datasheet[..],
        ]
        .concat(),
        &[
            &["--format", "raw", "--calibration", calibration][..],
            &datasheet,
            &["--robot", urdf.to_str().unwrap(), "--scene", &scene],
        ]
        .concat(),
        11.0,
    );
    let rec = record::read(&recording).unwrap();
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS).unwrap();
    let (mut target_speed, mut speed) = (0.0f64, 0.0f64);
    // Target speeds over 50 ms (five ticks): a live tick's command is limited over its
    // wall-clock time, its record is spaced by session time, and over single ticks that read
    // 1.009 of the limit once on a loaded machine; over five ticks the clocks agree.
    for w in joints.windows(6) {
        let dt = w[5].t - w[0].t;
        if dt <= 0.0 {
            continue;
        }
        for (i, l) in robot.chain.limits.iter().enumerate() {
            target_speed =
                target_speed.max((w[5].target[i] - w[0].target[i]).abs() / dt / l.velocity);
        }
    }
    for j in &joints {
        for (i, l) in robot.chain.limits.iter().enumerate() {
            speed = speed.max(j.velocity[i].abs() / l.velocity);
        }
    }
    let q0 = &joints[0].position;
    let turn = |i: usize| {
        joints
            .iter()
            .map(|j| (j.position[i] - q0[i]).abs())
            .fold(0.0, f64::max)
    };
    let iks: Vec<glovetwin::record::IkMsg> = rec.json(record::topics_names::IK).unwrap();
    let (rest_drift, displacement_miss) = target_over_the_turn(&rec, robot);
    WristLive {
        rest_drift,
        displacement_miss,
        target_speed,
        speed,
        turn4: turn(3),
        turn6: turn(5),
        iota: iks
            .iter()
            .filter_map(|m| m.inverse_condition)
            .fold(1.0, f64::min),
        wrist_end: joints.last().unwrap().position[4],
        final_error: iks.last().map_or(1.0, |m| m.position_error),
    }
}

/// Of the tool target over a live [`wrist_turn`] (the glove's 3 s rest, then its motion):
/// how far it moved from the moment the hand stopped to the end, and how far its
/// displacement from the rest before to the end missed the hand's. Times are the glove's own
/// clock (`/glove/raw`), placed on session time by its first sample.
fn target_over_the_turn(rec: &record::Recording, robot: &glovetwin::robot::Robot) -> (f64, f64) {
    let raw: Vec<serde_json::Value> = rec.json("/glove/raw").unwrap();
    let first = &raw[0];
    let session_at = |glove_s: f64| {
        first["t"].as_f64().unwrap() - first["clock_ms"].as_f64().unwrap() * 1e-3 + glove_s
    };
    let (moves, stops) = (session_at(3.0), session_at(6.5));
    let targets = common::pty::tool_targets(rec);
    let at = |t: f64| {
        targets
            .iter()
            .find(|(s, _)| *s >= t)
            .unwrap_or_else(|| panic!("no target after {t} s"))
            .1
    };
    let settled = at(stops);
    let rest_drift = targets
        .iter()
        .filter(|(s, _)| *s >= stops)
        .map(|(_, p)| (p - settled).norm())
        .fold(0.0, f64::max);
    let mut q = robot.config.home.clone();
    let home = robot.chain.forward(&q);
    q[4] = -0.35;
    let hand = robot.chain.forward(&q).translation.vector - home.translation.vector;
    let target = targets.last().unwrap().1 - at(moves - 0.2);
    (rest_drift, (target - hand).norm())
}

/// The wrist turned just beside its singularity over the real path, by a calibrated datasheet
/// glove: no joint target faster than its limit, no measured joint much faster, no wrist flip
/// (joints 4 and 6 stay near where they were), the arm ends where the hand asked, went where
/// the hand went, and rests when it rests. Unguarded, joint 4 turns further and the joints
/// overrun.
#[test]
fn a_glove_turning_xarm6s_wrist_past_its_singularity_over_a_pty_never_spins_it() {
    let dir = tempfile::tempdir().unwrap();
    let robot = common::shipped("xarm6");
    let calibration = calibrated_datasheet_glove(dir.path());
    let on = wrist_live(dir.path(), &robot, &calibration, true);
    let off = wrist_live(dir.path(), &robot, &calibration, false);
    eprintln!("pty wrist: guard on {on:?}\n           guard off {off:?}");
    // It went past: joint 5 crossed 0 and the arm came near the singularity. (The glove's
    // centimetre of position error moves the arm, and with it where joint 5 ends: −0.29 to
    // −0.38 over seeds 1, 2, 3 and 5, for the −0.35 the hand's turn asks.)
    assert!(on.wrist_end < -0.25, "{on:?}");
    assert!(on.iota < 0.01, "{on:?}");
    assert!(
        on.target_speed <= 1.0 + 1e-6,
        "a joint target too fast: {on:?}"
    );
    assert!(on.speed <= 1.05, "a joint too fast: {on:?}");
    assert!(on.turn4 < 1.0 && on.turn6 < 1.0, "a wrist flip: {on:?}");
    assert!(on.final_error < 0.005, "{on:?}");
    // The calibrated datasheet glove: the arm rests with the hand, and it went where the hand
    // went (the allowance: 15 % of the 33 cm plus 1 cm).
    for run in [&on, &off] {
        assert!(run.rest_drift < 0.002, "the arm moved at rest: {run:?}");
        assert!(run.displacement_miss < 0.059, "{run:?}");
    }
    // Unguarded, the same glove turns joint 4 further and drives the measured joints past
    // their limits (1.18–1.49× over seeds 1, 2, 3 and 5, runs repeated; guarded, 0.51–0.99×).
    // How far joint 4 spins depends on how close the estimate's path passes: 2.0 rad with a
    // noise-free glove, 0.40–0.93 with these.
    assert!(off.turn4 > on.turn4, "{off:?} against {on:?}");
    assert!(
        off.speed > 1.1,
        "without the guard a joint should overrun: {off:?}"
    );
}
