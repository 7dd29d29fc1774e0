//! Grasp outcomes of the scripted demo in the real physics world: successes over randomised
//! ball places, and the negative cases that must not count as a grasp.

use std::path::Path;

use glovetwin::robot::{DEFAULT_CONFIG, DEFAULT_URDF, PackagePaths, Robot, RobotConfig, Urdf};
use glovetwin::scenario::Scenario;
use glovetwin::session::{SessionInput, SessionOptions, SessionReport};
use glovetwin::world::GraspEventKind;
use glovetwin::world::PlacementConfig;
use glovetwin::world::{placement_for, random_ball_place};

fn options() -> SessionOptions {
    SessionOptions::default()
}

fn scenario() -> Scenario {
    Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"))
}

fn run(options: &SessionOptions) -> SessionReport {
    run_scenario(options, scenario())
}

fn default_arm() -> Robot {
    Robot::default_arm().unwrap_or_else(|e| panic!("default robot: {e}"))
}

fn run_scenario(options: &SessionOptions, scenario: Scenario) -> SessionReport {
    run_robot(default_arm(), options, scenario)
}

fn run_robot(robot: Robot, options: &SessionOptions, scenario: Scenario) -> SessionReport {
    glovetwin::session::run(robot, options, SessionInput::Scripted(scenario))
        .unwrap_or_else(|e| panic!("demo: {e}"))
}

