//! The shipped real-arm layouts beyond assist6, each through the synthetic glove as a user runs
//! it: a Panda-like 7-DOF arm whose second finger is a mimic, an xArm6-like arm with a four-bar
//! gripper of five mimic joints, and a bare iiwa-like 7-DOF arm with the add-on gripper mounted.
//! For each: 20 seeded ball places drawn from its own reach, the grasp held without slipping
//! (≤ 3 mm), set down within 2 cm of where it was carried, the mimic rule kept (≤ 1 mm for a
//! prismatic finger, ≤ 0.01 rad for a linkage), and a recording Foxglove can draw.

use crate::common;

use std::path::{Path, PathBuf};

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::record::{self, topics_names as topic};
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions, SessionReport};
use glovetwin::world::GraspEventKind;
use glovetwin::world::{CARRY_BACK, placement_for, random_ball_place};

/// A shipped robot: its directory name under robots/, and its mimic bound (m or rad).
struct Shipped {
    name: &'static str,
    mimic_bound: f64,
}

const PANDA: Shipped = Shipped {
    name: "panda7",
    mimic_bound: 0.001,
};
const XARM: Shipped = Shipped {
    name: "xarm6",
    mimic_bound: 0.01,
};
const IIWA: Shipped = Shipped {
    name: "iiwa7",
    mimic_bound: 0.0,
};

fn path(robot: &Shipped, ext: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{0}/{0}.{ext}", robot.name))
}

fn load(robot: &Shipped) -> Robot {
    common::shipped(robot.name)
}

fn scenario() -> Scenario {
    Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"))
}

/// The demo for `robot` through the glove (or, `direct`, from the scenario's own targets), the
/// ball placed by `seed` within its reach.
fn run(robot: &Shipped, seed: u64, direct: bool, record: Option<PathBuf>) -> SessionReport {
    let arm = load(robot);
    let mut o = SessionOptions::default();
    let p = placement_for(&arm, &o.scene, &scenario()).unwrap_or_else(|e| panic!("{e}"));
    o.scene.ball.position = random_ball_place(&o.scene, &p, seed);
    o.record = record;
    let input = if direct {
        SessionInput::Scripted(scenario())
    } else {
        let glove = GloveSettings::new(SensorProfile::imu6(), EstimatorKind::Full, seed);
        SessionInput::SyntheticGlove {
            scenario: scenario(),
            glove,
        }
    };
    glovetwin::session::run(arm, &o, input).unwrap_or_else(|e| panic!("{}: {e}", robot.name))
}

/// Where the ball was let go and came to rest, from the place the scenario carried it to
/// (8 cm towards the base from its start), m.
fn set_down(r: &SessionReport, at: &str) -> (f64, f64) {
    let expected = [r.ball_start[0] - CARRY_BACK, r.ball_start[1]];
    let released = r
        .grasp
        .events
        .iter()
        .find(|e| e.kind == GraspEventKind::Released)
        .unwrap_or_else(|| panic!("{at}: never released"));
    let off = |p: &[f64]| (p[0] - expected[0]).hypot(p[1] - expected[1]);
    (off(&released.ball), off(&r.ball_end))
}

fn held_without_slipping(robot: &Shipped, r: &SessionReport, at: &str) {
    let g = &r.grasp;
    assert!(r.world_sane, "{at}: the world exploded");
    assert!(!r.reach_only, "{at}: no gripper");
    assert!(g.success, "{at}: no grasp; events {:?}", g.events);
    assert_eq!(g.drops, 0, "{at}: dropped; events {:?}", g.events);
    assert!(g.max_lift >= 0.05, "{at}: lifted only {:.3} m", g.max_lift);
    assert!(g.max_hold >= 1.0, "{at}: held only {:.2} s", g.max_hold);
    assert!(
        r.max_slip <= 0.003,
        "{at}: the ball slipped {:.2} mm in the fingers",
        r.max_slip * 1e3
    );
    assert!(
        r.max_mimic_error <= robot.mimic_bound.max(1e-9),
        "{at}: a mimic joint was {:.4} off its rule (bound {})",
        r.max_mimic_error,
        robot.mimic_bound
    );
    assert!(
        (r.ball_end[2] - r.ball_start[2]).abs() < 0.005,
        "{at}: the ball ended at z {:.3}, not on the table",
        r.ball_end[2]
    );
}

