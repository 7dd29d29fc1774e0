//! Off-screen rendering, checked for meaning rather than bytes: where the ball and the arm
//! land on the image against the camera's own projection, and replays to frames as a user runs
//! them. These run on whatever adapter wgpu finds (Mesa's CPU drivers in CI); no adapter is a
//! failure, not a skip.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glovetwin::render::{Camera, Gpu, Group, Image, RenderSettings, Renderer, SceneModel};
use glovetwin::robot::{Pose, Robot};
use glovetwin::world::SceneConfig;

const FIXTURE: &str = "tests/fixtures/recordings/quick-grasp.mcap";

fn gpu() -> Gpu {
    Gpu::new().unwrap_or_else(|e| panic!("rendering tests need a graphics adapter: {e}"))
}

struct Setup {
    robot: Robot,
    scene: SceneConfig,
    model: SceneModel,
}

fn setup() -> Setup {
    let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
    let scene = SceneConfig::default();
    let model = SceneModel::new(&robot, &scene).unwrap_or_else(|e| panic!("{e}"));
    Setup {
        robot,
        scene,
        model,
    }
}

fn settings(shadows: bool) -> RenderSettings {
    RenderSettings {
        width: 640,
        height: 480,
        shadows,
        ..Default::default()
    }
}

/// With 4× MSAA instead of the default FXAA.
fn msaa() -> RenderSettings {
    RenderSettings {
        msaa: 4,
        fxaa: false,
        ..settings(true)
    }
}

fn render(
    model: SceneModel,
    s: &Setup,
    arm: &[f64],
    ball: Option<Pose>,
    camera: &Camera,
    shadows: bool,
) -> Image {
    render_with(model, s, arm, ball, camera, settings(shadows))
}

fn render_with(
    model: SceneModel,
    s: &Setup,
    arm: &[f64],
    ball: Option<Pose>,
    camera: &Camera,
    settings: RenderSettings,
) -> Image {
    let state = model
        .state_from_joints(&s.robot, &s.scene, arm, &s.robot.config.gripper.open, ball)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut r = Renderer::new(gpu(), model, settings).unwrap_or_else(|e| panic!("{e}"));
    r.render(&state, camera).unwrap_or_else(|e| panic!("{e}"))
}

/// The ball's orange by hue and saturation: shading scales a colour's channels together, so
/// these survive light and shadow; the table's brown is far less saturated.
fn is_ball(p: [u8; 4]) -> bool {
    let [r, g, b] = [p[0] as f64, p[1] as f64, p[2] as f64];
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max < 30.0 || max != r {
        return false;
    }
    let saturation = (max - min) / max;
    let hue = 60.0 * (g - b) / (max - min).max(1e-9);
    saturation > 0.7 && (5.0..35.0).contains(&hue)
}

fn ball_pixels(img: &Image) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for y in 0..img.height {
        for x in 0..img.width {
            if is_ball(img.pixel(x, y)) {
                out.push((x as f64 + 0.5, y as f64 + 0.5));
            }
        }
    }
    out
}

fn centroid(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len().max(1) as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    (sx / n, sy / n)
}

fn ball_at(s: &Setup, x: f64, y: f64) -> Pose {
    Pose::translation(x, y, s.scene.ball_rest_z())
}

#[test]
fn the_ball_lands_where_the_camera_projects_it() {
    let s = setup();
    for preset in ["three-quarter", "front", "side", "top"] {
        let camera = Camera::preset(preset, &s.model.workspace).unwrap();
        for (x, y, settings) in [(0.6, -0.3, settings(true)), (0.75, 0.25, msaa())] {
            let ball = ball_at(&s, x, y);
            let img = render_with(
                s.model.clone(),
                &s,
                &s.robot.config.home,
                Some(ball),
                &camera,
                settings,
            );
            let pixels = ball_pixels(&img);
            assert!(
                pixels.len() > 20,
                "{preset}: only {} ball pixels",
                pixels.len()
            );
            let (cx, cy) = centroid(&pixels);
            let p = camera
                .project(ball.translation.vector.into(), img.width, img.height)
                .unwrap();
            let off = ((cx - p[0]).powi(2) + (cy - p[1]).powi(2)).sqrt();
            assert!(
                off < 2.0,
                "{preset}, ball at ({x}, {y}): centroid ({cx:.1}, {cy:.1}) vs projection ({:.1}, {:.1}): {off:.2} px",
                p[0],
                p[1]
            );
        }
    }
}

