//! Crafted hostile inputs, one small file each, generated here: every one once crashed, hung,
//! ran away with memory or was silently accepted. Each must now be a clear error that names
//! what is wrong (exit 2), with nothing written over a user's file.

use std::path::{Path, PathBuf};
use std::process::Output;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn glovetwin(args: &[&str], recordings: &Path) -> Output {
    crate::common::glovetwin_with(args, &[("GLOVETWIN_RECORDINGS", recordings.as_os_str())])
}

/// Runs the command and checks it fails cleanly (exit 2, no panic) with `needle` in stderr.
fn refused(args: &[&str], needle: &str, dir: &Path) {
    let o = glovetwin(args, dir);
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {out}{err}");
    assert!(err.contains(needle), "{args:?}: '{needle}' not in: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
}

fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

/// A one-link URDF whose visual is `mesh`.
fn urdf_with_mesh(dir: &Path, mesh: &str) -> String {
    write(
        dir,
        "robot.urdf",
        format!(
            r#"<robot name="m"><link name="base"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link></robot>"#
        ),
    )
}

#[test]
fn deep_or_huge_urdfs_are_refused_before_a_parser_recurses() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 20,000 levels once overflowed the stack of urdf-rs's recursive parser.
    let deep = format!(
        "<robot name='deep'><link name='a'>{}{}</link></robot>",
        "<x>".repeat(20_000),
        "</x>".repeat(20_000)
    );
    let path = write(d, "deep.urdf", deep);
    refused(
        &["robot", "check", &path],
        "nests more than 256 levels deep",
        d,
    );
    // 60,000 links once overflowed the tree printer; past the link limit it is an error.
    let mut chain = String::from("<robot name='chain'>");
    for i in 0..12_000 {
        chain += &format!("<link name='l{i}'/>");
    }
    chain += "</robot>";
    let path = write(d, "chain.urdf", chain);
    refused(&["robot", "check", &path], "12000 <link> elements", d);
}

#[test]
fn a_long_chain_prints_in_linear_space() {
    let dir = tempfile::tempdir().unwrap();
    let n = 2_000;
    let mut urdf = String::from("<robot name='chain'><link name='l0'/>");
    for i in 1..n {
        urdf += &format!(
            "<link name='l{i}'/><joint name='j{i}' type='continuous'><parent link='l{}'/><child link='l{i}'/><axis xyz='0 0 1'/></joint>",
            i - 1
        );
    }
    urdf += "</robot>";
    let path = write(dir.path(), "chain.urdf", urdf);
    let o = glovetwin(&["robot", "check", &path], dir.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("[depth 3999] l1999"),
        "{}",
        &out[out.len().saturating_sub(300)..]
    );
    // Indentation capped at 32 levels: about 0.5 MB; uncapped, the indentation alone of
    // 4,000 lines 2 × depth deep is 16 MB.
    assert!(out.len() < 1_000_000, "{} bytes", out.len());
}

#[test]
fn hostile_meshes_are_errors_that_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let triangle = |count: &str, index: &str| {
        format!(
            r##"<COLLADA><library_geometries><geometry id="g"><mesh>
            <source id="pos"><float_array id="pa" count="{count}">0 0 0 1 0 0 0 1 0</float_array>
            <technique_common><accessor source="#pa" count="3" stride="3"/></technique_common></source>
            <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
            <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 {index}</p></triangles>
            </mesh></geometry></library_geometries></COLLADA>"##
        )
    };
    // An index past its source once panicked inside the loader; a count of 4e9 asked for
    // 16 GB; 20,000 levels of nesting overflowed its recursive walk.
    let cases = [
        (
            "index.dae",
            triangle("9", "99999"),
            "index 99999 is out of range",
        ),
        (
            "bomb.dae",
            triangle("4000000000", "2"),
            "count=\"4000000000\"",
        ),
        (
            "deep.dae",
            format!(
                "<COLLADA>{}{}</COLLADA>",
                "<node>".repeat(20_000),
                "</node>".repeat(20_000)
            ),
            "nests",
        ),
        ("nan.stl", String::new(), "not finite"),
        (
            "cube.ply",
            "ply\n".into(),
            "not a mesh format glovetwin reads",
        ),
    ];
    for (name, body, needle) in cases {
        if name == "nan.stl" {
            write(d, name, stl_with_a_nan_vertex());
        } else {
            write(d, name, body);
        }
        let urdf = urdf_with_mesh(d, name);
        refused(&["robot", "check", &urdf], needle, d);
        refused(&["robot", "check", &urdf], name, d);
    }
    // A mesh over the size limit is refused before it is read (a sparse file: no disk used).
    let big = d.join("big.stl");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(glovetwin::robot::MAX_MESH_BYTES + 1).unwrap();
    let urdf = urdf_with_mesh(d, "big.stl");
    refused(&["robot", "check", &urdf], "over the limit", d);
}

