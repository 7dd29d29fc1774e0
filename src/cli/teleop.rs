//! `glovetwin teleop`: a glove on a serial port drives the arm live, streamed to Foxglove.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::record::LiveServer;
use glovetwin::serial::LinkOptions;
use glovetwin::serial::{LiveFeed, WireFormat};
use glovetwin::session::{
    GloveSettings, GuidedCalibration, LiveSettings, SessionInput, SessionOptions, SessionReport,
    StatusSink,
};
use glovetwin::teleop::{Prediction, TeleopMode};

use super::common::{self, Numbers, RobotArgs, named, parse_numbers, positive};

/// `glovetwin teleop` options.
#[derive(Args)]
pub struct TeleopArgs {
    /// The glove's serial port (e.g. /dev/ttyUSB0, or the path `glove emulate --pty` prints).
    #[arg(long)]
    port: String,
    /// Baud rate (default: 9600 for seed, 115200 for raw).
    #[arg(long)]
    baud: Option<u32>,
    /// What the glove sends.
    #[arg(long, default_value = "raw", value_parser = named::<WireFormat>(WireFormat::NAMES))]
    format: WireFormat,
    /// Sensor profile of the glove (default: seed2010 for seed, imu6 for raw).
    #[arg(long)]
    profile: Option<String>,
    /// Estimator for raw samples.
    #[arg(long, default_value = "full", value_parser = named::<EstimatorKind>(EstimatorKind::NAMES))]
    estimator: EstimatorKind,
    /// Tool metres per hand metre.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    scale: f64,
    /// Flex counts with the hand open, per channel, comma-separated (the stored values;
    /// default: the profile's).
    #[arg(long, value_parser = parse_numbers)]
    grip_open: Option<Numbers>,
    /// Flex counts in a fist, per channel.
    #[arg(long, value_parser = parse_numbers)]
    grip_closed: Option<Numbers>,
    /// Calibrate the flex sensors after the rest: hold the hand open, then make a fist, this
    /// many seconds each (the arm waits meanwhile). Without it, the stored values are used
    /// (--grip-open/--grip-closed, or the profile's).
    #[arg(long, value_name = "SECONDS", num_args = 0..=1, default_missing_value = "2",
          conflicts_with_all = ["grip_open", "grip_closed"])]
    calibrate_grip: Option<f64>,
    /// The glove's own sensor calibration (`glove calibrate --out`), applied to every raw
    /// sample before the estimator.
    #[arg(long, conflicts_with = "calibrate")]
    calibration: Option<PathBuf>,
    /// First guide the six-face sensor calibration on the status line (the arm waits), save
    /// it here, and go on with it applied.
    #[arg(long, value_name = "FILE")]
    calibrate: Option<PathBuf>,
    /// End after this many seconds (default: run until Ctrl-C).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// No glove sample for this long (s): the arm holds where it is.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.5)]
    stale_after: f64,
    /// Fastest the tool target may move (m/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.5)]
    max_tool_speed: f64,
    /// Send no vibration feedback to the glove (a `raw` glove gets `$GF` lines for contact,
    /// grasp held, slowed or limited, glove lost and regained; a `seed` glove never does).
    #[arg(long)]
    no_feedback: bool,
    /// Fastest the tool target may turn (°/s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 120.0)]
    max_tool_turn: f64,
    /// Extrapolate the hand ahead by its velocity: `off`, `auto` (the smoothing's lag plus the
    /// estimate's measured age each tick) or a lead in seconds (0 to 0.2). Position only.
    #[arg(long, default_value = "off", value_parser = Prediction::parse)]
    predict: Prediction,
    /// Cancel a 4–12 Hz tremor from the hand's pose before the mapping (a raw glove: the
    /// canceller needs its sample rate).
    #[arg(long)]
    tremor_filter: bool,
    /// The mode the mapping starts in: `position` (the tool follows the hand's motion) or
    /// `rate` (the hand's tilt from neutral sets the tool's velocity; no position drift).
    /// Two clutch taps switch between them.
    #[arg(long, default_value = "position", value_parser = TeleopMode::parse)]
    mode: TeleopMode,
    /// Follow the hand's estimate through its rests too, playing out what the estimator
    /// corrects there (by default the target holds at a rest and re-anchors after it).
    #[arg(long)]
    no_hold_at_rest: bool,
    /// Grasp assist: how strongly the target is drawn toward the object the hand heads for
    /// (the scene's ball and `other_balls`), from 0 (off) to 1.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    assist: f64,
    #[command(flatten)]
    robot: RobotArgs,
    /// Scene TOML (table, ball, mount).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Record here (default: recordings/<UTC time>-teleop.mcap).
    #[arg(long, conflicts_with = "no_record")]
    record: Option<PathBuf>,
    #[arg(long)]
    no_record: bool,
    #[command(flatten)]
    overwrite: common::Overwrite,
    /// Stream the session live to Foxglove on this address (WebSocket; open
    /// `ws://ADDRESS` in Foxglove). Port 0 picks a free one.
    #[arg(long, default_value = "127.0.0.1:8765", value_name = "HOST:PORT")]
    foxglove: String,
    /// No live view.
    #[arg(long)]
    no_foxglove: bool,
    /// No status line.
    #[arg(long)]
    quiet: bool,
    /// Print the outcome as JSON.
    #[arg(long)]
    json: bool,
}

