//! The binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Sessions record by default: keep the tests' recordings out of the repository.
fn recordings_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("glovetwin-cli-tests-{}", std::process::id()))
}

fn glovetwin(args: &[&str]) -> Output {
    let recordings = recordings_dir();
    crate::common::glovetwin_with(args, &[("GLOVETWIN_RECORDINGS", recordings.as_os_str())])
}

/// A run that succeeded, its `--json` output parsed; both streams shown when it did not.
fn json_ok(o: &Output) -> serde_json::Value {
    let (out, err) = text(o);
    assert!(o.status.success(), "{out}\n{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn demo_on_its_defaults_grasps_and_reports_the_outcome() {
    let o = glovetwin(&["demo"]);
    let (out, err) = text(&o);
    assert!(
        o.status.success(),
        "exit {:?}\n{out}\n{err}",
        o.status.code()
    );
    for needle in [
        "grasp success  yes",
        "lift height",
        "hold time",
        "sim time",
        "wall time",
        "real-time",
        "held",
    ] {
        assert!(out.contains(needle), "'{needle}' missing from:\n{out}");
    }
}

#[test]
fn demo_without_closing_exits_non_zero() {
    let o = glovetwin(&["demo", "--no-close"]);
    let (out, _) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("grasp success  NO"), "{out}");
}

#[test]
fn demo_with_a_robot_from_files_and_json_output() {
    let o = glovetwin(&[
        "demo",
        "--robot",
        "robots/assist6/assist6.urdf",
        "--seed",
        "5",
        "--json",
    ]);
    let report = json_ok(&o);
    assert_eq!(report["grasp"]["success"], true);
    assert!(report["grasp"]["max_hold"].as_f64().unwrap_or(0.0) >= 1.0);
    assert!(report["real_time_factor"].as_f64().unwrap_or(0.0) > 0.0);
    // --seed moved the ball off its default place.
    assert_ne!(report["ball_start"][0].as_f64(), Some(0.45));
}

