//! The `glovetwin` command line: a thin layer over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::{SensorProfile, read_raw_stream};
use glovetwin::record;
use glovetwin::robot::{Chain, PackagePaths, Robot, RobotConfig, Urdf};
use glovetwin::scenario::Scenario;
use glovetwin::session::{accuracy, demo, eval, frames, offline, placement, plot, replay};
use glovetwin::world::SceneConfig;

mod cli;

#[derive(Parser)]
#[command(
    name = "glovetwin",
    version,
    about = "Digital twin of a glove-driven assistive robot arm"
)]
struct Cli {
    /// Log filter, e.g. `info` or `glovetwin=debug` (also RUST_LOG).
    #[arg(long, global = true, default_value = "warn")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Scripted reach, grasp and lift of a ball; exit 0 when the grasp succeeds.
    Demo(DemoArgs),
    /// Robot description tools.
    #[command(subcommand)]
    Robot(RobotCommand),
    /// Glove tools: estimator accuracy, offline estimation of logged streams.
    #[command(subcommand)]
    Glove(GloveCommand),
    /// A short summary of a recording: duration, topics, message counts, robot, outcome.
    Info(InfoArgs),
    /// Rewrite a truncated or damaged recording as a well-formed file, keeping all it can read.
    Recover(RecoverArgs),
    /// Replay a recording: its recorded states, or (`--resim`) a re-run from its raw glove input.
    Replay(ReplayArgs),
    /// Score recordings: grasp, tracking, smoothness, limits, glove stream; many in parallel.
    Eval(EvalArgs),
    /// Live teleoperation: a glove on a serial port drives the arm in real time.
    Teleop(cli::live::TeleopArgs),
    /// List serial ports (USB vendor/product ids and names where the OS gives them).
    Ports {
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args)]
struct EvalArgs {
    /// Recordings (files or directories of .mcap files).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    #[arg(long)]
    json: bool,
    /// Write PNG plots (hand vs tool trajectory, tracking error over time) per session here.
    #[arg(long)]
    plots: Option<PathBuf>,
}

#[derive(Args)]
struct InfoArgs {
    file: PathBuf,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct RecoverArgs {
    input: PathBuf,
    output: PathBuf,
}

/// Rendering a session to pictures (shared by `replay` and `demo`).
#[derive(Args, Clone, Debug)]
struct RenderArgs {
    /// Write numbered PNG frames (frame_000000.png, …) into this directory.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// Encode a video (e.g. out.mp4) through ffmpeg.
    #[arg(long, value_name = "FILE")]
    video: Option<PathBuf>,
    /// Write one image of evenly spaced frames with their time stamps.
    #[arg(long, value_name = "FILE")]
    contact_sheet: Option<PathBuf>,
    /// Frames on the contact sheet.
    #[arg(long, default_value_t = 12)]
    sheet_frames: usize,
    /// Frames per second of session time.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
    /// Camera preset: three-quarter, front, side, top.
    #[arg(long, default_value = "three-quarter")]
    camera: String,
    /// Camera position x,y,z (m, world frame), overriding the preset's.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    eye: Option<[f64; 3]>,
    /// Point the camera looks at x,y,z (m), overriding the preset's.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    look_at: Option<[f64; 3]>,
    /// Vertical field of view (degrees).
    #[arg(long)]
    fov: Option<f64>,
    /// Start of the rendered span (s of session time).
    #[arg(long)]
    from: Option<f64>,
    /// End of the rendered span (s).
    #[arg(long)]
    to: Option<f64>,
    /// Overlays: target (end-effector target), hand (hand pose in the arm's space), trail
    /// (the ball's path); comma-separated.
    #[arg(long, value_delimiter = ',')]
    overlay: Vec<OverlayArg>,
    /// Anti-aliasing: fxaa (a post pass: fast on CPU drivers), msaa (4 samples per pixel:
    /// smoother edges, about 1.6x the time on llvmpipe) or off.
    #[arg(long, value_enum, default_value_t = AaArg::Fxaa)]
    aa: AaArg,
    /// No shadow map.
    #[arg(long)]
    no_shadows: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum AaArg {
    Fxaa,
    Msaa,
    Off,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum OverlayArg {
    Target,
    Hand,
    Trail,
}

impl RenderArgs {
    fn wanted(&self) -> bool {
        self.frames.is_some() || self.video.is_some() || self.contact_sheet.is_some()
    }

    fn options(&self, images_into: Option<PathBuf>) -> frames::FramesOptions {
        let has = |o: fn(&OverlayArg) -> bool| self.overlay.iter().any(o);
        frames::FramesOptions {
            fps: self.fps,
            settings: glovetwin::render::RenderSettings {
                width: self.size.0,
                height: self.size.1,
                msaa: if self.aa == AaArg::Msaa { 4 } else { 1 },
                fxaa: self.aa == AaArg::Fxaa,
                shadows: !self.no_shadows,
                ..Default::default()
            },
            camera: frames::CameraSpec {
                preset: self.camera.clone(),
                eye: self.eye,
                target: self.look_at,
                fov_y_deg: self.fov,
            },
            from: self.from,
            to: self.to,
            overlays: frames::OverlayFlags {
                target: has(|o| matches!(o, OverlayArg::Target)),
                hand: has(|o| matches!(o, OverlayArg::Hand)),
                trail: has(|o| matches!(o, OverlayArg::Trail)),
            },
            frames_dir: self.frames.clone(),
            video: self.video.clone(),
            contact_sheet: self.contact_sheet.clone(),
            sheet_frames: self.sheet_frames,
            images_into,
            progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        }
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT (e.g. 1280x720)"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|e| format!("'{s}': {e}"))
            .and_then(|n| {
                if (1..=8192).contains(&n) {
                    Ok(n)
                } else {
                    Err(format!("'{s}': sizes go from 1 to 8192"))
                }
            })
    };
    Ok((n(w)?, n(h)?))
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|e| format!("'{s}': {e}")))
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("'{s}' is not x,y,z")),
    }
}