/// Each seed twice: driven straight from the scenario, the ball is let go within 2 cm of where
/// the scenario carried it (and rolls at most 5 cm on); through the glove the hand's own
/// tracking error (up to about 1.5 cm) comes on top, so within 3.5 cm.
fn grasps(robot: &Shipped, seeds: std::ops::Range<u64>) {
    for seed in seeds {
        let direct = run(robot, seed, true, None);
        let at = format!(
            "{} seed {seed} direct (ball at {:?})",
            robot.name, direct.ball_start
        );
        held_without_slipping(robot, &direct, &at);
        let (released, rest) = set_down(&direct, &at);
        assert!(
            released <= 0.02,
            "{at}: let go {released:.3} m from where it was carried"
        );
        assert!(rest <= 0.05, "{at}: rolled on to {rest:.3} m from there");
        let glove = run(robot, seed, false, None);
        let at = format!(
            "{} seed {seed} glove (ball at {:?})",
            robot.name, glove.ball_start
        );
        held_without_slipping(robot, &glove, &at);
        let (released, _) = set_down(&glove, &at);
        assert!(
            released <= 0.035,
            "{at}: let go {released:.3} m from where it was carried"
        );
        eprintln!(
            "{at}: slip {:.2} mm, mimic {:.4}, let go {:.1} mm (direct {:.1})",
            glove.max_slip * 1e3,
            glove.max_mimic_error,
            released * 1e3,
            set_down(&direct, "").0 * 1e3
        );
    }
}

#[test]
fn panda7_grasps_through_the_glove_seeds_0_to_9() {
    grasps(&PANDA, 0..10);
}
#[test]
fn panda7_grasps_through_the_glove_seeds_10_to_19() {
    grasps(&PANDA, 10..20);
}
#[test]
fn xarm6_grasps_through_the_glove_seeds_0_to_9() {
    grasps(&XARM, 0..10);
}
#[test]
fn xarm6_grasps_through_the_glove_seeds_10_to_19() {
    grasps(&XARM, 10..20);
}
#[test]
fn iiwa7_grasps_through_the_glove_seeds_0_to_9() {
    grasps(&IIWA, 0..10);
}
#[test]
fn iiwa7_grasps_through_the_glove_seeds_10_to_19() {
    grasps(&IIWA, 10..20);
}