#[test]
fn an_empty_table_has_no_ball_pixels() {
    let s = setup();
    let camera = Camera::preset("three-quarter", &s.model.workspace).unwrap();
    let img = render(
        s.model.clone(),
        &s,
        &s.robot.config.home,
        None,
        &camera,
        true,
    );
    assert_eq!(ball_pixels(&img).len(), 0);
    // Same picture, ball drawn: it shows.
    let img = render(
        s.model.clone(),
        &s,
        &s.robot.config.home,
        Some(ball_at(&s, 0.6, -0.3)),
        &camera,
        true,
    );
    assert!(ball_pixels(&img).len() > 20);
}

/// Mean of the three channels over the 5×5 pixels around `p`.
fn brightness(img: &Image, p: [f64; 2]) -> f64 {
    let mut sum = 0.0;
    for dy in -2..=2 {
        for dx in -2..=2 {
            let px = img.pixel((p[0] as i64 + dx) as u32, (p[1] as i64 + dy) as u32);
            sum += (px[0] as f64 + px[1] as f64 + px[2] as f64) / 3.0;
        }
    }
    sum / 25.0
}

/// Pixels darker by 15 % in `with` than in `base`, the ball's own excluded.
fn darkened(with: &Image, base: &Image) -> Vec<(f64, f64)> {
    let sum = |p: [u8; 4]| p[0] as f64 + p[1] as f64 + p[2] as f64;
    let mut out = Vec::new();
    for y in 0..with.height {
        for x in 0..with.width {
            let (a, b) = (with.pixel(x, y), base.pixel(x, y));
            if sum(a) < 0.85 * sum(b) && !is_ball(a) {
                out.push((x as f64 + 0.5, y as f64 + 0.5));
            }
        }
    }
    out
}

#[test]
fn a_raised_ball_casts_its_shadow_where_the_light_puts_it() {
    let s = setup();
    let model = s.model.without(Group::Robot);
    let camera = Camera::preset("top", &model.workspace).unwrap();
    let top = s.scene.table_top();
    let l = nalgebra::Vector3::from(glovetwin::render::TOWARDS_LIGHT).normalize();
    let home = &s.robot.config.home;
    let draw = |ball, shadows| render(model.clone(), &s, home, ball, &camera, shadows);
    for (x, y, lift) in [(0.6, -0.1, 0.12), (0.5, 0.2, 0.25)] {
        let ball = Pose::translation(x, y, top + s.scene.ball.radius + lift);
        let c = ball.translation.vector;
        // Where the light's ray through the ball's centre meets the table top.
        let shadow = c - l * ((c.z - top) / l.z);
        let open = shadow + nalgebra::Vector3::new(-0.12, -0.12, 0.0);
        let (with, base) = (draw(Some(ball), true), draw(None, true));
        let at =
            |p: nalgebra::Vector3<f64>| camera.project(p.into(), with.width, with.height).unwrap();
        let dark = brightness(&with, at(shadow)) / brightness(&base, at(shadow));
        assert!(
            dark < 0.8,
            "ball at ({x}, {y}) +{lift}: the table under its shadow keeps {dark:.2} of its light"
        );
        let lit = brightness(&with, at(open)) / brightness(&base, at(open));
        assert!(
            (0.97..=1.03).contains(&lit),
            "ball at ({x}, {y}) +{lift}: open table at {lit:.2} of its light"
        );
        // The darkened pixels gather around the predicted spot.
        let spot = darkened(&with, &base);
        assert!(spot.len() > 30, "only {} shadowed pixels", spot.len());
        let (cx, cy) = centroid(&spot);
        let p = at(shadow);
        let off = ((cx - p[0]).powi(2) + (cy - p[1]).powi(2)).sqrt();
        assert!(
            off < 3.0,
            "shadow centroid ({cx:.1}, {cy:.1}) vs the light's ray ({:.1}, {:.1}): {off:.1} px",
            p[0],
            p[1]
        );
        // Without shadows the ball darkens nothing.
        let none = darkened(&draw(Some(ball), false), &draw(None, false));
        assert!(
            none.len() < 5,
            "{} pixels darkened without shadows",
            none.len()
        );
    }
}