fn print_frames(r: &frames::FramesReport) {
    eprintln!(
        "rendered {} frames ({}x{}, {:.3}–{:.3} s at {} fps) on {}: {:.1} frames/s, {} triangles",
        r.frames, r.width, r.height, r.from, r.to, r.fps, r.adapter, r.frames_per_s, r.triangles
    );
    for (what, path) in [
        ("frames", &r.frames_dir),
        ("video", &r.video),
        ("contact sheet", &r.contact_sheet),
        ("images in", &r.images_into),
    ] {
        if let Some(p) = path {
            eprintln!("  {what}: {p}");
        }
    }
}

#[derive(Args)]
struct ReplayArgs {
    file: PathBuf,
    /// Re-run the session from its recorded raw glove input through the current pipeline.
    #[arg(long)]
    resim: bool,
    /// With --resim: another estimator than the recorded one.
    #[arg(long, value_enum)]
    estimator: Option<EstimatorKind>,
    /// With --resim: record the re-run here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --resim: override a recorded parameter, e.g. `mapping.translation_scale=1.5`,
    /// `mapping.smoothing_tau=0.1`, `rest=2`, `scene.ball.friction=0.5` (repeatable).
    #[arg(long = "param", value_parser = parse_param)]
    params: Vec<(String, String)>,
    #[arg(long)]
    json: bool,
    /// Write a copy of the recording with the rendered frames on /camera/image
    /// (foxglove.CompressedImage, PNG) at --fps.
    #[arg(long, value_name = "FILE")]
    images_into: Option<PathBuf>,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(Subcommand)]
enum GloveCommand {
    /// Estimator accuracy on synthetic sessions (reaches, turns, tilts, rest, motion), for each
    /// sensor profile and estimator, side by side.
    Accuracy(AccuracyArgs),
    /// Estimate hand poses from a logged raw glove stream (CSV).
    Estimate(EstimateArgs),
    /// Play a synthetic glove onto a serial port or a fresh pseudo-terminal, in real time.
    Emulate(cli::live::EmulateArgs),
}