/// A binary STL of one triangle whose first vertex is NaN (once accepted by the physics).
fn stl_with_a_nan_vertex() -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend(1u32.to_le_bytes());
    let floats = [
        0.0,
        0.0,
        1.0,
        f32::NAN,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
    ];
    for f in floats {
        b.extend(f32::to_le_bytes(f));
    }
    b.extend([0, 0]);
    b
}

/// assist6's config with one line replaced, beside a copy of its URDF.
fn config_with(dir: &Path, from: &str, to: &str) -> String {
    let urdf = root().join("robots/assist6/assist6.urdf");
    let text = std::fs::read_to_string(root().join("robots/assist6/assist6.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    let text = text.replace(from, to).replace(
        "urdf = \"assist6.urdf\"",
        &format!("urdf = {:?}", urdf.to_string_lossy()),
    );
    write(dir, "arm.toml", text)
}

#[test]
fn silently_accepted_values_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let configs = [
        (
            "finger_joints = [\"finger_left\", \"finger_right\"]",
            "finger_joints = [\"finger_left\", \"finger_left\"]",
            "listed twice",
        ),
        (
            "open = [0.05, 0.05]",
            "open = [0.0, 0.0]",
            "would never move",
        ),
        (
            "tool_link = \"tcp\"",
            "tool_link = \"tcp\"\ntool_offset = { xyz = [0.0, 0.0, nan] }",
            "tool_offset holds NaN",
        ),
    ];
    for (from, to, needle) in configs {
        let config = config_with(d, from, to);
        refused(
            &["demo", "--direct", "--no-record", "--config", &config],
            needle,
            d,
        );
    }
    let scenes = [
        (
            "[ball]\nfriction = -0.5\n",
            "ball.friction -0.5 is negative",
        ),
        (
            "[table]\nrestitution = 3.0\n",
            "table.restitution 3 is over 1",
        ),
        (
            "solver_iterations = 1000000000\n",
            "solver_iterations 1000000000 is over the limit",
        ),
        ("physics_hz = 0.0\n", "physics_hz must be within"),
        (
            "gravity_compensation = 1.5\n",
            "gravity_compensation 1.5 must be within 0..=1",
        ),
    ];
    for (scene, needle) in scenes {
        let path = write(d, "scene.toml", scene);
        refused(
            &["demo", "--direct", "--no-record", "--scene", &path],
            needle,
            d,
        );
    }
    // A URDF with a negative principal inertia made the world blow up.
    let urdf = std::fs::read_to_string(root().join("robots/assist6/assist6.urdf")).unwrap();
    let at = urdf.find("ixx=\"").unwrap() + 5;
    let bad = format!("{}-{}", &urdf[..at], &urdf[at..]);
    let path = write(d, "neg.urdf", bad);
    refused(&["robot", "check", &path], "is negative", d);
}

#[test]
fn glove_logs_that_never_end_a_line_or_hold_nothing_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // /dev/zero has no line end: `lines()` once read it until memory ran out.
    refused(
        &["glove", "estimate", "/dev/zero", "--profile", "seed2010"],
        "longer than the limit of 4096 bytes",
        d,
    );
    let raw = root().join("tests/fixtures/seed2010/seed2010-reach-turn-grasp.raw.csv");
    let raw = raw.to_string_lossy();
    let empty = write(d, "empty.truth.csv", "t_s,segment,x_m,y_m,z_m,yaw_deg\n");
    refused(
        &["glove", "estimate", &raw, "--truth", &empty],
        "no truth rows",
        d,
    );
    // A byte-order mark before the header is read past, not "no header line".
    let mut bom = "\u{feff}".as_bytes().to_vec();
    bom.extend(std::fs::read(raw.as_ref()).unwrap());
    let path = write(d, "bom.raw.csv", bom);
    let o = glovetwin(&["glove", "estimate", &path], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn fixture_recording(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::copy(
        root().join("tests/fixtures/recordings/quick-grasp.mcap"),
        &path,
    )
    .unwrap();
    path
}

#[test]
fn existing_outputs_are_replaced_only_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let keep = write(d, "precious.mcap", "a user's file");
    let input = fixture_recording(d, "in.mcap");
    let input = input.to_string_lossy();
    let raw = root().join("tests/fixtures/seed2010/seed2010-reach-turn-grasp.raw.csv");
    let raw = raw.to_string_lossy();
    let attempts: [Vec<&str>; 4] = [
        vec!["demo", "--direct", "--record", &keep],
        vec!["recover", &input, &keep],
        vec!["replay", &input, "--resim", "--out", &keep],
        vec!["glove", "estimate", &raw, "--out", &keep],
    ];
    for args in &attempts {
        refused(args, "exists: refusing to replace it (give --force", d);
        assert_eq!(std::fs::read_to_string(&keep).unwrap(), "a user's file");
    }
    let o = glovetwin(&["recover", &input, &keep, "--force"], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(glovetwin::record::read(Path::new(&keep)).is_ok());
}