fn differs(a: [u8; 4], b: [u8; 4]) -> bool {
    (0..3)
        .map(|c| (a[c] as i32 - b[c] as i32).abs())
        .sum::<i32>()
        > 24
}

/// Pixels where the arm is: where the picture with the arm differs from the one without.
fn arm_mask(s: &Setup, arm: &[f64], camera: &Camera) -> (Image, Vec<(f64, f64)>) {
    let with = render(s.model.clone(), s, arm, None, camera, false);
    let without = render(s.model.without(Group::Robot), s, arm, None, camera, false);
    let mut mask = Vec::new();
    for y in 0..with.height {
        for x in 0..with.width {
            if differs(with.pixel(x, y), without.pixel(x, y)) {
                mask.push((x as f64 + 0.5, y as f64 + 0.5));
            }
        }
    }
    (with, mask)
}

#[test]
fn the_arm_covers_the_pixels_where_its_links_project() {
    let s = setup();
    let camera = Camera::preset("side", &s.model.workspace).unwrap();
    let (img, mask) = arm_mask(&s, &s.robot.config.home, &camera);
    assert!(mask.len() > 500, "arm silhouette of {} pixels", mask.len());
    let state = s
        .model
        .state_from_joints(
            &s.robot,
            &s.scene,
            &s.robot.config.home,
            &s.robot.config.gripper.open,
            None,
        )
        .unwrap();
    let mut checked = 0;
    for (i, link) in s.robot.urdf.description.links.iter().enumerate() {
        let Some(world_from_link) = state.world_from_link[i] else {
            continue;
        };
        for visual in &link.visual {
            let o = visual.origin.xyz.0;
            let centre = world_from_link * nalgebra::Point3::new(o[0], o[1], o[2]);
            let p = camera
                .project(centre.coords.into(), img.width, img.height)
                .unwrap();
            let (px, py) = (p[0].floor(), p[1].floor());
            let covered = mask
                .iter()
                .any(|m| (m.0 - 0.5 - px).abs() < 0.5 && (m.1 - 0.5 - py).abs() < 0.5);
            assert!(
                covered,
                "link {} projects to ({px}, {py}), which the arm does not cover",
                link.name
            );
            checked += 1;
        }
    }
    assert!(checked >= 8, "only {checked} link visuals checked");
}

#[test]
fn turning_the_shoulder_turns_the_silhouette_seen_from_above() {
    let s = setup();
    // Straight down the shoulder's axis, so that turning about it turns the picture about
    // one pixel.
    let base = s.scene.world_from_base().translation.vector;
    let mut camera = Camera::preset("top", &s.model.workspace).unwrap();
    camera.eye = (base + nalgebra::Vector3::new(-1e-4, 0.0, 2.5)).into();
    camera.target = base.into();
    camera.fov_y_deg = 50.0;
    let b = camera.project(base.into(), 640, 480).unwrap();
    // The silhouette's direction from the base, as a world angle: looking down with +x up on
    // the image, +y is to the left.
    let angle = |arm: &[f64]| {
        let (_, mask) = arm_mask(&s, arm, &camera);
        assert!(mask.len() > 300);
        let (cx, cy) = centroid(&mask);
        let (wx, wy) = (-(cy - b[1]), -(cx - b[0]));
        wy.atan2(wx)
    };
    let home = s.robot.config.home.clone();
    let mut turned = home.clone();
    turned[0] += 0.6;
    let a0 = angle(&home);
    let a1 = angle(&turned);
    let turn = a1 - a0;
    assert!(
        (turn - 0.6).abs() < 0.1,
        "shoulder_pan +0.6 rad turned the silhouette by {turn:.3} rad"
    );
    // And back the other way.
    let mut back = home.clone();
    back[0] -= 0.4;
    let turn = angle(&back) - a0;
    assert!(
        (turn + 0.4).abs() < 0.1,
        "shoulder_pan −0.4 rad turned it by {turn:.3} rad"
    );
}