/// The glove's profile: named, or the format's usual one.
pub fn profile_for(name: Option<&str>, format: WireFormat) -> Result<SensorProfile> {
    common::profile(name.unwrap_or(match format {
        WireFormat::Seed => "seed2010",
        WireFormat::Raw => "imu6",
    }))
}

/// Checks the numbers and returns the profile with the stored grip values applied.
fn checked_profile(args: &TeleopArgs) -> Result<SensorProfile> {
    let mut profile = profile_for(args.profile.as_deref(), args.format)?;
    for (given, slot, what) in [
        (&args.grip_open, &mut profile.flex_open, "--grip-open"),
        (&args.grip_closed, &mut profile.flex_closed, "--grip-closed"),
    ] {
        if let Some(Numbers(v)) = given {
            if v.len() != slot.len() {
                bail!("{what} needs {} counts, one per flex channel", slot.len());
            }
            slot.clone_from(v);
        }
    }
    let flex = profile.flex_open.iter().zip(&profile.flex_closed);
    if let Some((i, (open, _))) = flex.enumerate().find(|(_, (o, c))| o == c) {
        bail!(
            "flex channel {i} reads {open} both open and closed (--grip-open, --grip-closed or \
             the profile): the grip would be undefined"
        );
    }
    positive(args.scale, "--scale", "")?;
    positive(args.stale_after, "--stale-after", " of seconds")?;
    positive(args.max_tool_speed, "--max-tool-speed", " (m/s)")?;
    positive(args.max_tool_turn, "--max-tool-turn", " (°/s)")?;
    if let Some(c) = args.calibrate_grip {
        positive(c, "--calibrate-grip", " of seconds")?;
    }
    if let Some(d) = args.duration {
        positive(d, "--duration", " of seconds")?;
    }
    Ok(profile)
}

/// The status line: on a terminal redrawn in place, otherwise a line every 2 s.
fn status_sink(quiet: bool) -> StatusSink {
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let last_print = Mutex::new(None::<Instant>);
    Arc::new(move |s| {
        if quiet {
            return;
        }
        if terminal {
            eprint!("\r{}\x1b[K", s.line());
            let _ = std::io::stderr().flush();
        } else if let Ok(mut last) = last_print.lock()
            && last.is_none_or(|l| l.elapsed() >= Duration::from_secs(2))
        {
            eprintln!("{}", s.line());
            *last = Some(Instant::now());
        }
    })
}

/// The Foxglove live view, unless asked not to; a view that cannot start is only a warning:
/// the session matters more than its view.
fn live_view(args: &TeleopArgs) -> Result<Option<Arc<LiveServer>>> {
    if args.no_foxglove {
        return Ok(None);
    }
    let (host, port) = args
        .foxglove
        .rsplit_once(':')
        .and_then(|(h, p)| p.parse::<u16>().ok().map(|p| (h.to_string(), p)))
        .with_context(|| format!("--foxglove {}: not HOST:PORT", args.foxglove))?;
    match LiveServer::start(&host, port) {
        Ok(server) => {
            eprintln!(
                "live view: open {} in Foxglove (Open connection → Foxglove WebSocket)",
                server.url()
            );
            Ok(Some(Arc::new(server)))
        }
        Err(e) => {
            eprintln!("warning: no live view: {e}");
            Ok(None)
        }
    }
}