/// Foxglove draws the robot from its recording: every link with visuals is in /scene, every
/// frame an entity or a pose message names is placed by /tf, and each JSON message validates
/// against its topic's schema (Python's `jsonschema`, an independent validator).
fn foxglove_draws(robot: &Shipped) {
    use prost::Message;
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = dir.path().join(format!("{}.mcap", robot.name));
    let report = run(robot, 0, false, Some(file.clone()));
    assert!(report.grasp.success);
    let rec = record::read(&file).unwrap_or_else(|e| panic!("{e}"));
    let first = |name: &str| {
        rec.messages
            .iter()
            .find(|m| m.0 == name)
            .map(|m| m.2.clone())
            .unwrap_or_else(|| panic!("{}: no {name}", robot.name))
    };
    let scene = foxglove::messages::SceneUpdate::decode(first(topic::SCENE).as_slice())
        .unwrap_or_else(|e| panic!("{e}"));
    let tf = foxglove::messages::FrameTransforms::decode(first(topic::TF).as_slice())
        .unwrap_or_else(|e| panic!("{e}"));
    let placed =
        |frame: &str| frame == "world" || tf.transforms.iter().any(|t| t.child_frame_id == frame);
    let arm = load(robot);
    let with_visuals: Vec<&str> = arm
        .urdf
        .description
        .links
        .iter()
        .filter(|l| !l.visual.is_empty())
        .map(|l| l.name.as_str())
        .collect();
    assert!(with_visuals.len() >= 8, "{}: {with_visuals:?}", robot.name);
    for link in &with_visuals {
        let id = format!("link/{link}");
        let e = scene
            .entities
            .iter()
            .find(|e| e.id == id)
            .unwrap_or_else(|| panic!("{}: {id} missing from /scene", robot.name));
        let shapes = e.cubes.len() + e.cylinders.len() + e.spheres.len() + e.triangles.len();
        assert!(
            shapes + e.models.len() > 0,
            "{}: {id} draws nothing",
            robot.name
        );
        assert!(
            placed(&e.frame_id),
            "{}: no transform to {}",
            robot.name,
            e.frame_id
        );
    }
    for name in [topic::HAND_POSE, topic::TOOL_TARGET, topic::BALL_POSE] {
        let pose = foxglove::messages::PoseInFrame::decode(first(name).as_slice())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            placed(&pose.frame_id),
            "{}: {name} is in frame '{}', which /tf does not place",
            robot.name,
            pose.frame_id
        );
    }
    let script = r#"
import json, sys
try:
    from mcap.reader import make_reader
    from jsonschema import Draft202012Validator
except ImportError as e:
    sys.exit(f"{e.name} is missing: scripts/test installs mcap and jsonschema")
n = 0
with open(sys.argv[1], "rb") as f:
    validators = {}
    for schema, channel, message in make_reader(f).iter_messages():
        if schema.encoding != "jsonschema":
            continue
        if channel.topic not in validators:
            doc = json.loads(schema.data)
            if not doc.get("properties"):
                sys.exit(f"{channel.topic}: its schema names no fields")
            validators[channel.topic] = Draft202012Validator(doc)
        errors = list(validators[channel.topic].iter_errors(json.loads(message.data)))
        if errors:
            sys.exit(f"{channel.topic}: {errors[0].message}")
        n += 1
print(n)
"#;
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    assert!(
        out.status.success(),
        "{}: {}",
        robot.name,
        String::from_utf8_lossy(&out.stderr)
    );
    let n: usize = String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .unwrap_or(0);
    assert!(n > 1000, "{}: only {n} JSON messages validated", robot.name);
}

#[test]
fn foxglove_draws_panda7() {
    foxglove_draws(&PANDA);
}
#[test]
fn foxglove_draws_xarm6() {
    foxglove_draws(&XARM);
}
#[test]
fn foxglove_draws_iiwa7() {
    foxglove_draws(&IIWA);
}

#[test]
fn each_shipped_robot_reaches_its_own_sector_and_robot_init_finds_its_gripper() {
    // The iiwa-like arm cannot carry a ball 0.45 m out (its elbow limit): its placement starts
    // further out than assist6's; the xArm-like draft finds the four-bar's drive joint.
    let scene = SessionOptions::default().scene;
    let iiwa = placement_for(&load(&IIWA), &scene, &scenario()).unwrap_or_else(|e| panic!("{e}"));
    assert!(iiwa.min_radius > 0.45, "{iiwa:?}");
    let urdf = glovetwin::robot::Urdf::from_file(
        &path(&XARM, "urdf"),
        &glovetwin::robot::PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let draft =
        glovetwin::robot::draft_config(&urdf, "xarm6.urdf").unwrap_or_else(|e| panic!("{e}"));
    assert!(
        draft.contains("finger_joints = [\"drive_joint\"]"),
        "{draft}"
    );
    assert!(
        draft.contains(
            "arm_joints = [\"joint1\", \"joint2\", \"joint3\", \"joint4\", \"joint5\", \"joint6\"]"
        ),
        "{draft}"
    );
}