#[derive(Args)]
struct AccuracyArgs {
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Noise-free sensors (quantisation only).
    #[arg(long)]
    no_noise: bool,
    /// Also list every session, not only the summary.
    #[arg(long)]
    sessions: bool,
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct EstimateArgs {
    /// Raw stream: the 2010 fixture format or glovetwin's own.
    file: PathBuf,
    /// Sensor profile (default: the one the file names).
    #[arg(long)]
    profile: Option<String>,
    #[arg(long, value_enum, default_value_t = EstimatorKind::Full)]
    estimator: EstimatorKind,
    /// Causal, sample by sample (`live`), or using the whole stream (`offline`, `full` only).
    #[arg(long, value_enum, default_value_t = ModeArg::Live)]
    mode: ModeArg,
    /// Where to write the poses (CSV); default: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With `--estimator seed`: write the lines the 2010 firmware would have printed.
    #[arg(long)]
    serial_out: Option<PathBuf>,
    /// A truth file (`t_s,segment,x_m,y_m,z_m,yaw_deg,...`) to report the errors against.
    #[arg(long)]
    truth: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    Live,
    Offline,
}

#[derive(Args)]
struct DemoArgs {
    /// Randomise the ball's place within the reachable part of the table.
    #[arg(long)]
    seed: Option<u64>,
    /// Ball place on the table, `X,Y` in metres (world frame).
    #[arg(long, value_parser = parse_xy, conflicts_with = "seed")]
    ball: Option<[f64; 2]>,
    /// URDF of another robot (default: the embedded assist6).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Robot config (TOML) for --robot (default: NAME.toml beside the URDF).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Scene settings (TOML: physics rate, table, ball, mount).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Scenario (TOML waypoints) instead of the embedded reach-grasp-lift.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Never close the gripper (a negative check: there must be no grasp).
    #[arg(long)]
    no_close: bool,
    /// Control-loop rate (Hz).
    #[arg(long, default_value_t = 100.0)]
    control_hz: f64,
    /// Drive the arm straight from the scenario's tool targets, without the glove.
    #[arg(long)]
    direct: bool,
    /// Estimator turning the glove's readings into a hand pose.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Full)]
    estimator: EstimatorKind,
    /// Sensor profile of the synthetic glove (seed2010, imu6).
    #[arg(long, default_value = "imu6")]
    profile: String,
    /// Seed of the glove's sensor noise (default: --seed, or 0).
    #[arg(long)]
    noise_seed: Option<u64>,
    /// A noise-free glove (quantisation only).
    #[arg(long)]
    no_noise: bool,
    /// Translation scale of the teleop mapping (tool displacement per hand displacement).
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Directories holding `package://` packages.
    #[arg(long = "package-path")]
    package_paths: Vec<PathBuf>,
    /// Print the outcome as JSON.
    #[arg(long)]
    json: bool,
    /// Record the session here (default: recordings/<UTC time>-demo.mcap, or the directory in
    /// GLOVETWIN_RECORDINGS).
    #[arg(long, conflicts_with = "no_record")]
    record: Option<PathBuf>,
    /// Do not record the session.
    #[arg(long)]
    no_record: bool,
    /// Run paced against the wall clock (1 = real time), as a live session would.
    #[arg(long)]
    pace: Option<f64>,
    /// Add the rendered frames (at --fps, --size) to the session's recording on /camera/image.
    #[arg(long, conflicts_with = "no_record")]
    images: bool,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(Subcommand)]
enum RobotCommand {
    /// Print a URDF's kinematic tree, joints and limits, and the tool pose for given joints.
    Check(CheckArgs),
}

#[derive(Args)]
struct CheckArgs {
    urdf: PathBuf,
    /// Robot config naming base and tool frames.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Joint values in the URDF's movable-joint order (printed), comma-separated.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    fk: Option<Vec<f64>>,
    /// Report the pose of this link instead of the tool frame.
    #[arg(long)]
    link: Option<String>,
    #[arg(long = "package-path")]
    package_paths: Vec<PathBuf>,
    #[arg(long)]
    json: bool,
}

fn parse_param(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| format!("expected KEY=VALUE, got '{s}'"))
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!("expected X,Y, got '{s}'"));
    };
    let p = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("'{v}': {e}"));
    let (x, y) = (p(x)?, p(y)?);
    if !x.is_finite() || !y.is_finite() {
        return Err("coordinates must be finite".into());
    }
    Ok([x, y])
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(&cli.log));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::Demo(args) => run_demo(args),
        Command::Robot(RobotCommand::Check(args)) => run_check(args).map(|()| ExitCode::SUCCESS),
        Command::Glove(GloveCommand::Accuracy(args)) => {
            run_accuracy(args).map(|()| ExitCode::SUCCESS)
        }
        Command::Glove(GloveCommand::Estimate(args)) => {
            run_estimate(args).map(|()| ExitCode::SUCCESS)
        }
        Command::Info(args) => run_info(args).map(|()| ExitCode::SUCCESS),
        Command::Recover(args) => run_recover(args),
        Command::Replay(args) => run_replay(args),
        Command::Eval(args) => run_eval(args).map(|()| ExitCode::SUCCESS),
        Command::Teleop(args) => {
            let recording = if args.no_record {
                None
            } else {
                Some(
                    args.record
                        .clone()
                        .unwrap_or_else(|| default_recording_path("teleop")),
                )
            };
            cli::live::run_teleop(args, recording)
        }
        Command::Ports { json } => cli::live::run_ports(json),
        Command::Glove(GloveCommand::Emulate(args)) => cli::live::run_emulate(args),
    };
    match result {
        Ok(code) => code,
        // A closed pipe (`glovetwin glove estimate FILE | head`) is the reader's choice, not an error.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The scenario in `path`, or the embedded default.
fn load_scenario(path: Option<&std::path::Path>) -> Result<Scenario> {
    Ok(match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Scenario::from_toml(&text, &path.display().to_string())?
        }
        None => Scenario::default_scenario()?,
    })
}