// --- the binary -------------------------------------------------------------------------------

fn glovetwin(args: &[&str], env: &[(&str, &str)]) -> Output {
    let recordings =
        std::env::temp_dir().join(format!("glovetwin-render-tests-{}", std::process::id()));
    let mut all = vec![("GLOVETWIN_RECORDINGS", recordings.as_os_str())];
    all.extend(env.iter().map(|&(k, v)| (k, OsStr::new(v))));
    crate::common::glovetwin_with(args, &all)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn fixture_span() -> f64 {
    let rec = glovetwin::record::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(FIXTURE)
            .as_path(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let tf: Vec<u64> = rec
        .messages
        .iter()
        .filter(|m| m.0 == glovetwin::record::topics_names::TF)
        .map(|m| m.1)
        .collect();
    (tf[tf.len() - 1] - tf[0]) as f64 * 1e-9
}

fn pngs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    v.sort();
    v
}

fn assert_frame(path: &Path, w: u32, h: u32) {
    let bytes = std::fs::read(path).unwrap();
    let img = Image::decode_png(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!((img.width, img.height), (w, h), "{}", path.display());
    let first = img.pixel(0, 0);
    let varied = (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| differs(img.pixel(x, y), first))
        .count();
    assert!(
        varied > (w * h / 10) as usize,
        "{} is nearly blank",
        path.display()
    );
}

#[test]
fn replay_writes_fps_times_duration_frames_of_the_asked_size() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    let sheet = dir.path().join("sheet.png");
    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--frames",
            frames.to_str().unwrap(),
            "--fps",
            "10",
            "--size",
            "200x150",
            "--camera",
            "side",
            "--overlay",
            "target,hand,trail",
            "--contact-sheet",
            sheet.to_str().unwrap(),
            "--sheet-frames",
            "6",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = (fixture_span() * 10.0 + 1e-6).floor() as usize;
    let files = pngs(&frames);
    assert_eq!(files.len(), expected, "{}", stderr(&o));
    assert_eq!(
        files.first().unwrap().file_name().unwrap(),
        "frame_000000.png"
    );
    for f in &files {
        assert_frame(f, 200, 150);
    }
    let sheet = Image::decode_png(&std::fs::read(&sheet).unwrap()).unwrap();
    assert!(sheet.width > 3 * 200 && sheet.height > 2 * 150);
    assert!(stderr(&o).contains("rendered"), "{}", stderr(&o));
}

/// A successful render on a headless machine prints no "error:" line: Mesa's Vulkan
/// device-select layer used to make libwayland print "error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment." twice before rendering fine.
#[test]
fn a_headless_render_prints_no_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let sheet = dir.path().join("sheet.png");
    let o = Command::new(env!("CARGO_BIN_EXE_glovetwin"))
        .args([
            "replay",
            FIXTURE,
            "--contact-sheet",
            sheet.to_str().unwrap(),
        ])
        .args(["--sheet-frames", "2", "--size", "64x48"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("NODEVICE_SELECT")
        .env_remove("MESA_VK_DEVICE_SELECT")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(sheet.is_file());
    assert!(
        !err.lines().any(|l| l.to_lowercase().contains("error")),
        "an error line on a run that succeeded:\n{err}"
    );
}

/// `replay --contact-sheet` alone renders only the frames it tiles, and tiles the same frames
/// (the same pixels) as when every frame is rendered for `--frames` too.
#[test]
fn a_contact_sheet_alone_renders_only_its_frames() {
    use glovetwin::analysis::frames::{FramesOptions, render_recording};
    let rec = glovetwin::record::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(FIXTURE)
            .as_path(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir().unwrap();
    let options = |sheet: &str, frames: Option<PathBuf>| FramesOptions {
        fps: 10.0,
        settings: RenderSettings {
            width: 96,
            height: 72,
            ..Default::default()
        },
        contact_sheet: Some(dir.path().join(sheet)),
        sheet_frames: 6,
        frames_dir: frames,
        ..Default::default()
    };
    let alone =
        render_recording(&rec, &options("alone.png", None)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(alone.frames, 6);
    let every = render_recording(&rec, &options("every.png", Some(dir.path().join("f"))))
        .unwrap_or_else(|e| panic!("{e}"));
    let expected = (fixture_span() * 10.0 + 1e-6).floor() as usize;
    assert_eq!(every.frames, expected);
    assert!(expected > 2 * 6);
    let read = |name: &str| {
        Image::decode_png(&std::fs::read(dir.path().join(name)).unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let (a, b) = (read("alone.png"), read("every.png"));
    assert_eq!((a.width, a.height), (3 * (96 + 4) + 4, 2 * (72 + 4) + 4));
    assert!(a == b, "the two sheets differ");
}

#[test]
fn a_time_range_renders_only_that_span() {
    let dir = tempfile::tempdir().unwrap();
    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--frames",
            dir.path().to_str().unwrap(),
            "--fps",
            "20",
            "--size",
            "64x48",
            "--from",
            "1",
            "--to",
            "2.5",
            "--aa",
            "msaa",
            "--no-shadows",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(pngs(dir.path()).len(), 30);
}

#[test]
fn replay_to_video_through_ffmpeg() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("out.mp4");
    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--video",
            video.to_str().unwrap(),
            "--fps",
            "10",
            "--size",
            "160x120",
        ],
        &[],
    );
    assert!(
        o.status.success(),
        "video needs ffmpeg (apt-get install ffmpeg): {}",
        stderr(&o)
    );
    let bytes = std::fs::read(&video).unwrap();
    assert!(bytes.len() > 1000 && &bytes[4..8] == b"ftyp", "not an MP4");
    // ffprobe (from the same package) counts the frames.
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(&video)
        .output()
        .unwrap_or_else(|e| panic!("ffprobe: {e}"));
    let text = String::from_utf8_lossy(&probe.stdout);
    let expected = (fixture_span() * 10.0 + 1e-6).floor() as usize;
    assert_eq!(text.trim(), format!("160,120,{expected}"));
}

#[test]
fn a_missing_ffmpeg_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--video",
            dir.path().join("v.mp4").to_str().unwrap(),
            "--size",
            "64x48",
        ],
        &[("GLOVETWIN_FFMPEG", "/nonexistent/ffmpeg")],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("needs ffmpeg"), "{}", stderr(&o));
}

