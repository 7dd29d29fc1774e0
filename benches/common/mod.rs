//! What several benchmarks share: the robots shipped in `robots/`, and a foreign one.

use glovetwin::robot::Robot;

/// Every shipped robot by name: the embedded assist6, then panda7, xarm6 and iiwa7 from
/// `robots/NAME/NAME.urdf` with their configs.
fn shipped() -> Vec<(String, Robot)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = vec![(
        "assist6".to_string(),
        Robot::default_arm().unwrap_or_else(|e| panic!("{e}")),
    )];
    for name in ["panda7", "xarm6", "iiwa7"] {
        let dir = root.join("robots").join(name);
        let urdf = dir.join(format!("{name}.urdf"));
        let config = dir.join(format!("{name}.toml"));
        let robot =
            Robot::load(Some(&urdf), Some(&config), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        out.push((name.to_string(), robot));
    }
    out
}

/// The shipped robots, then Franka's Panda as example-robot-data describes it, with that
/// project's own collision meshes (`tests/fixtures/foreign/`): "panda-erd".
pub fn robots() -> Vec<(String, Robot)> {
    let mut out = shipped();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/foreign");
    let robot = Robot::load(None, Some(&dir.join("panda.toml")), &[])
        .unwrap_or_else(|e| panic!("panda-erd: {e}"));
    out.push(("panda-erd".to_string(), robot));
    out
}