fn run_demo(args: DemoArgs) -> Result<ExitCode> {
    let robot = match (&args.robot, &args.config) {
        (None, None) => Robot::default_arm()?,
        (u, c) => Robot::load(u.as_deref(), c.as_deref(), &args.package_paths)?,
    };
    let scenario = load_scenario(args.scenario.as_deref())?;
    let scenario = if args.no_close {
        scenario.never_closing()
    } else {
        scenario
    };
    let mut options = demo::DemoOptions::new(scenario);
    options.control_hz = args.control_hz;
    if !args.direct {
        let profile = SensorProfile::by_name(&args.profile).with_context(|| {
            format!(
                "unknown profile '{}' (known: {})",
                args.profile,
                SensorProfile::NAMES.join(", ")
            )
        })?;
        if !args.scale.is_finite() || args.scale <= 0.0 {
            bail!("--scale must be a positive number, not {}", args.scale);
        }
        let mut glove = demo::GloveInput::new(
            profile,
            args.estimator,
            args.noise_seed.or(args.seed).unwrap_or(0),
        );
        glove.noise = !args.no_noise;
        glove.mapping.translation_scale = args.scale;
        options.input = demo::DemoInput::Glove(Box::new(glove));
    }
    if let Some(path) = &args.scene {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        options.scene = toml::from_str::<SceneConfig>(&text)
            .with_context(|| format!("scene {}", path.display()))?;
    }
    if let Some(seed) = args.seed {
        options.scene.ball.position = placement::random_ball_place(&options.scene, seed);
    }
    if let Some(xy) = args.ball {
        options.scene.ball.position = xy;
    }
    // Rendering works from the recording: without one, record to a temporary file.
    let render = args.render.wanted() || args.images;
    let scratch = if args.no_record && render {
        Some(tempfile::Builder::new().suffix(".mcap").tempfile()?)
    } else {
        None
    };
    if let Some(tmp) = &scratch {
        options.record = Some(tmp.path().to_path_buf());
    } else if !args.no_record {
        let path = match &args.record {
            Some(p) => p.clone(),
            None => default_recording_path("demo"),
        };
        options.record = Some(path);
    }
    options.pace = args.pace;
    // Ctrl-C ends the session at the next control tick and finishes the recording.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    if let Err(e) =
        ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed))
    {
        eprintln!("warning: Ctrl-C will not finish the recording: {e}");
    }
    options.stop = Some(stop);
    options.metadata.set(
        "command_line",
        std::env::args().collect::<Vec<_>>().join(" "),
    );
    options.metadata.set(
        "ball_seed",
        args.seed.map(|s| s.to_string()).unwrap_or_default(),
    );
    let report = demo::run(robot, &options)?;
    if report.interrupted {
        eprintln!(
            "interrupted at {:.2} s; the recording is complete up to there",
            report.sim_time
        );
    }
    if let Some(e) = &report.recording_error {
        eprintln!("warning: recording failed: {e}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report);
    }
    if render {
        let Some(path) = &options.record else {
            bail!("rendering needs the session's recording");
        };
        let rec = record::read(path)?;
        let into = args.images.then(|| path.clone());
        let r = frames::render_recording(&rec, &args.render.options(into))?;
        print_frames(&r);
    }
    Ok(if report.grasp.success && report.world_sane {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `recordings/<UTC time>-<kind>.mcap`, or under `GLOVETWIN_RECORDINGS`.
fn default_recording_path(kind: &str) -> PathBuf {
    let dir = std::env::var_os("GLOVETWIN_RECORDINGS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("recordings"));
    let stamp = humantime::format_rfc3339_millis(std::time::SystemTime::now())
        .to_string()
        .replace([':', '-'], "")
        .replace('.', "-");
    dir.join(format!("{stamp}-{kind}.mcap"))
}

fn run_info(args: InfoArgs) -> Result<()> {
    let rec = record::read(&args.file)?;
    let summary = replay::summarise(&rec)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    println!("{}", args.file.display());
    println!("  duration   {:.2} s", summary.duration);
    println!("  robot      {}", summary.robot);
    println!("  input      {}", summary.input);
    if let Some(t) = &summary.truncated {
        println!("  truncated  yes: {t}");
    }
    println!(
        "  outcome    grasp {}, {} events, {} drops",
        if summary.grasp_success {
            "success"
        } else {
            "none"
        },
        summary.events,
        summary.drops
    );
    println!("  topics");
    for (name, t) in &rec.topics {
        println!(
            "    {:<16} {:>7} msgs  {:<26} {}",
            name, t.count, t.schema, t.message_encoding
        );
    }
    println!(
        "  attachments {}",
        rec.attachments
            .iter()
            .map(|a| a.0.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn run_recover(args: RecoverArgs) -> Result<ExitCode> {
    let rec = record::recover(&args.input, &args.output)?;
    let n = rec.messages.len();
    match &rec.truncated {
        Some(why) => println!(
            "recovered {n} messages ({:.2} s) into {}; the input stopped early: {why}",
            rec.duration(),
            args.output.display()
        ),
        None => println!(
            "copied {n} messages ({:.2} s) into {}; the input was complete",
            rec.duration(),
            args.output.display()
        ),
    }
    Ok(ExitCode::SUCCESS)
}

fn run_replay(args: ReplayArgs) -> Result<ExitCode> {
    let rec = record::read(&args.file)?;
    if let Some(why) = &rec.truncated {
        eprintln!(
            "warning: {} is truncated ({why}); replaying what it holds",
            args.file.display()
        );
    }
    if args.render.wanted() || args.images_into.is_some() {
        if args.resim {
            bail!(
                "--resim and rendering options do not go together: render the re-run's --out file"
            );
        }
        let options = args.render.options(args.images_into.clone());
        let report = frames::render_recording(&rec, &options)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print_frames(&report);
        }
        return Ok(ExitCode::SUCCESS);
    }
    if !args.resim {
        for line in replay::playback(&rec)? {
            println!("{line}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let outcome = replay::resim_with(&rec, args.estimator, &args.params, args.out.as_deref())?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&outcome)?);
    } else {
        println!(
            "resim of {}: grasp {}; {} joint states compared, {} differ; grasp events {}",
            args.file.display(),
            if outcome.report.grasp.success {
                "success"
            } else {
                "none"
            },
            outcome.compared,
            outcome.differing,
            if outcome.same_events {
                "identical"
            } else {
                "DIFFERENT"
            }
        );
    }
    Ok(if outcome.identical() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn run_eval(args: EvalArgs) -> Result<()> {
    let mut files = Vec::new();
    for path in &args.files {
        if path.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(path)
                .with_context(|| format!("cannot list {}", path.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(path.clone());
        }
    }
    let scores = eval::score_files(&files);
    let agg = eval::aggregate(&scores);
    if let Some(dir) = &args.plots {
        for file in &files {
            let drawn = record::read(file)
                .map_err(anyhow::Error::from)
                .and_then(|rec| Ok(plot::plot_session(&rec, dir)?));
            match drawn {
                Ok(paths) => paths
                    .iter()
                    .for_each(|p| eprintln!("wrote {}", p.display())),
                Err(e) => eprintln!("warning: no plots for {}: {e:#}", file.display()),
            }
        }
    }
    if args.json {
        let sessions: Vec<serde_json::Value> = scores
            .iter()
            .map(|s| match s {
                Ok(s) => serde_json::to_value(s).unwrap_or_default(),
                Err(e) => serde_json::json!({ "error": e }),
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "sessions": sessions, "aggregate": agg })
            )?
        );
    } else {
        print!("{}", eval::markdown(&scores, &agg));
    }
    Ok(())
}

fn run_accuracy(args: AccuracyArgs) -> Result<()> {
    let scores = accuracy::evaluate(args.seed, !args.no_noise);
    let summary = accuracy::summarise(&scores);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "summary": summary, "sessions": scores })
            )?
        );
        return Ok(());
    }
    if args.sessions {
        println!(
            "| session | profile | estimator | mode | orientation RMS / max (°) | endpoint mean / max (cm) | final error (cm) |"
        );
        println!("|---|---|---|---|---|---|---|");
        for s in &scores {
            println!(
                "| {} | {} | {} | {:?} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} |",
                s.session,
                s.profile,
                s.estimator,
                s.mode,
                s.orientation_rms_deg,
                s.orientation_max_deg,
                s.endpoint_mean_cm,
                s.endpoint_max_cm,
                s.final_error_cm
            );
        }
        println!();
    }
    print!("{}", accuracy::markdown(&summary));
    Ok(())
}

fn run_estimate(args: EstimateArgs) -> Result<()> {
    let file = std::fs::File::open(&args.file)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    let origin = args.file.display().to_string();
    let stream = read_raw_stream(std::io::BufReader::new(file), &origin)?;
    let name = args
        .profile
        .clone()
        .or(stream.profile.clone())
        .context("the file names no sensor profile: give --profile")?;
    let profile = SensorProfile::by_name(&name).with_context(|| {
        format!(
            "unknown profile '{name}' (known: {})",
            SensorProfile::NAMES.join(", ")
        )
    })?;
    let mode = match args.mode {
        ModeArg::Live => accuracy::Mode::Live,
        ModeArg::Offline => accuracy::Mode::Offline,
    };
    if matches!(mode, accuracy::Mode::Offline) && args.estimator == EstimatorKind::Seed {
        bail!("the seed estimator has no offline mode (it is the 2010 firmware, sample by sample)");
    }
    if args.serial_out.is_some() && args.estimator != EstimatorKind::Seed {
        bail!("--serial-out needs --estimator seed");
    }
    let rows = offline::estimate_stream(&stream.samples, &profile, args.estimator, mode);
    match &args.out {
        Some(path) => {
            let f = std::fs::File::create(path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            offline::write_poses(std::io::BufWriter::new(f), &rows)?;
        }
        None if args.truth.is_none() => offline::write_poses(std::io::stdout().lock(), &rows)?,
        None => {}
    }
    if let Some(path) = &args.serial_out {
        let text: String = rows.iter().filter_map(|r| r.serial.clone()).collect();
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.truth {
        let f =
            std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        let truth = offline::read_truth(std::io::BufReader::new(f), &path.display().to_string())
            .map_err(anyhow::Error::msg)?;
        let c = offline::compare_truth(&rows, &truth);
        eprintln!(
            "{} estimator ({:?}) vs truth, {} rows: position RMS {:.2} cm, max {:.2} cm, final {:.2} cm; yaw RMS {:.2}°",
            args.estimator.name(),
            mode,
            c.rows,
            c.position_rms_cm,
            c.position_max_cm,
            c.final_position_error_cm,
            c.yaw_rms_deg
        );
    }
    Ok(())
}

fn print_report(r: &demo::DemoReport) {
    let g = &r.grasp;
    println!("glovetwin demo: {} on {}", r.scenario, r.robot);
    println!(
        "  ball start     ({:.3}, {:.3}, {:.3}) m",
        r.ball_start[0], r.ball_start[1], r.ball_start[2]
    );
    println!(
        "  ball end       ({:.3}, {:.3}, {:.3}) m",
        r.ball_end[0], r.ball_end[1], r.ball_end[2]
    );
    for e in &g.events {
        println!(
            "  {:>7.3} s  {:<9} lift {:+.3} m",
            e.t,
            format!("{:?}", e.kind).to_lowercase(),
            e.lift
        );
    }
    println!("  grasp success  {}", if g.success { "yes" } else { "NO" });
    println!("  lift height    {:.3} m (max, while grasped)", g.max_lift);
    println!("  hold time      {:.2} s (longest)", g.max_hold);
    println!("  drops          {}", g.drops);
    println!(
        "  IK             {} of {} ticks unreachable, closest-pose error up to {:.1} mm; tracking error up to {:.1} mm",
        r.ik_unreachable_ticks,
        r.control_ticks,
        r.max_ik_position_error * 1e3,
        r.max_tracking_error * 1e3
    );
    if let Some(gl) = &r.glove {
        println!(
            "  glove          {} profile, {} estimator, {} samples",
            gl.profile, gl.estimator, gl.samples
        );
        println!(
            "  hand tracking  position RMS {:.1} mm (max {:.1}), orientation RMS {:.2}° (max {:.2}°)",
            gl.hand_position_rms * 1e3,
            gl.hand_position_max * 1e3,
            gl.hand_orientation_rms_deg,
            gl.hand_orientation_max_deg
        );
        println!(
            "  tool target    {:.1} mm RMS from the scripted target (max {:.1}); {} ticks clamped to the workspace",
            gl.target_error_rms * 1e3,
            gl.target_error_max * 1e3,
            gl.clamped_ticks
        );
    }
    println!(
        "  world          {}",
        if r.world_sane {
            "stable (all bodies finite and bounded)"
        } else {
            "UNSTABLE"
        }
    );
    println!(
        "  sim time       {:.2} s at {} Hz physics / {} Hz control ({} steps)",
        r.sim_time, r.physics_hz, r.control_hz, r.physics_steps
    );
    println!("  wall time      {:.3} s", r.wall_time);
    println!("  real-time      {:.1}x", r.real_time_factor);
}

fn run_check(args: CheckArgs) -> Result<()> {
    let config = args
        .config
        .as_deref()
        .map(RobotConfig::from_file)
        .transpose()?;
    let packages = PackagePaths {
        packages: config
            .as_ref()
            .map(|c| c.packages.clone())
            .unwrap_or_default(),
        roots: args.package_paths.clone(),
    }
    .with_env();
    let urdf = Urdf::from_file(&args.urdf, &packages)?;
    let model = &urdf.model;
    let config_origin = args
        .config
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    if let Some(c) = &config {
        c.validate(model, &config_origin)?;
    }
    let (base, tool, tool_offset) = match &config {
        Some(c) => (
            model.link_index(&c.base_link).unwrap_or(model.root),
            model.link_index(&c.tool_link).unwrap_or(model.root),
            c.tool_offset(),
        ),
        None => (
            model.root,
            model.deepest_leaf(),
            glovetwin::robot::Pose::identity(),
        ),
    };
    let chain = Chain::between(model, base, tool, tool_offset)?;
    let fk = match &args.fk {
        Some(q) => {
            let target = args.link.as_deref().unwrap_or(&model.links[tool].name);
            let index = model
                .link_index(target)
                .with_context(|| format!("no link named '{target}'"))?;
            if q.len() != model.dofs.len() {
                bail!(
                    "--fk has {} values; the robot has {} movable joints: {}",
                    q.len(),
                    model.dofs.len(),
                    model.dof_names().join(", ")
                );
            }
            let root_from_link = model.link_pose(target, q)?;
            let root_from_tool = if args.link.is_none() {
                root_from_link * tool_offset
            } else {
                root_from_link
            };
            Some((model.links[index].name.clone(), root_from_tool))
        }
        None => None,
    };
    if args.json {
        let joints: Vec<_> = model
            .joints
            .iter()
            .map(|j| {
                serde_json::json!({
                    "name": j.name,
                    "type": j.kind,
                    "parent": model.links[j.parent_link].name,
                    "child": model.links[j.child_link].name,
                    "dof": j.dof,
                    "limits": {"lower": finite_or_null(j.limits.lower), "upper": finite_or_null(j.limits.upper),
                               "effort": j.limits.effort, "velocity": j.limits.velocity},
                    "mimic": j.mimic.map(|m| serde_json::json!({"joint": model.joints[m.leader].name, "multiplier": m.multiplier, "offset": m.offset})),
                })
            })
            .collect();
        let mut out = serde_json::json!({
            "robot": model.name,
            "root": model.links[model.root].name,
            "dof": model.dofs.len(),
            "movable_joints": model.dof_names(),
            "joints": joints,
            "base_link": model.links[base].name,
            "tool_link": model.links[tool].name,
            "chain_joints": chain.names,
        });
        if let Some((link, pose)) = fk {
            let t = pose.translation.vector;
            let q = pose.rotation.quaternion();
            let (r, p, y) = pose.rotation.euler_angles();
            out["fk"] = serde_json::json!({
                "link": link,
                "position": [t.x, t.y, t.z],
                "quaternion_xyzw": [q.i, q.j, q.k, q.w],
                "rpy": [r, p, y],
            });
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "robot '{}' ({}): {} links, {} joints, {} DOF",
        model.name,
        urdf.origin,
        model.links.len(),
        model.joints.len(),
        model.dofs.len()
    );
    println!("kinematic tree:");
    print_tree(model, model.root, 1);
    println!("movable joints (order of --fk values):");
    for (i, &j) in model.dofs.iter().enumerate() {
        let joint = &model.joints[j];
        let l = &joint.limits;
        let unit = if joint.kind == glovetwin::robot::JointKind::Prismatic {
            ("m", "N", "m/s")
        } else {
            ("rad", "N·m", "rad/s")
        };
        let range = if l.is_bounded() {
            format!("[{:.4}, {:.4}] {}", l.lower, l.upper, unit.0)
        } else {
            "unbounded".into()
        };
        println!(
            "  {i}: {:<20} {:<10} {range}, effort {} {}, velocity {} {}",
            joint.name,
            format!("{:?}", joint.kind).to_lowercase(),
            l.effort,
            unit.1,
            l.velocity,
            unit.2
        );
    }
    for joint in model.joints.iter().filter(|j| j.mimic.is_some()) {
        if let Some(m) = joint.mimic {
            println!(
                "  -: {:<20} mimics {} × {} + {}",
                joint.name, model.joints[m.leader].name, m.multiplier, m.offset
            );
        }
    }
    println!(
        "tool frame: {} (base {}){}",
        model.links[tool].name,
        model.links[base].name,
        if config.is_none() {
            ", the leaf of the longest chain (no config given)"
        } else {
            ""
        }
    );
    if let Some((link, pose)) = fk {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        let (r, p, y) = pose.rotation.euler_angles();
        println!("pose of {link} in {}:", model.links[model.root].name);
        println!("  position       {:.9} {:.9} {:.9} m", t.x, t.y, t.z);
        println!(
            "  quaternion xyzw {:.9} {:.9} {:.9} {:.9}",
            q.i, q.j, q.k, q.w
        );
        println!("  rpy            {:.9} {:.9} {:.9} rad", r, p, y);
    }
    Ok(())
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

fn print_tree(model: &glovetwin::robot::RobotModel, link: usize, depth: usize) {
    println!("{}{}", "  ".repeat(depth), model.links[link].name);
    for &j in &model.links[link].child_joints {
        let joint = &model.joints[j];
        println!(
            "{}└─ {} ({:?})",
            "  ".repeat(depth + 1),
            joint.name,
            joint.kind
        );
        print_tree(model, joint.child_link, depth + 2);
    }
}