#[test]
fn frames_go_into_a_copy_of_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("with-images.mcap");
    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--images-into",
            out.to_str().unwrap(),
            "--fps",
            "5",
            "--size",
            "96x72",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rec = glovetwin::record::read(&out).unwrap_or_else(|e| panic!("{e}"));
    let original = glovetwin::record::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(FIXTURE)
            .as_path(),
    )
    .unwrap();
    let images: Vec<_> = rec
        .messages
        .iter()
        .filter(|m| m.0 == glovetwin::record::topics_names::CAMERA_IMAGE)
        .collect();
    assert_eq!(images.len(), (fixture_span() * 5.0 + 1e-6).floor() as usize);
    assert_eq!(
        rec.topics["/camera/image"].schema,
        "foxglove.CompressedImage"
    );
    assert_eq!(rec.messages.len(), original.messages.len() + images.len());
    use prost::Message;
    for (_, _, data) in images {
        let m = foxglove::messages::CompressedImage::decode(data.as_slice()).unwrap();
        assert_eq!(m.format, "png");
        let img = Image::decode_png(&m.data).unwrap();
        assert_eq!((img.width, img.height), (96, 72));
    }
}

#[test]
fn demo_renders_its_own_session() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("s.mcap");
    let frames = dir.path().join("f");
    let o = glovetwin(
        &[
            "demo",
            "--direct",
            "--record",
            rec.to_str().unwrap(),
            "--frames",
            frames.to_str().unwrap(),
            "--fps",
            "4",
            "--size",
            "80x60",
            "--images",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let n = pngs(&frames).len();
    assert!(n >= 4 * 6, "{n} frames");
    let r = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.truncated.is_none());
    assert_eq!(r.topics["/camera/image"].count, n);
}

