//! What several end-to-end tests share: the robots shipped in `robots/`.

use std::path::Path;

use glovetwin::robot::Robot;

/// The shipped robot `robots/NAME/NAME.urdf` with its config `NAME.toml`.
pub fn shipped(name: &str) -> Robot {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name);
    Robot::load(
        Some(&dir.join(format!("{name}.urdf"))),
        Some(&dir.join(format!("{name}.toml"))),
        &[],
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}
