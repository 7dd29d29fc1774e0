//! Rendering throughput on this machine's adapters: frames/s of a recorded session at 640×480
//! and 1280×720, render only (pipelined readback) and render + PNG files written, per backend
//! (Vulkan/lavapipe, GL/llvmpipe on a CPU-only machine), with shadows, FXAA or 4× MSAA; and
//! a Panda-class mesh robot (panda7 with 70 000 mesh triangles, written at bench time).

#![allow(clippy::unwrap_used, clippy::expect_used)] // bench code: a panic is a failed run with its message
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use glovetwin::analysis;
use glovetwin::analysis::frames::{self, FramesOptions, Timeline};
use glovetwin::record;
use glovetwin::render::{Camera, Gpu, RenderSettings, Renderer, SceneModel};

const FIXTURE: &str = "tests/fixtures/recordings/quick-grasp.mcap";

/// A binary STL of a closed cylinder (radius `r`, length `l`, centred, along z), `segments`
/// around and `rings` along: 2·segments·(rings + 1) triangles.
fn cylinder_stl(r: f32, l: f32, segments: usize, rings: usize) -> Vec<u8> {
    let p = |a: f32, z: f32| [r * a.cos(), r * a.sin(), z];
    let mut tris = Vec::new();
    for i in 0..segments {
        let a0 = std::f32::consts::TAU * i as f32 / segments as f32;
        let a1 = std::f32::consts::TAU * (i + 1) as f32 / segments as f32;
        for k in 0..rings {
            let z0 = -l / 2.0 + l * k as f32 / rings as f32;
            let z1 = -l / 2.0 + l * (k + 1) as f32 / rings as f32;
            tris.push([p(a0, z0), p(a1, z0), p(a1, z1)]);
            tris.push([p(a0, z0), p(a1, z1), p(a0, z1)]);
        }
        tris.push([[0.0, 0.0, l / 2.0], p(a0, l / 2.0), p(a1, l / 2.0)]);
        tris.push([[0.0, 0.0, -l / 2.0], p(a1, -l / 2.0), p(a0, -l / 2.0)]);
    }
    let mut out = vec![0u8; 80];
    out.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        out.extend([0u8; 12]);
        for v in t {
            for c in v {
                out.extend(c.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

/// panda7 with every visual cylinder replaced by a dense STL mesh (100 × 24 segments, 5000
/// triangles each, 70 000 in all): a Panda-class mesh robot, recorded doing the scripted demo
/// into `dir`.
fn mesh_panda_recording(dir: &Path) -> std::path::PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/panda7");
    let urdf = std::fs::read_to_string(root.join("panda7.urdf")).unwrap();
    let mut out = String::new();
    let mut rest = urdf.as_str();
    let mut n = 0;
    while let Some(v) = rest.find("<visual>") {
        let end = v + rest[v..].find("</visual>").unwrap();
        out.push_str(&rest[..v]);
        let mut visual = rest[v..end].to_string();
        if let Some(c) = visual.find("<cylinder radius=\"") {
            let attrs = &visual[c..visual[c..].find("/>").unwrap() + c];
            let num = |key: &str| -> f32 {
                let a = attrs.find(key).unwrap() + key.len();
                attrs[a..a + attrs[a..].find('"').unwrap()].parse().unwrap()
            };
            let (r, l) = (num("radius=\""), num("length=\""));
            n += 1;
            let name = format!("c{n}.stl");
            std::fs::write(dir.join(&name), cylinder_stl(r, l, 100, 24)).unwrap();
            visual = visual.replace(
                &format!("{attrs}/>"),
                &format!("<mesh filename=\"{name}\"/>"),
            );
        }
        out.push_str(&visual);
        rest = &rest[end..];
    }
    out.push_str(rest);
    let urdf_path = dir.join("panda7_meshes.urdf");
    std::fs::write(&urdf_path, out).unwrap();
    let config = std::fs::read_to_string(root.join("panda7.toml"))
        .unwrap()
        .replace("panda7.urdf", "panda7_meshes.urdf");
    let config_path = dir.join("panda7_meshes.toml");
    std::fs::write(&config_path, config).unwrap();
    let robot = glovetwin::robot::Robot::load(Some(&urdf_path), Some(&config_path), &[]).unwrap();
    let rec = dir.join("panda7_meshes.mcap");
    let options = glovetwin::session::SessionOptions {
        record: Some(rec.clone()),
        ..Default::default()
    };
    let scenario = glovetwin::scenario::Scenario::default_scenario().unwrap();
    glovetwin::session::run(
        robot,
        &options,
        glovetwin::session::SessionInput::Scripted(scenario),
    )
    .unwrap();
    rec
}

/// Frames/s drawing `times` of `timeline` and reading them back through the ring, after one
/// warm-up frame.
fn render_only(r: &mut Renderer, timeline: &Timeline, camera: &Camera, times: &[f64]) -> f64 {
    let overlays = frames::OverlayFlags::default();
    r.render(&timeline.state_at(times[0], overlays), camera)
        .unwrap();
    let start = Instant::now();
    let mut n = 0;
    for &t in times {
        n += r
            .submit(&timeline.state_at(t, overlays), camera)
            .unwrap()
            .is_some() as usize;
    }
    n += r.finish().unwrap().len();
    n as f64 / start.elapsed().as_secs_f64()
}

/// The mesh robot's frames/s at 640×480 with shadows and FXAA: render only, and with PNGs.
fn mesh_robot(dir: &Path) {
    set_backend("vulkan");
    let rec = record::read(&mesh_panda_recording(dir)).unwrap();
    let robot = analysis::recorded_robot(&rec).unwrap();
    let scene = analysis::recorded_scene(&rec).unwrap();
    let full: usize = robot
        .urdf
        .description
        .links
        .iter()
        .flat_map(|l| &l.visual)
        .filter(|v| matches!(v.geometry, rapier3d_urdf::urdf_rs::Geometry::Mesh { .. }))
        .count()
        * 5000;
    let model = SceneModel::new(&robot, &scene).unwrap();
    let timeline = Timeline::new(&rec, &model, &scene.world_from_base(), 1.0).unwrap();
    let (t0, t1) = timeline.span();
    let settings = RenderSettings {
        width: 640,
        height: 480,
        ..Default::default()
    };
    let gpu = Gpu::new().unwrap();
    let camera = Camera::preset("three-quarter", &model.workspace).unwrap();
    let mut r = Renderer::new(gpu, model.clone(), settings).unwrap();
    let times = frames::frame_times(t0, t1, 45.0);
    let render_fps = render_only(&mut r, &timeline, &camera, &times);
    let options = FramesOptions {
        fps: 45.0,
        settings,
        frames_dir: Some(dir.join("mesh-frames")),
        ..Default::default()
    };
    let (report, _) = frames::render_timeline(&timeline, model.clone(), &options).unwrap();
    println!(
        "mesh robot (panda7, {full} mesh triangles, drawn as {} in the scene) vulkan 640x480 fxaa: render only {render_fps:.0} frames/s, render + PNG written {:.0} frames/s",
        model.triangles(),
        report.frames_per_s
    );
}

fn set_backend(name: &str) {
    // SAFETY: set before any thread of this process reads the environment concurrently
    // (criterion has not started; wgpu reads it when an instance is made).
    unsafe { std::env::set_var("WGPU_BACKEND", name) };
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let rec = record::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let robot = analysis::recorded_robot(&rec).unwrap_or_else(|e| panic!("{e}"));
    let scene = analysis::recorded_scene(&rec).unwrap_or_else(|e| panic!("{e}"));
    let model = SceneModel::new(&robot, &scene).unwrap_or_else(|e| panic!("{e}"));
    let timeline = Timeline::new(&rec, &model, &scene.world_from_base(), 1.0)
        .unwrap_or_else(|e| panic!("{e}"));
    let (t0, t1) = timeline.span();
    let overlays = frames::OverlayFlags::default();
    println!("scene: {} triangles", model.triangles());
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    mesh_robot(dir.path());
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
                let render_fps = render_only(&mut r, &timeline, &camera, &times);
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