#[test]
fn bad_camera_size_and_output_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = glovetwin(
        &["replay", FIXTURE, "--frames", d, "--camera", "fisheye"],
        &[],
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("unknown camera 'fisheye'"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("three-quarter, front, side, top"),
        "{}",
        stderr(&o)
    );

    let o = glovetwin(
        &["replay", FIXTURE, "--frames", d, "--size", "640by480"],
        &[],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("WIDTHxHEIGHT"), "{}", stderr(&o));

    let o = glovetwin(
        &[
            "replay",
            FIXTURE,
            "--frames",
            d,
            "--eye",
            "1,1,1",
            "--look-at",
            "1,1,1",
        ],
        &[],
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("eye and target must differ"),
        "{}",
        stderr(&o)
    );

    // A directory under a regular file cannot exist, even for root.
    let file = dir.path().join("plain-file");
    std::fs::write(&file, b"x").unwrap();
    let under = file.join("frames");
    let o = glovetwin(
        &["replay", FIXTURE, "--frames", under.to_str().unwrap()],
        &[],
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cannot write frames here"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("plain-file"), "{}", stderr(&o));
}

#[test]
fn no_adapter_is_a_clear_error_saying_what_to_install() {
    let dir = tempfile::tempdir().unwrap();
    // A backend this build does not have on Linux: no adapter at all.
    let o = glovetwin(
        &["replay", FIXTURE, "--frames", dir.path().to_str().unwrap()],
        &[("WGPU_BACKEND", "metal")],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("no graphics adapter"), "{e}");
    assert!(e.contains("mesa-vulkan-drivers"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn wgpu_backend_picks_the_backend() {
    let dir = tempfile::tempdir().unwrap();
    for (backend, shown) in [("gl", "on Gl"), ("vulkan", "on Vulkan")] {
        let o = glovetwin(
            &[
                "replay",
                FIXTURE,
                "--frames",
                dir.path().to_str().unwrap(),
                "--fps",
                "2",
                "--size",
                "64x48",
            ],
            &[("WGPU_BACKEND", backend)],
        );
        assert!(
            o.status.success(),
            "WGPU_BACKEND={backend} (CI installs mesa-vulkan-drivers for Vulkan): {}",
            stderr(&o)
        );
        assert!(stderr(&o).contains(shown), "{}", stderr(&o));
    }
}

#[test]
fn gl_and_vulkan_draw_the_same_pixels() {
    // Vulkan views the sRGB scene target as bytes for FXAA; GL cannot, so its shader encodes
    // with the same sRGB curve. The two must agree.
    let frames = [
        ("vulkan", tempfile::tempdir().unwrap()),
        ("gl", tempfile::tempdir().unwrap()),
    ];
    for (backend, dir) in &frames {
        let args = [
            "replay",
            FIXTURE,
            "--frames",
            dir.path().to_str().unwrap(),
            "--from",
            "3",
            "--to",
            "3.4",
            "--fps",
            "5",
            "--size",
            "320x240",
        ];
        let o = glovetwin(&args, &[("WGPU_BACKEND", backend)]);
        assert!(o.status.success(), "WGPU_BACKEND={backend}: {}", stderr(&o));
    }
    let [a, b] = frames.each_ref().map(|(_, d)| pngs(d.path()));
    assert!(
        a.len() >= 2 && a.len() == b.len(),
        "{} and {} frames",
        a.len(),
        b.len()
    );
    for (fa, fb) in a.iter().zip(&b) {
        let [ia, ib] = [fa, fb].map(|f| Image::decode_png(&std::fs::read(f).unwrap()).unwrap());
        let diffs: Vec<i32> = ia
            .rgba
            .iter()
            .zip(&ib.rgba)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .collect();
        let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
        let large = diffs.iter().filter(|d| **d > 8).count() as f64 / diffs.len() as f64;
        assert!(
            mean < 0.5 && large < 0.002,
            "{}: mean difference {mean:.3}/255, {:.3} % of channels off by more than 8",
            fa.display(),
            100.0 * large
        );
    }
}
