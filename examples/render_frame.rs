//! Renders the default arm at home with the ball on the table from every camera preset:
//! `cargo run --release --example render_frame -- OUT_DIR`.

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
    println!("adapter: {}", gpu.describe());
    println!("triangles: {}", model.triangles());
    let ball = Pose::translation(
        scene.ball.position[0],
        scene.ball.position[1],
        scene.ball_rest_z(),
    );
    let state = model.state_from_joints(
        &robot,
        &scene,
        &robot.config.home,
        &robot.config.gripper.open,
        Some(ball),
    )?;
    let workspace = model.workspace;
    let mut renderer = Renderer::new(gpu, model, RenderSettings::default())?;
    for name in PRESETS {
        let t0 = std::time::Instant::now();
        let img = renderer.render(&state, &Camera::preset(name, &workspace)?)?;
        println!("{name}: {:?}", t0.elapsed());
        img.save_png(&out.join(format!("{name}.png")))?;
    }
    for (w, h, msaa, shadows) in [(640, 480, 4, true)] {
        let gpu = Gpu::new()?;
        let settings = RenderSettings {
            width: w,
            height: h,
            msaa,
            shadows,
            ..Default::default()
        };
        let mut r = Renderer::new(gpu, renderer.model().clone(), settings)?;
        let cam = Camera::preset("three-quarter", &workspace)?;
        r.render(&state, &cam)?;
        let n = 100;
        let t0 = std::time::Instant::now();
        let mut got = 0;
        for _ in 0..n {
            got += r.submit(&state, &cam)?.is_some() as usize;
        }
        got += r.finish()?.len();
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{w}x{h} msaa {msaa} shadows {shadows}: {:.1} frames/s ({got})",
            n as f64 / dt
        );
    }
    Ok(())
}