/// Runs a live session until `--duration` or Ctrl-C.
pub fn run(args: TeleopArgs) -> Result<ExitCode> {
    args.overwrite.check(
        args.record
            .iter()
            .chain(&args.calibrate)
            .map(PathBuf::as_path),
    )?;
    let robot = args.robot.load()?;
    let profile = checked_profile(&args)?;
    let baud = args.baud.unwrap_or(args.format.default_baud());
    if baud == 0 {
        bail!("--baud must be positive");
    }
    let mut glove = GloveSettings::new(profile.clone(), args.estimator, 0);
    glove.noise = false;
    if (args.calibration.is_some() || args.calibrate.is_some()) && args.format == WireFormat::Seed {
        bail!(
            "--calibration needs --format raw: a seed-format glove sends its own estimate, not its readings"
        );
    }
    glove.calibration = common::calibration(args.calibration.as_deref(), &profile)?;
    glove.mapping.translation_scale = args.scale;
    glove.mapping.predict = args.predict;
    glove.mapping.hold_at_rest = !args.no_hold_at_rest;
    glove.mapping.mode = args.mode;
    glove.mapping.assist.authority = args.assist;
    if args.tremor_filter {
        glove.mapping.tremor_filter = glovetwin::teleop::TremorFilter::TREMOR_BAND;
    }
    let mut options = SessionOptions {
        kind: "teleop".into(),
        scene: common::load_scene(args.scene.as_deref())?,
        stop: Some(common::stop_flag()),
        duration: args.duration,
        live_view: live_view(&args)?,
        record: common::recording_path(args.record.as_deref(), args.no_record, "teleop"),
        ..SessionOptions::default()
    };
    options
        .note("command_line", common::command_line())
        .note("serial_port", args.port.clone())
        .note("baud", baud.to_string());
    let link = LinkOptions {
        path: args.port.clone(),
        baud,
        max_line: 256,
        max_backoff: Duration::from_secs(2),
        trust_first_line: args.format == WireFormat::Raw,
    };
    let (feedback, outgoing) = if args.format == WireFormat::Raw && !args.no_feedback {
        let (ftx, frx) = mpsc::channel();
        (Some(ftx), Some(frx))
    } else {
        (None, None)
    };
    // The feed owns the reader thread: it ends with the session.
    let feed = LiveFeed::open(link, args.format, profile, Instant::now(), outgoing)?;
    let input = SessionInput::Live(Box::new(LiveSettings {
        glove,
        format: args.format,
        feed,
        stale_after: args.stale_after,
        max_tool_speed: args.max_tool_speed,
        max_tool_turn_rate: args.max_tool_turn.to_radians(),
        status: Some(status_sink(args.quiet)),
        grip_calibration: args.calibrate_grip,
        sensor_calibration: args.calibrate.clone().map(|path| GuidedCalibration {
            save_to: Some(path),
        }),
        feedback,
    }));
    if !args.quiet {
        eprintln!(
            "teleop: {} at {baud} baud, {:?} format; hold the hand still to calibrate; Ctrl-C ends",
            args.port, args.format
        );
    }
    let report = glovetwin::session::run(robot, &options, input);
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) && !args.quiet {
        eprintln!();
    }
    let report = report?;
    common::print_outcome(&report, args.json, print_report)?;
    Ok(ExitCode::SUCCESS)
}

fn print_report(report: &SessionReport) {
    let live = report.live.clone().unwrap_or_default();
    println!(
        "teleop: {:.1} s, {} lines, {} samples, {} bad, {} lost, {} link losses, longest silence {:.2} s",
        report.sim_time,
        live.lines,
        live.samples,
        live.bad_lines(),
        live.lost_samples,
        live.losses,
        live.longest_silence
    );
    if let Some(timing) = &report.live_timing {
        println!(
            "latency        line arrival → motor targets p50 {:.0} µs, p99 {:.0} µs ({} updates); control ticks late p50 {:.0} µs, p99 {:.0} µs; {} of {} ticks overran",
            timing.latency_p50_us,
            timing.latency_p99_us,
            timing.updates,
            timing.tick_late_p50_us,
            timing.tick_late_p99_us,
            timing.tick_overruns,
            timing.ticks
        );
    }
    for (why, n) in &live.bad {
        println!("  bad lines ({why}): {n}");
    }
    let success = if report.grasp.success { "yes" } else { "NO" };
    println!("grasp success  {success}");
    if let Some(r) = &report.recording {
        println!("recording      {r}");
    }
}
