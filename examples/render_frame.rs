//! Renders the default arm at home, with the ball on the table, from every camera preset:
//! `cargo run --release --example render_frame -- OUT_DIR` writes OUT_DIR/<preset>.png.

use glovetwin::render::{Camera, Gpu, PRESETS, RenderSettings, Renderer, SceneModel};
use glovetwin::robot::{Pose, Robot};
use glovetwin::world::SceneConfig;

fn main() -> anyhow::Result<()> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out)?;
    let robot = Robot::default_arm()?;
    let scene = SceneConfig::default();
    let model = SceneModel::new(&robot, &scene)?;
    let gpu = Gpu::new()?;
    println!("{} triangles on {}", model.triangles(), gpu.describe());
    let world_from_ball = Pose::translation(
        scene.ball.position[0],
        scene.ball.position[1],
        scene.ball_rest_z(),
    );
    let state = model.state_from_joints(
        &robot,
        &scene,
        &robot.config.home,
        &robot.config.gripper.open,
        Some(world_from_ball),
    )?;
    let workspace = model.workspace;
    let mut renderer = Renderer::new(gpu, model, RenderSettings::default())?;
    for name in PRESETS {
        let path = out.join(format!("{name}.png"));
        renderer
            .render(&state, &Camera::preset(name, &workspace)?)?
            .save_png(&path)?;
        println!("{}", path.display());
    }
    Ok(())
}