/// assist6 with its right finger a mimic of the left (multiplier 1): one finger joint drives
/// both, as a Panda's second finger follows its first.
fn assist6_with_a_mimic_finger() -> Robot {
    let right = r#"<axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="20" velocity="0.15"/>"#;
    assert_eq!(
        DEFAULT_URDF.matches(right).count(),
        1,
        "assist6's right finger changed"
    );
    let urdf = DEFAULT_URDF.replace(
        right,
        &format!("{right}\n    <mimic joint=\"finger_left\" multiplier=\"1\" offset=\"0\"/>"),
    );
    let config = DEFAULT_CONFIG
        .replace(
            r#"finger_joints = ["finger_left", "finger_right"]"#,
            r#"finger_joints = ["finger_left"]"#,
        )
        .replace("open = [0.05, 0.05]", "open = [0.05]")
        .replace("closed = [0.0, 0.0]", "closed = [0.0]");
    let urdf = Urdf::from_str(
        &urdf,
        "assist6-mimic.urdf",
        Path::new("."),
        &PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let config =
        RobotConfig::from_toml(&config, "assist6-mimic.toml").unwrap_or_else(|e| panic!("{e}"));
    assert!(urdf.model.joints.iter().any(|j| j.mimic.is_some()));
    Robot::new(urdf, config, "assist6-mimic.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Where `demo --seed` places balls for `robot` in the default scene: its own reach.
fn placement(robot: &Robot) -> PlacementConfig {
    placement_for(robot, &options().scene, &scenario()).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_sane(r: &SessionReport) {
    assert!(r.world_sane, "the world exploded");
    assert!(r.final_arm_q.iter().all(|q| q.is_finite()));
    assert!(r.ball_end.iter().all(|v| v.is_finite()));
}

/// 24 ball places drawn over the reachable table area; 4 run per test so the harness can spread
/// them over the cores.
fn seeds_succeed(seeds: std::ops::Range<u64>) {
    seeds_succeed_with(default_arm, seeds);
}

fn seeds_succeed_with(robot: fn() -> Robot, seeds: std::ops::Range<u64>) {
    let p = placement(&robot());
    for seed in seeds {
        let mut o = options();
        o.scene.ball.position = random_ball_place(&o.scene, &p, seed);
        let r = run_robot(robot(), &o, scenario());
        // Mimic joints keep their rule while gripping (0 for a robot without any).
        assert!(
            r.max_mimic_error <= 0.001,
            "seed {seed}: a mimic joint was {:.2} mm off its rule",
            r.max_mimic_error * 1e3
        );
        assert_sane(&r);
        let g = &r.grasp;
        assert!(
            g.success,
            "seed {seed} (ball at {:?}): no grasp; events {:?}",
            r.ball_start, g.events
        );
        assert!(
            g.max_lift >= 0.05,
            "seed {seed}: lifted only {:.3} m",
            g.max_lift
        );
        assert!(
            g.max_hold >= 1.0,
            "seed {seed}: held only {:.2} s",
            g.max_hold
        );
        assert_eq!(
            g.drops, 0,
            "seed {seed}: dropped during lift or carry; events {:?}",
            g.events
        );
        // Held still in the fingers through lift, hold and carry: no slip, jitter or sinking in.
        assert!(
            r.max_slip < 0.002,
            "seed {seed}: ball slipped {:.2} mm in the fingers",
            r.max_slip * 1e3
        );
        assert!(
            r.max_penetration < 0.001,
            "seed {seed}: pads sank {:.2} mm into the ball",
            r.max_penetration * 1e3
        );
        // Carried 8 cm towards the base and let go there: the ball went with the fingers.
        let expected = [r.ball_start[0] - 0.08, r.ball_start[1]];
        let release = g
            .events
            .iter()
            .find(|e| e.kind == GraspEventKind::Released)
            .unwrap_or_else(|| panic!("seed {seed}: never released"));
        let off = (release.ball[0] - expected[0]).hypot(release.ball[1] - expected[1]);
        assert!(
            off < 0.02,
            "seed {seed}: ball let go {off:.3} m from where it was carried"
        );
        assert!(
            release.lift.abs() < 0.01,
            "seed {seed}: let go {:.3} m above the table",
            release.lift
        );
        // And it came to rest on the table, not the floor.
        assert!(
            (r.ball_end[2] - r.ball_start[2]).abs() < 0.005,
            "seed {seed}: ball ended at z {:.3}",
            r.ball_end[2]
        );
        assert!(
            r.ik_unreachable_ticks == 0,
            "seed {seed}: the scenario should be reachable"
        );
    }
}

#[test]
fn grasp_succeeds_seeds_0_to_3() {
    seeds_succeed(0..4);
}
#[test]
fn grasp_succeeds_seeds_4_to_7() {
    seeds_succeed(4..8);
}
#[test]
fn grasp_succeeds_seeds_8_to_11() {
    seeds_succeed(8..12);
}
#[test]
fn grasp_succeeds_seeds_12_to_15() {
    seeds_succeed(12..16);
}
#[test]
fn grasp_succeeds_seeds_16_to_19() {
    seeds_succeed(16..20);
}
#[test]
fn grasp_succeeds_seeds_20_to_23() {
    seeds_succeed(20..24);
}

/// assist6 without its fingers and tool point (a bare arm whose flange is `gripper_link`), and
/// a config for it, written to a temporary folder; `gripper` is the config's `[gripper]` table.
fn bare_assist6(gripper: &str, tool: &str) -> (tempfile::TempDir, Robot) {
    let cut = DEFAULT_URDF
        .find(r#"  <joint name="finger_left""#)
        .expect("assist6's fingers");
    let urdf = format!("{}</robot>\n", &DEFAULT_URDF[..cut]);
    let config = format!(
        r#"urdf = "bare.urdf"
base_link = "base_link"
arm_joints = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_roll_1", "wrist_pitch", "wrist_roll_2"]
home = [0.0, 0.3, 1.9, 0.0, 0.94, 0.0]
{tool}
{gripper}
"#
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bare.urdf"), urdf).unwrap();
    std::fs::write(dir.path().join("bare.toml"), config).unwrap();
    let robot = Robot::load(None, Some(&dir.path().join("bare.toml")), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    (dir, robot)
}

#[test]
fn a_bare_arm_with_the_add_on_gripper_mounted_grasps() {
    for seed in 0..4 {
        let (_dir, robot) = bare_assist6("[gripper]\nmount = \"gripper_link\"\nstroke = 0.05", "");
        assert_eq!(robot.config.tool_link, "glovetwin_tcp");
        assert_eq!(robot.config.finger_joints.len(), 2);
        let mut o = options();
        o.scene.ball.position = random_ball_place(&o.scene, &placement(&robot), seed);
        let r = run_robot(robot, &o, scenario());
        assert!(!r.reach_only);
        assert!(
            r.grasp.success && r.grasp.drops == 0 && r.max_slip < 0.002,
            "seed {seed}: {:?}, slip {:.2} mm",
            r.grasp.events,
            r.max_slip * 1e3
        );
    }
}

#[test]
fn an_arm_without_a_gripper_runs_reach_only_and_says_so() {
    let (_dir, robot) = bare_assist6(
        "",
        "tool_link = \"gripper_link\"\ntool_offset = { xyz = [0, 0, 0.085] }",
    );
    assert!(!robot.config.has_gripper());
    let r = run_robot(robot, &options(), scenario());
    assert!(r.reach_only && r.world_sane);
    assert!(!r.grasp.success);
    assert_eq!(r.ik_unreachable_ticks, 0, "the reach itself is reachable");
    // The tool went down to the ball: the scenario's reach was followed.
    assert!(r.max_tracking_error < 0.02, "{:.3} m", r.max_tracking_error);
}

/// assist6 with no tool link in its config: the tool point comes from the pads.
fn assist6_tool_from_the_fingers() -> Robot {
    let config = DEFAULT_CONFIG.replace("tool_link = \"tcp\"\n", "");
    let urdf = Urdf::from_str(
        DEFAULT_URDF,
        "assist6.urdf",
        Path::new("."),
        &PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let config = RobotConfig::from_toml(&config, "no-tool.toml").unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::new(urdf, config, "no-tool.toml").unwrap_or_else(|e| panic!("{e}"));
    assert!(robot.derived_tool.is_some());
    robot
}

#[test]
fn a_tool_point_found_from_the_fingers_grasps() {
    seeds_succeed_with(assist6_tool_from_the_fingers, 0..4);
}

#[test]
fn a_gripper_whose_second_finger_is_a_mimic_grasps_with_the_rule_kept() {
    // The follower is held at the leader's measured position every physics step: the ball
    // sits centred, does not slip, and is set down where it was carried.
    seeds_succeed_with(assist6_with_a_mimic_finger, 0..12);
}

#[test]
fn grasp_succeeds_at_the_corners_of_the_reachable_area() {
    let corners = glovetwin::world::corners(&options().scene, &placement(&default_arm()));
    assert_eq!(corners.len(), 4);
    for xy in corners {
        let mut o = options();
        o.scene.ball.position = xy;
        let report = run(&o);
        assert!(
            report.grasp.success,
            "ball at {xy:?}: {:?}",
            report.grasp.events
        );
        assert_eq!(
            report.grasp.drops, 0,
            "ball at {xy:?}: {:?}",
            report.grasp.events
        );
    }
}

#[test]
fn a_gripper_that_never_closes_grasps_nothing() {
    let r = run_scenario(&options(), scenario().never_closing());
    assert_sane(&r);
    assert!(!r.grasp.success);
    assert!(
        r.grasp.events.is_empty(),
        "events without closing: {:?}",
        r.grasp.events
    );
    // No contact event at all: the open fingers never closed on the ball. (The ball may still be
    // knocked: lowering the open gripper at the carry place can come down on it.)
    assert_eq!(r.grasp.max_lift, 0.0);
}

#[test]
fn closing_on_nothing_grasps_nothing() {
    let mut o = options();
    o.scene.ball.position = [0.45, 0.25];
    o.anchor = Some([0.45, -0.2]);
    let r = run(&o);
    assert_sane(&r);
    assert!(!r.grasp.success);
    let kinds: Vec<_> = r.grasp.events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        vec![GraspEventKind::Closed, GraspEventKind::Released]
    );
    let moved = (r.ball_end[0] - 0.45).hypot(r.ball_end[1] - 0.25);
    assert!(moved < 0.005, "the untouched ball moved {moved:.4} m");
}

#[test]
fn a_ball_out_of_reach_is_not_grasped_and_the_arm_stops_at_the_closest_pose() {
    let mut o = options();
    // A longer table, the ball 1.3 m out: beyond the arm's ~1.1 m from the base axis.
    o.scene.table.center = [0.85, 0.0, 0.70];
    o.scene.table.size = [1.3, 1.2, 0.04];
    o.scene.ball.position = [1.3, 0.0];
    let r = run(&o);
    assert_sane(&r);
    assert!(!r.grasp.success);
    assert!(
        r.ik_unreachable_ticks > 0,
        "the IK must flag the unreachable targets"
    );
    assert!(
        r.grasp
            .events
            .iter()
            .all(|e| e.kind != GraspEventKind::Contact)
    );
    // Closest pose: stretched out towards the ball, the tool still ~0.2–0.5 m short of it.
    assert!(
        r.max_ik_position_error > 0.15 && r.max_ik_position_error < 0.6,
        "closest-pose error {}",
        r.max_ik_position_error
    );
    let moved = (r.ball_end[0] - 1.3).hypot(r.ball_end[1]);
    assert!(moved < 0.005, "the ball out of reach moved {moved:.4} m");
}
