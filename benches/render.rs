//! Rendering throughput on this machine's adapters: frames/s of a recorded session at 640×480
//! and 1280×720, render only (pipelined readback) and render + PNG files written, per backend
//! (Vulkan/lavapipe, GL/llvmpipe on a CPU-only machine), with shadows, FXAA or 4× MSAA.

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use glovetwin::record;
use glovetwin::render::{Camera, Gpu, RenderSettings, Renderer, SceneModel};
use glovetwin::session::frames::{self, FramesOptions, Timeline};
use glovetwin::session::replay;

const FIXTURE: &str = "tests/fixtures/recordings/quick-grasp.mcap";

fn set_backend(name: &str) {
    // SAFETY: set before any thread of this process reads the environment concurrently
    // (criterion has not started; wgpu reads it when an instance is made).
    unsafe { std::env::set_var("WGPU_BACKEND", name) };
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let robot = replay::recorded_robot(&rec).unwrap_or_else(|e| panic!("{e}"));
    let scene = replay::recorded_scene(&rec).unwrap_or_else(|e| panic!("{e}"));
    let model = SceneModel::new(&robot, &scene).unwrap_or_else(|e| panic!("{e}"));
    let timeline = Timeline::new(&rec, &model, &scene.world_from_base(), 1.0)
        .unwrap_or_else(|e| panic!("{e}"));
    let (t0, t1) = timeline.span();
    let overlays = frames::OverlayFlags::default();
    println!("scene: {} triangles", model.triangles());
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    for backend in ["vulkan", "gl"] {
        set_backend(backend);
        let adapter = match Gpu::new() {
            Ok(g) => g.describe(),
            Err(e) => panic!("{backend}: {e}"),
        };
        println!("{backend}: {adapter}");
        for (w, h) in [(640, 480), (1280, 720)] {
            for (aa, msaa, fxaa, shadows) in [
                ("fxaa", 1, true, true),
                ("msaa4", 4, false, true),
                ("off", 1, false, true),
                ("fxaa, no shadows", 1, true, false),
            ] {
                let settings = RenderSettings {
                    width: w,
                    height: h,
                    msaa,
                    fxaa,
                    shadows,
                    ..Default::default()
                };
                // Render only: states interpolated, drawn, read back through the ring.
                let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
                let camera = Camera::preset("three-quarter", &model.workspace).unwrap();
                let mut r =
                    Renderer::new(gpu, model.clone(), settings).unwrap_or_else(|e| panic!("{e}"));
                let times = frames::frame_times(t0, t1, 45.0);
                r.render(&timeline.state_at(t0, overlays), &camera).unwrap();
                let start = Instant::now();
                let mut n = 0;
                for &t in &times {
                    n += r
                        .submit(&timeline.state_at(t, overlays), &camera)
                        .unwrap()
                        .is_some() as usize;
                }
                n += r.finish().unwrap().len();
                let render_fps = n as f64 / start.elapsed().as_secs_f64();
                // Render + PNG files: the whole `replay --frames` path, adapter set-up and
                // pipeline compilation included.
                let out = dir.path().join(format!("{backend}-{w}-{aa}"));
                let options = FramesOptions {
                    fps: 45.0,
                    settings,
                    frames_dir: Some(out),
                    ..Default::default()
                };
                let (report, _) = frames::render_timeline(&timeline, model.clone(), &options)
                    .unwrap_or_else(|e| panic!("{e}"));
                println!(
                    "{backend} {w}x{h} {aa}: render only {render_fps:.0} frames/s, render + PNG written {:.0} frames/s ({} frames)",
                    report.frames_per_s, report.frames
                );
            }
        }
    }
    set_backend("vulkan,gl");
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
    let camera = Camera::preset("three-quarter", &model.workspace).unwrap();
    let settings = RenderSettings {
        width: 640,
        height: 480,
        ..Default::default()
    };
    let mut r = Renderer::new(gpu, model.clone(), settings).unwrap_or_else(|e| panic!("{e}"));
    let state = timeline.state_at(0.5 * (t0 + t1), overlays);
    let mut g = c.benchmark_group("render");
    g.sample_size(20);
    g.bench_function(
        "one frame 640x480 fxaa shadows, synchronous readback",
        |b| b.iter(|| r.render(&state, &camera).unwrap()),
    );
    let img = r.render(&state, &camera).unwrap();
    g.bench_function("PNG encode 640x480", |b| {
        b.iter(|| img.encode_png().unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
