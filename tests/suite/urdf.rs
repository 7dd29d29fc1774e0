//! Loading URDFs: forward kinematics against hand-computed poses, mesh and `package://`
//! resolution, and one clear error (never a panic) for each kind of broken file.

use std::path::{Path, PathBuf};

use glovetwin::robot::{
    DEFAULT_CONFIG, DEFAULT_URDF, PackagePaths, Robot, RobotConfig, RobotError, Urdf, ValueProblem,
    Visuals,
};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn load(xml: &str) -> Result<Urdf, RobotError> {
    Urdf::from_str(
        xml,
        "test.urdf",
        &fixtures().join("urdf"),
        &PackagePaths::default(),
    )
}

#[test]
fn fk_matches_hand_computed_poses_including_mimic_joints() {
    let urdf = Urdf::from_file(
        &fixtures().join("urdf/two_link.urdf"),
        &PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let model = &urdf.model;
    assert_eq!(
        model.dof_names(),
        vec!["j1", "j2", "slide"],
        "mimic joints are not independent"
    );
    assert_eq!(model.links[model.deepest_leaf()].name, "tip");
    for q in [
        [0.0, 0.0, 0.0],
        [0.3, -0.7, 0.05],
        [-1.2, 2.0, 0.2],
        [3.0, -3.0, 0.1],
    ] {
        let [j1, j2, s] = q;
        let theta = j1 + j2;
        let follower = -2.0 * j1 + 0.5;
        let phi = theta + std::f64::consts::FRAC_PI_2 + follower;
        let x = 0.5 * j1.cos() + 0.3 * theta.cos() - s * theta.sin() + 0.1 * phi.cos();
        let y = 0.5 * j1.sin() + 0.3 * theta.sin() + s * theta.cos() + 0.1 * phi.sin();
        let pose = model.link_pose("tip", &q).unwrap_or_else(|e| panic!("{e}"));
        let p = pose.translation.vector;
        assert!(
            (p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12 && (p.z - 0.1).abs() < 1e-12,
            "q {q:?}: {p:?} vs ({x}, {y}, 0.1)"
        );
        let (roll, pitch, yaw) = pose.rotation.euler_angles();
        let wrapped = (yaw - phi).rem_euclid(std::f64::consts::TAU);
        assert!(
            roll.abs() < 1e-12
                && pitch.abs() < 1e-12
                && !(1e-9..=std::f64::consts::TAU - 1e-9).contains(&wrapped),
            "q {q:?}: yaw {yaw} vs {phi}"
        );
    }
    assert!(matches!(
        model.link_pose("tip", &[0.0, 0.0]),
        Err(RobotError::JointCount {
            expected: 3,
            got: 2
        })
    ));
}

#[test]
fn default_robot_fk_matches_a_hand_computed_pose() {
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    // Planar case (pan 0): shoulder at z 0.22, upper arm 0.43, forearm to wrist pitch 0.30,
    // wrist pitch to TCP 0.165.
    let (a, b, c): (f64, f64, f64) = (0.4, 1.1, -0.6);
    let z = 0.22 + 0.43 * a.cos() + 0.30 * (a + b).cos() + 0.165 * (a + b + c).cos();
    let x = 0.43 * a.sin() + 0.30 * (a + b).sin() + 0.165 * (a + b + c).sin();
    let tool = robot.chain.forward(&[0.0, a, b, 0.0, c, 0.0]);
    let p = tool.translation.vector;
    assert!(
        (p.x - x).abs() < 1e-12 && p.y.abs() < 1e-12 && (p.z - z).abs() < 1e-12,
        "{p:?} vs ({x}, 0, {z})"
    );
    // The chain and the full tree agree.
    let tree = robot
        .model()
        .link_pose("tcp", &[0.0, a, b, 0.0, c, 0.0, 0.01, 0.02])
        .unwrap_or_else(|e| panic!("{e}"));
    assert!((tree.translation.vector - p).norm() < 1e-12);
}

#[test]
fn meshes_resolve_relative_and_through_package_paths() {
    let path = fixtures().join("urdf/meshes.urdf");
    let missing = Urdf::from_file(&path, &PackagePaths::default());
    match missing {
        Err(RobotError::MissingMesh { link, filename, .. }) => {
            assert_eq!(link, "base");
            assert_eq!(filename, "package://meshkit/meshes/cube.stl");
        }
        other => panic!("expected a missing-mesh error, got {other:?}"),
    }
    let packages = PackagePaths {
        roots: vec![fixtures().join("pkg")],
        ..PackagePaths::default()
    };
    let urdf = Urdf::from_file(&path, &packages).unwrap_or_else(|e| panic!("{e}"));
    let mut files = Vec::new();
    for link in &urdf.description.links {
        for c in &link.collision {
            if let rapier3d_urdf::urdf_rs::Geometry::Mesh { filename, .. } = &c.geometry {
                files.push(filename.clone());
            }
        }
    }
    assert_eq!(files.len(), 2);
    assert!(
        files
            .iter()
            .all(|f| Path::new(f).is_absolute() && Path::new(f).is_file()),
        "{files:?}"
    );
    // The explicit map works too.
    let mut named = PackagePaths::default();
    named
        .packages
        .insert("meshkit".into(), fixtures().join("pkg/meshkit"));
    assert!(Urdf::from_file(&path, &named).is_ok());
}

/// `meshes.urdf` copied to `dir/urdf/` (with the `tetra.obj` it names relatively), and the
/// `meshkit` package's cube copied to `package_dir/meshkit/meshes/`.
fn layout(dir: &Path, package_dir: &Path) -> PathBuf {
    let urdf_dir = dir.join("urdf");
    let meshes = package_dir.join("meshkit/meshes");
    for d in [&urdf_dir, &meshes] {
        std::fs::create_dir_all(d).unwrap();
    }
    let copy = |from: &str, to: PathBuf| {
        std::fs::copy(fixtures().join(from), to).unwrap_or_else(|e| panic!("{from}: {e}"));
    };
    copy("urdf/meshes.urdf", urdf_dir.join("robot.urdf"));
    copy("urdf/tetra.obj", urdf_dir.join("tetra.obj"));
    copy("pkg/meshkit/meshes/cube.stl", meshes.join("cube.stl"));
    urdf_dir.join("robot.urdf")
}

fn cube_resolved_under(urdf: &Urdf, dir: &Path) -> bool {
    let dir = std::path::absolute(dir).unwrap();
    urdf.description.links.iter().any(|l| {
        l.collision.iter().any(|c| {
            matches!(&c.geometry, rapier3d_urdf::urdf_rs::Geometry::Mesh { filename, .. }
                if filename.ends_with("cube.stl") && Path::new(filename).starts_with(&dir))
        })
    })
}

#[test]
fn package_uris_resolve_like_the_ros_tools_do() {
    let tmp = tempfile::tempdir().unwrap();
    // A folder named like the package beside the URDF's folder (or anywhere above it).
    let beside = tmp.path().join("beside");
    let urdf = layout(&beside, &beside);
    let found = Urdf::from_file(&urdf, &PackagePaths::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(cube_resolved_under(&found, &beside.join("meshkit")));
    // A ROS_PACKAGE_PATH-style root holding a workspace: src/REPO/PACKAGE, one folder down.
    let ws = tmp.path().join("ws/src");
    let urdf = layout(&tmp.path().join("elsewhere"), &ws.join("meshkit_ros"));
    assert!(Urdf::from_file(&urdf, &PackagePaths::default()).is_err());
    let roots = |r: PathBuf| PackagePaths {
        roots: vec![r],
        ..PackagePaths::default()
    };
    let found = Urdf::from_file(&urdf, &roots(ws.clone())).unwrap_or_else(|e| panic!("{e}"));
    assert!(cube_resolved_under(&found, &ws.join("meshkit_ros/meshkit")));
    // A root that is the package itself.
    let found = Urdf::from_file(&urdf, &roots(ws.join("meshkit_ros/meshkit")))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(cube_resolved_under(&found, &ws.join("meshkit_ros/meshkit")));
    // The explicit entry wins over a root that also has the package.
    let mut both = roots(beside.clone());
    both.packages
        .insert("meshkit".into(), ws.join("meshkit_ros/meshkit"));
    let found = Urdf::from_file(&urdf, &both).unwrap_or_else(|e| panic!("{e}"));
    assert!(cube_resolved_under(&found, &ws.join("meshkit_ros/meshkit")));
}

#[test]
fn a_missing_visual_mesh_is_left_out_only_where_visuals_are_optional() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = layout(tmp.path(), tmp.path());
    let text = std::fs::read_to_string(&urdf).unwrap().replacen(
        r#"<visual><geometry><mesh filename="package://meshkit/meshes/cube.stl"/>"#,
        r#"<visual><geometry><mesh filename="package://gone/meshes/cube.stl"/>"#,
        1,
    );
    std::fs::write(&urdf, text).unwrap();
    let strict = Urdf::from_file(&urdf, &PackagePaths::default());
    assert!(
        matches!(&strict, Err(RobotError::MissingMesh { filename, .. }) if filename.contains("gone")),
        "{strict:?}"
    );
    let lenient = Urdf::from_file_with(&urdf, &PackagePaths::default(), Visuals::Optional)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(lenient.warnings.len(), 1, "{:?}", lenient.warnings);
    assert!(lenient.warnings[0].contains("package://gone/meshes/cube.stl"));
    assert!(lenient.description.links[0].visual.is_empty());
    // A missing collision mesh is still an error: the physics needs it.
    let text = std::fs::read_to_string(&urdf)
        .unwrap()
        .replace("tetra.obj", "nothing.obj");
    std::fs::write(&urdf, text).unwrap();
    assert!(Urdf::from_file_with(&urdf, &PackagePaths::default(), Visuals::Optional).is_err());
}

#[test]
fn without_a_tool_link_the_tool_point_is_the_pads_mid_point() {
    // assist6's pads: 12 mm boxes centred 35 mm above their fingers' joints, which sit 40 mm
    // above gripper_link: closed, the mid-point is 75 mm out of the palm.
    let config = DEFAULT_CONFIG.replace("tool_link = \"tcp\"\n", "");
    assert_ne!(config, DEFAULT_CONFIG);
    let config = RobotConfig::from_toml(&config, "no-tool.toml").unwrap();
    let urdf = Urdf::from_str(
        DEFAULT_URDF,
        "assist6.urdf",
        Path::new("."),
        &PackagePaths::default(),
    )
    .unwrap();
    let robot = Robot::new(urdf, config, "no-tool.toml").unwrap_or_else(|e| panic!("{e}"));
    let derived = robot
        .derived_tool
        .as_ref()
        .expect("derived from the fingers");
    assert_eq!(derived.link, "gripper_link");
    let [x, y, z] = derived.offset;
    assert!(
        x.abs() < 1e-12 && y.abs() < 1e-12 && (z - 0.075).abs() < 1e-12,
        "{:?}",
        derived.offset
    );
    assert_eq!(robot.config.tool_link, "gripper_link");
    // A mesh pad counts by its bounding box's centre, not its file's origin.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("pad.stl"),
        "solid pad\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0.05\n   vertex 0.01 0 0.07\n   vertex 0 0.01 0.06\n  endloop\n endfacet\nendsolid pad\n",
    )
    .unwrap();
    // The right pad is the left turned half a turn about z: its box centre mirrors.
    let finger = |name: &str, side: &str, yaw: f64| {
        format!(
            r#"<joint name="{name}" type="prismatic"><parent link="palm"/><child link="{name}_link"/>
  <origin xyz="0 0 0.1"/><axis xyz="0 {side}1 0"/><limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
<link name="{name}_link"><collision><origin rpy="0 0 {yaw}"/><geometry><mesh filename="pad.stl"/></geometry></collision></link>"#
        )
    };
    let xml = format!(
        r#"<robot name="pads"><link name="palm"/>{}{}</robot>"#,
        finger("left", "", 0.0),
        finger("right", "-", std::f64::consts::PI)
    );
    let urdf = Urdf::from_str(&xml, "pads.urdf", tmp.path(), &PackagePaths::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let config = RobotConfig::from_toml(
        "base_link = \"palm\"\narm_joints = []\nfinger_joints = [\"left\", \"right\"]\nhome = []\n[gripper]\nopen = [0.04, 0.04]\nclosed = [0.0, 0.0]\n",
        "pads.toml",
    )
    .unwrap();
    let d = glovetwin::robot::tool_point_from_fingers(&urdf, &config, "pads.toml")
        .unwrap_or_else(|e| panic!("{e}"));
    let expected = [0.0, 0.0, 0.16];
    assert!(
        d.offset
            .iter()
            .zip(expected)
            .all(|(a, b)| (a - b).abs() < 1e-6),
        "{:?}",
        d.offset
    );
}

fn expect_err(xml: &str, check: impl Fn(&RobotError) -> bool, what: &str) {
    match load(xml) {
        Ok(_) => panic!("{what}: loaded a broken URDF"),
        Err(e) => {
            assert!(check(&e), "{what}: wrong error: {e:?}");
            assert!(
                e.to_string().contains("test.urdf"),
                "{what}: message should name the file: {e}"
            );
        }
    }
}

const LINKS: &str = r#"<link name="a"/><link name="b"/>"#;

fn joint(kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="j" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint>"#
    )
}

#[test]
fn broken_urdfs_get_errors_that_name_the_element() {
    let robot = |body: String| format!(r#"<robot name="r">{body}</robot>"#);
    expect_err(
        "<robot name='r'><link name='a'>",
        |e| matches!(e, RobotError::Xml { .. }),
        "unclosed XML",
    );
    expect_err(
        "<notarobot/>",
        |e| matches!(e, RobotError::Urdf { .. }),
        "wrong root element",
    );
    expect_err(
        &robot(format!("{LINKS}{}", joint("revolute", "nope", "b", ""))),
        |e| matches!(e, RobotError::MissingLink { role: "parent", link, .. } if link == "nope"),
        "missing parent",
    );
    expect_err(
        &robot(format!("{LINKS}{}", joint("revolute", "a", "ghost", ""))),
        |e| matches!(e, RobotError::MissingLink { role: "child", link, .. } if link == "ghost"),
        "missing child",
    );
    expect_err(
        &robot(format!("{LINKS}{}", joint("hinge", "a", "b", ""))),
        |e| matches!(e, RobotError::UnknownJointType { joint, kind, .. } if joint == "j" && kind == "hinge"),
        "unknown joint type",
    );
    expect_err(
        &robot(format!("{LINKS}{}", joint("floating", "a", "b", ""))),
        |e| matches!(e, RobotError::UnsupportedJointType { kind, .. } if kind == "floating"),
        "floating joint",
    );
    let cycle = r#"<link name="a"/><link name="b"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#;
    expect_err(
        &robot(cycle.into()),
        |e| matches!(e, RobotError::Cycle { .. }),
        "cycle",
    );
    let cycle_below_root = r#"<link name="r0"/><link name="a"/><link name="b"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#;
    expect_err(
        &robot(cycle_below_root.into()),
        |e| matches!(e, RobotError::Cycle { .. }),
        "cycle beside a root",
    );
    expect_err(
        &robot(r#"<link name="a"/><link name="b"/>"#.into()),
        |e| matches!(e, RobotError::Roots { count: 2, .. }),
        "two roots",
    );
    expect_err(
        &robot(r#"<link name="a"/><link name="a"/>"#.into()),
        |e| matches!(e, RobotError::Duplicate { what: "link", .. }),
        "duplicate link",
    );
    let nan_origin = joint(
        "revolute",
        "a",
        "b",
        r#"<origin xyz="0 nan 0" rpy="0 0 0"/>"#,
    );
    expect_err(
        &robot(format!("{LINKS}{nan_origin}")),
        |e| matches!(e, RobotError::NonFinite { element, field: "origin xyz", .. } if element == "joint 'j'"),
        "NaN origin",
    );
    let inf_mass = r#"<link name="a"><inertial><mass value="inf"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#;
    expect_err(
        &robot(inf_mass.into()),
        |e| matches!(e, RobotError::NonFinite { field: "mass", .. }),
        "infinite mass",
    );
    let bad_limits = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#;
    expect_err(
        &robot(format!("{LINKS}{bad_limits}")),
        |e| matches!(e, RobotError::BadValue { .. }),
        "inverted limits",
    );
    let zero_axis = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;
    expect_err(
        &robot(format!("{LINKS}{zero_axis}")),
        |e| {
            matches!(
                e,
                RobotError::BadValue {
                    problem: ValueProblem::ZeroAxis,
                    ..
                }
            )
        },
        "zero axis",
    );
    let bad_mimic = joint("revolute", "a", "b", r#"<mimic joint="nobody"/>"#);
    expect_err(
        &robot(format!("{LINKS}{bad_mimic}")),
        |e| matches!(e, RobotError::BadMimic { .. }),
        "mimic of a missing joint",
    );
    let no_mesh = r#"<link name="a"><visual><geometry><mesh filename="missing.stl"/></geometry></visual></link>"#;
    expect_err(
        &robot(no_mesh.into()),
        |e| matches!(e, RobotError::MissingMesh { link, .. } if link == "a"),
        "missing mesh",
    );
    let garbage_mesh = r#"<link name="a"><collision><geometry><mesh filename="garbage.stl"/></geometry></collision></link>"#;
    expect_err(
        &robot(garbage_mesh.into()),
        |e| matches!(e, RobotError::MeshLoad { link, .. } if link == "a"),
        "unloadable mesh",
    );
    expect_err(
        &robot(
            r#"<link name="a"><visual><geometry><sphere radius="-1"/></geometry></visual></link>"#
                .into(),
        ),
        |e| matches!(e, RobotError::BadValue { .. }),
        "negative radius",
    );
}

#[test]
fn truncated_and_binary_urdfs_fail_cleanly() {
    for cut in [10, 100, 1000, 5000, DEFAULT_URDF.len() - 10] {
        assert!(load(&DEFAULT_URDF[..cut]).is_err(), "truncated at {cut}");
    }
    let junk: String = (0..2000u32)
        .map(|i| char::from_u32((i * 7919) % 0x2FF + 1).unwrap_or('?'))
        .collect();
    assert!(load(&junk).is_err());
    assert!(load("").is_err());
}

#[test]
fn configs_that_do_not_fit_the_urdf_are_rejected_with_the_field_named() {
    let urdf = load(DEFAULT_URDF).unwrap_or_else(|e| panic!("{e}"));
    let check = |edit: &dyn Fn(&str) -> String, needle: &str| {
        let text = edit(DEFAULT_CONFIG);
        let result = RobotConfig::from_toml(&text, "c.toml")
            .and_then(|c| Robot::new(urdf.clone(), c, "c.toml"));
        match result {
            Ok(_) => panic!("accepted a config that should fail on '{needle}'"),
            Err(e) => assert!(e.to_string().contains(needle), "'{needle}' not in: {e}"),
        }
    };
    check(
        &|t| t.replace("tool_link = \"tcp\"", "tool_link = \"nose\""),
        "nose",
    );
    check(&|t| t.replace("\"elbow\", ", ""), "arm_joints");
    check(
        &|t| {
            t.replace(
                "home = [0.0, 0.3, 1.9, 0.0, 0.94, 0.0]",
                "home = [0.0, 0.3, 9.0, 0.0, 0.94, 0.0]",
            )
        },
        "outside its limits",
    );
    check(
        &|t| t.replace("home = [0.0, 0.3, 1.9, 0.0, 0.94, 0.0]", "home = [0.0]"),
        "home has 1 values",
    );
    check(
        &|t| t.replace("open = [0.05, 0.05]", "open = [0.05]"),
        "gripper.open",
    );
    check(
        &|t| t.replace("open = [0.05, 0.05]", "open = [0.5, 0.05]"),
        "outside its limits",
    );
    check(
        &|t| t.replace("\"finger_left\", ", "\"tcp_joint\", "),
        "fixed",
    );
    check(&|t| format!("{t}\nbogus = 1\n"), "bogus");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

        /// Cutting a chunk out of a valid URDF, or pasting junk into it, gives `Ok` or an error,
        /// never a panic, and whatever loads is a valid tree.
        #[test]
        fn mangled_urdfs_never_panic(start in 0usize..DEFAULT_URDF.len(), len in 0usize..200, junk in "[ -~]{0,12}") {
            let start = (0..=start).rev().find(|&i| DEFAULT_URDF.is_char_boundary(i)).unwrap_or(0);
            let end = (start + len).min(DEFAULT_URDF.len());
            let end = (end..=DEFAULT_URDF.len()).find(|&i| DEFAULT_URDF.is_char_boundary(i)).unwrap_or(DEFAULT_URDF.len());
            let mangled = format!("{}{}{}", &DEFAULT_URDF[..start], junk, &DEFAULT_URDF[end..]);
            if let Ok(urdf) = load(&mangled) {
                let q = vec![0.0; urdf.model.dofs.len()];
                let poses = urdf.model.link_poses(&q).unwrap_or_else(|e| panic!("{e}"));
                prop_assert!(poses.iter().all(|p| p.translation.vector.iter().all(|v| v.is_finite())));
            }
        }
    }
}