#[test]
fn robot_check_prints_the_tree_and_the_tool_pose() {
    let o = glovetwin(&[
        "robot",
        "check",
        "robots/assist6/assist6.urdf",
        "--config",
        "robots/assist6/assist6.toml",
        "--fk",
        "0,0.3,1.9,0,0.94,0,0.05,0.05",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    for needle in [
        "8 DOF",
        "shoulder_pan",
        "finger_right",
        "tool frame: tcp",
        "pose of tcp in base_link",
        "position",
    ] {
        assert!(out.contains(needle), "'{needle}' missing from:\n{out}");
    }
}

#[test]
fn robot_check_json_fk_matches_the_library() {
    let q = [0.1, -0.4, 1.2, 0.5, -0.3, 0.7, 0.02, 0.03];
    let arg = q.map(|v| v.to_string()).join(",");
    let o = glovetwin(&[
        "robot",
        "check",
        "robots/assist6/assist6.urdf",
        "--fk",
        &arg,
        "--json",
    ]);
    let v = json_ok(&o);
    // Without a config the tool frame is the leaf of the longest chain.
    assert_eq!(v["tool_link"], "tcp");
    assert_eq!(v["dof"], 8);
    let urdf = glovetwin::robot::Urdf::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/assist6/assist6.urdf"),
        &glovetwin::robot::PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let expected = urdf
        .model
        .link_pose("tcp", &q)
        .unwrap_or_else(|e| panic!("{e}"));
    for i in 0..3 {
        let got = v["fk"]["position"][i].as_f64().unwrap_or(f64::NAN);
        assert!((got - expected.translation.vector[i]).abs() < 1e-12);
    }
    let o = glovetwin(&[
        "robot",
        "check",
        "robots/assist6/assist6.urdf",
        "--fk",
        &arg,
        "--link",
        "forearm_link",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v["fk"]["link"], "forearm_link");
}

#[test]
fn robot_check_resolves_package_meshes() {
    let o = glovetwin(&[
        "robot",
        "check",
        "tests/fixtures/urdf/meshes.urdf",
        "--package-path",
        "tests/fixtures/pkg",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    let o = glovetwin(&["robot", "check", "tests/fixtures/urdf/meshes.urdf"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("mesh 'package://meshkit/meshes/cube.stl' not found"),
        "{err}"
    );
}

#[test]
fn robot_check_prints_the_fk_of_a_urdf_whose_visual_meshes_are_missing_with_a_warning() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let urdf = dir.path().join("drawn.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="drawn">
  <link name="base">
    <visual><geometry><mesh filename="package://lost_description/meshes/base.dae"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="tip"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="1"/>
  </joint>
  <link name="tip"/>
</robot>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let path = urdf.to_string_lossy().into_owned();
    let o = glovetwin(&["robot", "check", &path, "--fk", "0.5", "--json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        err.contains("warning:") && err.contains("package://lost_description/meshes/base.dae"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(1));
    let z = v["fk"]["position"][2].as_f64().unwrap_or(f64::NAN);
    assert!((z - 0.2).abs() < 1e-12, "tip at z {z}");
    // What draws or simulates the robot still needs the mesh.
    let o = glovetwin(&["demo", "--robot", &path]);
    assert!(!o.status.success());
}

#[test]
fn robot_init_drafts_a_config_that_grasps_and_demo_points_to_it() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let urdf = dir.path().join("arm.urdf");
    std::fs::write(&urdf, glovetwin::robot::DEFAULT_URDF).unwrap_or_else(|e| panic!("{e}"));
    let u = urdf.to_string_lossy().into_owned();
    // Without a config, demo says how to get one.
    let (_, err) = text(&glovetwin(&["demo", "--robot", &u]));
    assert!(err.contains("glovetwin robot init"), "{err}");
    let draft = dir.path().join("arm.toml");
    let d = draft.to_string_lossy().into_owned();
    let o = glovetwin(&["robot", "init", &u, "--out", &d]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    for needle in [
        "urdf = \"arm.urdf\"",
        "base_link = \"base_link\"",
        r#"arm_joints = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_roll_1", "wrist_pitch", "wrist_roll_2"]"#,
        r#"finger_joints = ["finger_left", "finger_right"]"#,
        "open = [0.0500, 0.0500]",
        "closed = [0.0000, 0.0000]",
        "the tool pointing down",
    ] {
        assert!(
            out.contains(needle),
            "'{needle}' missing from the draft:\n{out}"
        );
    }
    assert!(!out.contains("mid-ranges"), "IK found no home:\n{out}");
    // The draft is a working config: the robot loads and the scripted grasp succeeds.
    let o = glovetwin(&["demo", "--direct", "--config", &d]);
    assert!(o.status.success(), "{:?}", text(&o));
    // And it is not written over without --force.
    let o = glovetwin(&["robot", "init", &u, "--out", &d]);
    assert!(!o.status.success());
    assert!(
        glovetwin(&["robot", "init", &u, "--out", &d, "--force"])
            .status
            .success()
    );
}

#[test]
fn bad_input_gets_a_clear_error_and_no_panic() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let broken = dir.path().join("broken.urdf");
    std::fs::write(&broken, "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='zzz'/></joint></robot>")
        .unwrap_or_else(|e| panic!("{e}"));
    let b = broken.to_string_lossy().into_owned();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["robot", "check", &b],
            "joint 'j' names child link 'zzz', which is not defined",
        ),
        (
            vec!["robot", "check", "does/not/exist.urdf"],
            "cannot read does/not/exist.urdf",
        ),
        (
            vec![
                "robot",
                "check",
                "robots/assist6/assist6.urdf",
                "--fk",
                "1,2",
            ],
            "--fk has 2 values",
        ),
        (
            vec![
                "demo",
                "--robot",
                &b,
                "--config",
                "robots/assist6/assist6.toml",
            ],
            "not defined",
        ),
        (
            vec!["demo", "--config", "nope.toml"],
            "cannot read nope.toml",
        ),
    ];
    for (args, needle) in cases {
        let o = glovetwin(&args);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {out}{err}");
        assert!(err.contains(needle), "{args:?}: '{needle}' not in {err}");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    }
    let o = glovetwin(&["demo", "--ball", "nan,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!text(&o).1.contains("panicked"));
}

const FIXTURE: &str = "tests/fixtures/seed2010/seed2010-reach-turn-grasp";

fn rms_from(stderr: &str) -> f64 {
    number_after(stderr, "position RMS ")
}

/// The number after `label` in a `--truth` summary line (cm).
fn number_after(stderr: &str, label: &str) -> f64 {
    stderr
        .split(label)
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no '{label}' in: {stderr}"))
}

#[test]
fn glove_estimate_seed_reproduces_the_2010_firmware_output_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let serial = dir.path().join("serial.txt");
    let poses = dir.path().join("poses.csv");
    let raw = format!("{FIXTURE}.raw.csv");
    let o = glovetwin(&[
        "glove",
        "estimate",
        &raw,
        "--estimator",
        "seed",
        "--serial-out",
        &serial.to_string_lossy(),
        "--out",
        &poses.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let ours = std::fs::read(&serial).unwrap_or_else(|e| panic!("{e}"));
    let theirs = std::fs::read(format!(
        "{}/{FIXTURE}.serial.txt",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        ours, theirs,
        "the printed lines differ from the 2010 firmware's"
    );
    let csv = std::fs::read_to_string(&poses).unwrap_or_else(|e| panic!("{e}"));
    assert!(csv.starts_with("t,x,y,z,qx,qy,qz,qw,yaw,pitch,roll,vx,vy,vz,grip,still"));
    assert_eq!(
        csv.lines().count(),
        129,
        "a header and one row per loop sample"
    );
}

#[test]
fn glove_estimate_full_lands_far_closer_to_the_truth_than_the_2010_algorithm() {
    let raw = format!("{FIXTURE}.raw.csv");
    let truth = format!("{FIXTURE}.truth.csv");
    let seed = glovetwin(&[
        "glove",
        "estimate",
        &raw,
        "--estimator",
        "seed",
        "--truth",
        &truth,
    ]);
    let live = glovetwin(&[
        "glove",
        "estimate",
        &raw,
        "--estimator",
        "full",
        "--truth",
        &truth,
    ]);
    let offline = glovetwin(&[
        "glove",
        "estimate",
        &raw,
        "--estimator",
        "full",
        "--mode",
        "offline",
        "--truth",
        &truth,
    ]);
    for o in [&seed, &live, &offline] {
        assert!(o.status.success(), "{:?}", text(o));
    }
    let (s, l, f) = (
        rms_from(&text(&seed).1),
        rms_from(&text(&live).1),
        rms_from(&text(&offline).1),
    );
    assert!(l < s / 2.0, "full live {l} cm vs seed {s} cm");
    assert!(f < s / 4.0, "full offline {f} cm vs seed {s} cm");
    // Issue 12's 2010 target, live and offline: the end within 10 cm, 5× better than the
    // firmware, no step over 2 cm beyond the hand's between two samples.
    let seed_end = number_after(&text(&seed).1, "final ");
    for (mode, o) in [("live", &live), ("offline", &offline)] {
        let err = text(o).1;
        let (end, step) = (
            number_after(&err, "final "),
            number_after(&err, "beyond the truth's "),
        );
        assert!(end <= 10.0, "full {mode} ends {end} cm off");
        assert!(
            end * 5.0 <= seed_end,
            "full {mode} ends {end} cm off, the firmware {seed_end} cm"
        );
        assert!(step <= 2.0, "full {mode} steps {step} cm in one sample");
    }
}

#[test]
fn glove_accuracy_prints_the_side_by_side_table() {
    let o = glovetwin(&["glove", "accuracy"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    for needle in [
        "| seed2010 | seed | Live",
        "| imu6 | full | Live",
        "| imu6 | full | Offline",
        "orientation RMS",
    ] {
        assert!(out.contains(needle), "'{needle}' missing from:\n{out}");
    }
}

#[test]
fn glove_estimate_rejects_malformed_streams_with_the_line() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "phase,t_us,millis,gyro_z,ax,ay,az,flex_index,flex_thumb\ncal,0,0,337,337,337,405,330,279\nloop,1,1,337,abc,337,405,330,279\n")
        .unwrap_or_else(|e| panic!("{e}"));
    let o = glovetwin(&["glove", "estimate", &bad.to_string_lossy()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("bad.csv:3") && err.contains("ax 'abc'"),
        "{err}"
    );
    let o = glovetwin(&[
        "glove",
        "estimate",
        &format!("{FIXTURE}.raw.csv"),
        "--estimator",
        "seed",
        "--mode",
        "offline",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn demo_reports_the_glove_tracking() {
    let o = glovetwin(&["demo", "--seed", "2"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(
        out.contains("glove          imu6-datasheet profile (calibrated), full estimator"),
        "{out}"
    );
    assert!(out.contains("hand tracking  position RMS"), "{out}");
    let o = glovetwin(&["demo", "--estimator", "seed"]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the 2010 estimator cannot follow the reach"
    );
    let o = glovetwin(&["demo", "--profile", "nope"]);
    assert_eq!(o.status.code(), Some(2));
}

/// assist6 with two visual meshes on its base, one `package://` (the package beside the
/// robot's folder), one relative, written under `dir`; returns the URDF and config paths.
fn mesh_robot(dir: &Path) -> (PathBuf, PathBuf) {
    let robot_dir = dir.join("assist6_meshes");
    let package = dir.join("meshkit/meshes");
    for d in [robot_dir.join("parts"), package.clone()] {
        std::fs::create_dir_all(d).unwrap_or_else(|e| panic!("{e}"));
    }
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let copy = |from: &str, to: PathBuf| {
        std::fs::copy(fixtures.join(from), to).unwrap_or_else(|e| panic!("{from}: {e}"));
    };
    copy("pkg/meshkit/meshes/cube.stl", package.join("cube.stl"));
    copy("urdf/tetra.obj", robot_dir.join("parts/tetra.obj"));
    let base_visual = r#"      <material name="carbon"/>
    </visual>"#;
    let meshes = r#"
    <visual><geometry><mesh filename="package://meshkit/meshes/cube.stl" scale="0.1 0.1 0.1"/></geometry></visual>
    <visual><origin xyz="0 0 0.1"/><geometry><mesh filename="parts/tetra.obj" scale="0.05 0.05 0.05"/></geometry></visual>"#;
    let urdf =
        glovetwin::robot::DEFAULT_URDF.replacen(base_visual, &format!("{base_visual}{meshes}"), 1);
    assert_ne!(urdf, glovetwin::robot::DEFAULT_URDF);
    let urdf_path = robot_dir.join("assist6_meshes.urdf");
    std::fs::write(&urdf_path, urdf).unwrap_or_else(|e| panic!("{e}"));
    let config = glovetwin::robot::DEFAULT_CONFIG.replace("assist6.urdf", "assist6_meshes.urdf");
    let config_path = robot_dir.join("assist6_meshes.toml");
    std::fs::write(&config_path, config).unwrap_or_else(|e| panic!("{e}"));
    (urdf_path, config_path)
}

#[test]
fn a_mesh_robots_recording_replays_from_its_own_copies_once_the_meshes_are_gone() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let (urdf, config) = mesh_robot(dir.path());
    let rec = dir.path().join("mesh.mcap").to_string_lossy().into_owned();
    let (u, c) = (urdf.to_string_lossy(), config.to_string_lossy());
    let o = glovetwin(&[
        "demo", "--direct", "--robot", &u, "--config", &c, "--record", &rec,
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let (out, _) = text(&glovetwin(&["info", &rec]));
    assert!(out.contains("meshes     original files"), "{out}");
    // The meshes travel under names relative to the robot: nothing of this machine's paths.
    {
        let r = glovetwin::record::read(Path::new(&rec)).unwrap_or_else(|e| panic!("{e}"));
        let mut names: Vec<&str> = r.attachments.iter().map(|a| a.0.as_str()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "meshes/meshkit/meshes/cube.stl",
                "meshes/parts/tetra.obj",
                "robot.urdf"
            ]
        );
    }
    // Foxglove draws the meshes from /scene itself: embedded as indexed triangle lists, the
    // cube's 12 triangles (1 cm, scaled by 0.1) and the tetrahedron's 4, in the base link's frame.
    {
        use prost::Message;
        let r = glovetwin::record::read(Path::new(&rec)).unwrap_or_else(|e| panic!("{e}"));
        let data = r
            .messages
            .iter()
            .find(|m| m.0 == glovetwin::record::topics_names::SCENE)
            .map(|m| m.2.clone())
            .unwrap_or_else(|| panic!("no /scene"));
        let scene = foxglove::messages::SceneUpdate::decode(data.as_slice())
            .unwrap_or_else(|e| panic!("{e}"));
        let base = scene
            .entities
            .iter()
            .find(|e| e.id == "link/base_link")
            .unwrap_or_else(|| panic!("no base link in /scene"));
        let sizes: Vec<usize> = base.triangles.iter().map(|t| t.indices.len() / 3).collect();
        assert_eq!(sizes, vec![12, 4], "triangles per mesh");
        let cube = &base.triangles[0];
        let extent = cube
            .points
            .iter()
            .map(|p| p.x.abs().max(p.y.abs()).max(p.z.abs()));
        assert!(
            (extent.fold(0.0, f64::max) - 0.0005).abs() < 1e-9,
            "the cube is scaled"
        );
        assert!(
            cube.indices
                .iter()
                .all(|&i| (i as usize) < cube.points.len())
        );
    }
    // The robot's folder and its package are gone, as on another machine.
    std::fs::remove_dir_all(dir.path().join("assist6_meshes")).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(dir.path().join("meshkit")).unwrap_or_else(|e| panic!("{e}"));
    let (out, _) = text(&glovetwin(&["info", &rec]));
    assert!(out.contains("meshes     attachments"), "{out}");
    let o = glovetwin(&["replay", &rec, "--resim"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("identical"), "{out}");
    let o = glovetwin(&["eval", &rec]);
    assert!(o.status.success(), "{:?}", text(&o));
}

#[test]
fn info_recover_replay_and_eval_work_on_a_recorded_demo() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("s.mcap");
    let r = rec.to_string_lossy().into_owned();
    let o = glovetwin(&["demo", "--seed", "4", "--record", &r]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = glovetwin(&["info", &r]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    for needle in [
        "duration",
        "robot      assist6",
        "grasp success",
        "/glove/raw",
        "foxglove.FrameTransforms",
        "robot.urdf",
    ] {
        assert!(out.contains(needle), "'{needle}' missing from:\n{out}");
    }
    let o = glovetwin(&["replay", &r, "--resim"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(
        out.contains("0 differ") && out.contains("identical"),
        "{out}"
    );
    let o = glovetwin(&["replay", &r]);
    assert!(text(&o).0.contains("event held"));
    // A cut copy: info says so, recover mends it.
    let bytes = std::fs::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap_or_else(|e| panic!("{e}"));
    let c = cut.to_string_lossy().into_owned();
    assert!(text(&glovetwin(&["info", &c])).0.contains("truncated  yes"));
    let fixed = dir.path().join("fixed.mcap").to_string_lossy().into_owned();
    let o = glovetwin(&["recover", &c, &fixed]);
    assert!(
        o.status.success() && text(&o).0.contains("recovered"),
        "{:?}",
        text(&o)
    );
    assert!(!text(&glovetwin(&["info", &fixed])).0.contains("truncated"));
    let o = glovetwin(&["eval", &r, &fixed, "--json"]);
    let v = json_ok(&o);
    assert_eq!(v["aggregate"]["sessions"], 2);
    assert_eq!(v["sessions"][0]["grasp_success"], true);
    let o = glovetwin(&["info", "Cargo.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("not an MCAP file"));
}

#[test]
fn list_flags_take_negative_values() {
    // `--fk -0.5,...` once failed with "unexpected argument '-0' found".
    let o = glovetwin(&[
        "robot",
        "check",
        "robots/assist6/assist6.urdf",
        "--fk",
        "-0.5,0.3,1.9,0,0.94,0,0.05,0.05",
        "--json",
    ]);
    let v = json_ok(&o);
    // A shoulder pan of -0.5 rad swings the tool to negative y.
    assert!(
        v["fk"]["position"][1].as_f64().unwrap_or(0.0) < -0.05,
        "{v}"
    );
    let o = glovetwin(&[
        "demo",
        "--direct",
        "--no-record",
        "--ball",
        "0.45,-0.1",
        "--json",
    ]);
    let v = json_ok(&o);
    assert!(
        (v["ball_start"][1].as_f64().unwrap_or(0.0) + 0.1).abs() < 1e-6,
        "{v}"
    );
    let o = glovetwin(&[
        "robot",
        "check",
        "robots/assist6/assist6.urdf",
        "--fk",
        "1,nan",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("finite"), "{:?}", text(&o));
}

#[test]
fn a_urdf_without_its_config_says_what_was_looked_for() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let urdf = dir.path().join("panda.urdf");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/assist6/assist6.urdf"),
        &urdf,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let o = glovetwin(&["demo", "--robot", &urdf.to_string_lossy(), "--no-record"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let wanted = dir.path().join("panda.toml");
    assert!(err.contains(&*wanted.to_string_lossy()), "{err}");
    assert!(err.contains("--config"), "{err}");
    assert!(!err.contains("os error"), "{err}");
    // A config that is named but missing: its path, and the cause said once.
    let o = glovetwin(&["demo", "--config", "/nonexistent/arm.toml", "--no-record"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/nonexistent/arm.toml"), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn info_json_lists_every_topic_with_its_count_schema_and_encoding() {
    let fixture = "tests/fixtures/recordings/quick-grasp.mcap";
    let o = glovetwin(&["info", fixture, "--json"]);
    let v = json_ok(&o);
    let rec = glovetwin::record::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join(fixture))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v["topics"], rec.topics.len());
    for (name, t) in &rec.topics {
        let got = &v["topic_list"][name];
        assert_eq!(got["count"], t.count, "{name}");
        assert_eq!(got["schema"], t.schema.as_str(), "{name}");
        assert_eq!(
            got["message_encoding"],
            t.message_encoding.as_str(),
            "{name}"
        );
    }
    assert!(v["topic_list"]["/joints"]["count"].as_u64().unwrap_or(0) > 100);
    assert!(
        v["attachments"]
            .as_array()
            .is_some_and(|a| a.iter().any(|n| n == "robot.urdf"))
    );
}

#[test]
fn eval_says_when_tracking_was_not_measured_instead_of_printing_zero() {
    use glovetwin::record::{JointStateMsg, Recorder, SessionMetadata};
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("norobot.mcap");
    // A recording with joint states but no robot to rebuild (no metadata, no URDF).
    let mut r =
        Recorder::create(&path, &SessionMetadata::new(), &[]).unwrap_or_else(|e| panic!("{e}"));
    for k in 0..10 {
        r.joints(&JointStateMsg {
            t: k as f64 * 0.01,
            names: vec!["a".into()],
            position: vec![0.1],
            velocity: vec![0.0],
            effort: vec![0.0],
            target: vec![0.1],
        })
        .unwrap_or_else(|e| panic!("{e}"));
    }
    r.finish().unwrap_or_else(|e| panic!("{e}"));
    let o = glovetwin(&["eval", &path.to_string_lossy()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("not scored"), "{out}");
    assert!(!out.contains("0.0 / 0.0 mm"), "{out}");
    assert!(
        out.contains("warning: ") && out.contains("tool tracking not scored"),
        "{out}"
    );
    let o = glovetwin(&["eval", &path.to_string_lossy(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap_or_else(|e| panic!("{e}"));
    assert!(v["sessions"][0]["tracking_rms"].is_null(), "{v}");
}

#[test]
fn no_command_writes_over_its_input() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/recordings/quick-grasp.mcap");
    let rec = dir.path().join("s.mcap");
    std::fs::copy(&fixture, &rec).unwrap_or_else(|e| panic!("{e}"));
    // Damaged in the middle: what recover cannot read must not be lost by writing over it.
    let mut bytes = std::fs::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let mid = bytes.len() / 2;
    bytes[mid..mid + 64].fill(0xAA);
    std::fs::write(&rec, &bytes).unwrap_or_else(|e| panic!("{e}"));
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink(&rec, &link).unwrap_or_else(|e| panic!("{e}"));
    let r = rec.to_string_lossy().into_owned();
    for out in [&rec, &link] {
        let o = glovetwin(&["recover", &r, &out.to_string_lossy()]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("refusing to write over it"), "{err}");
        assert_eq!(
            std::fs::read(&rec).unwrap_or_default(),
            bytes,
            "the input changed"
        );
    }
    let o = glovetwin(&[
        "replay",
        &fixture.to_string_lossy(),
        "--resim",
        "--out",
        &fixture.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    let o = glovetwin(&["replay", &r, "--images-into", &link.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert_eq!(
        std::fs::read(&rec).unwrap_or_default(),
        bytes,
        "the input changed"
    );
    // A raw glove log is not replaced by its poses.
    let raw = dir.path().join("raw.csv");
    let fixture_raw = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/seed2010/seed2010-reach-turn-grasp.raw.csv");
    std::fs::copy(&fixture_raw, &raw).unwrap_or_else(|e| panic!("{e}"));
    let before = std::fs::read(&raw).unwrap_or_default();
    let raw_s = raw.to_string_lossy().into_owned();
    for flags in [
        vec!["--out", raw_s.as_str()],
        vec!["--estimator", "seed", "--serial-out", raw_s.as_str()],
    ] {
        let mut args = vec!["glove", "estimate", raw_s.as_str()];
        args.extend(flags);
        let o = glovetwin(&args);
        assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
        assert_eq!(
            std::fs::read(&raw).unwrap_or_default(),
            before,
            "the raw log changed"
        );
    }
    // Outputs elsewhere still work, written whole with nothing left beside them.
    let poses = dir.path().join("poses.csv");
    let o = glovetwin(&[
        "glove",
        "estimate",
        &raw_s,
        "--out",
        &poses.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(
        std::fs::read_to_string(&poses)
            .unwrap_or_default()
            .lines()
            .count()
            > 100
    );
    let debris = std::fs::read_dir(dir.path())
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .count();
    assert_eq!(debris, 0);
}

#[test]
fn a_recording_that_was_asked_for_and_failed_is_an_error() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    // A directory where the file should go: it cannot be created.
    let target = dir.path().join("taken.mcap");
    std::fs::create_dir(&target).unwrap_or_else(|e| panic!("{e}"));
    let o = glovetwin(&[
        "demo",
        "--direct",
        "--force",
        "--record",
        &target.to_string_lossy(),
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}\n{err}");
    assert!(
        out.contains("grasp success"),
        "the outcome is still printed: {out}"
    );
    assert!(err.contains("recording failed"), "{err}");
}

#[test]
fn out_of_range_numbers_are_refused_with_their_name() {
    for (args, needle) in [
        (
            vec!["demo", "--direct", "--no-record", "--pace", "1e-300"],
            "pace",
        ),
        (vec!["demo", "--no-record", "--scale", "-1"], "--scale"),
        (
            vec!["demo", "--direct", "--no-record", "--control-hz", "-5"],
            "control rate",
        ),
        (
            vec!["glove", "emulate", "--pty", "--delay", "1e300"],
            "--delay",
        ),
        (vec!["glove", "emulate", "--pty", "--rest", "-1"], "--rest"),
        (
            vec![
                "replay",
                "tests/fixtures/recordings/quick-grasp.mcap",
                "--frames",
                "/tmp/x",
                "--fps",
                "-5",
            ],
            "fps",
        ),
        (
            vec!["teleop", "--port", "/dev/null", "--duration", "-1"],
            "--duration",
        ),
    ] {
        let o = glovetwin(&args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("unexpected argument"),
            "{args:?}: {err}"
        );
    }
    // A scene whose physics rate is zero says so, not that the control rate is wrong.
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, "physics_hz = 0.0\n").unwrap_or_else(|e| panic!("{e}"));
    let o = glovetwin(&[
        "demo",
        "--direct",
        "--no-record",
        "--scene",
        &scene.to_string_lossy(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("physics_hz") && !err.contains("control rate"),
        "{err}"
    );
}

#[test]
fn a_closed_standard_output_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args([
            "info",
            "tests/fixtures/recordings/quick-grasp.mcap",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    // The reader goes away before glovetwin writes a byte.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    use std::os::unix::process::ExitStatusExt;
    assert!(
        o.status.success() || o.status.signal() == Some(libc::SIGPIPE),
        "{:?} {err}",
        o.status
    );
}

#[test]
fn a_file_of_only_the_mcap_magic_is_not_a_session() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let magic = dir.path().join("magic.mcap");
    std::fs::write(&magic, b"\x89MCAP0\r\n").unwrap_or_else(|e| panic!("{e}"));
    let m = magic.to_string_lossy().into_owned();
    let o = glovetwin(&["info", &m]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("no header record"), "{:?}", text(&o));
    let o = glovetwin(&[
        "eval",
        &m,
        "tests/fixtures/recordings/quick-grasp.mcap",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v["aggregate"]["sessions"], 1);
    assert_eq!(v["aggregate"]["failed_to_read"], 1);
}
