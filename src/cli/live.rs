//! `glovetwin teleop`, `glovetwin glove emulate` and `glovetwin ports`: a glove on a serial
//! port, real or emulated.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use clap::builder::TypedValueParser;
use serialport::SerialPort;

use glovetwin::estimate::EstimatorKind;
use glovetwin::estimate::seed_glove;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::serial::emulate;
use glovetwin::serial::link::{LinkOptions, read_link};
use glovetwin::serial::{LiveFeed, SeedSource, WireFormat};
use glovetwin::session::demo;
use glovetwin::session::live::LiveInput;

#[derive(Args)]
pub struct TeleopArgs {
    /// The glove's serial port (e.g. /dev/ttyUSB0, or the path `glove emulate --pty` prints).
    #[arg(long)]
    pub port: String,
    /// Baud rate (default: 9600 for seed, 115200 for raw).
    #[arg(long)]
    pub baud: Option<u32>,
    /// What the glove sends.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(WireFormat::ALL.map(|f| clap::builder::PossibleValue::new(f.name()).help(f.description()))).try_map(|s| s.parse::<WireFormat>()), default_value_t = WireFormat::Raw)]
    pub format: WireFormat,
    /// Sensor profile of the glove (default: seed2010 for seed, imu6 for raw).
    #[arg(long)]
    pub profile: Option<String>,
    /// Estimator for raw samples.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Full)]
    pub estimator: EstimatorKind,
    /// Tool metres per hand metre.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Flex counts with the hand open, per channel (skips nothing: these are the stored
    /// values; default: the profile's).
    #[arg(long, value_delimiter = ',')]
    pub grip_open: Option<Vec<f64>>,
    /// Flex counts in a fist, per channel.
    #[arg(long, value_delimiter = ',')]
    pub grip_closed: Option<Vec<f64>>,
    /// Calibrate the flex sensors after the rest: hold the hand open, then make a fist, this
    /// many seconds each (the arm waits meanwhile). Without it, the stored values are used
    /// (--grip-open/--grip-closed, or the profile's).
    #[arg(long, value_name = "SECONDS", num_args = 0..=1, default_missing_value = "2",
          conflicts_with_all = ["grip_open", "grip_closed"])]
    pub calibrate_grip: Option<f64>,
    /// End after this many seconds (default: run until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// No glove sample for this long (s): the arm holds where it is.
    #[arg(long, default_value_t = 0.5)]
    pub stale_after: f64,
    /// Fastest the tool target may move (m/s).
    #[arg(long, default_value_t = 0.5)]
    pub max_tool_speed: f64,
    #[arg(long)]
    pub robot: Option<PathBuf>,
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[arg(long = "package-path")]
    pub package_paths: Vec<PathBuf>,
    /// Scene TOML (table, ball, mount).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Record here (default: recordings/<UTC time>-teleop.mcap).
    #[arg(long, conflicts_with = "no_record")]
    pub record: Option<PathBuf>,
    #[arg(long)]
    pub no_record: bool,
    /// Stream the session live to Foxglove on this address (WebSocket; open
    /// `ws://ADDRESS` in Foxglove). Port 0 picks a free one.
    #[arg(long, default_value = "127.0.0.1:8765", value_name = "HOST:PORT")]
    pub foxglove: String,
    /// No live view.
    #[arg(long)]
    pub no_foxglove: bool,
    /// No status line.
    #[arg(long)]
    pub quiet: bool,
    /// Print the outcome as JSON.
    #[arg(long)]
    pub json: bool,
}

fn profile_for(name: Option<&str>, format: WireFormat) -> Result<SensorProfile> {
    let name = name.unwrap_or(match format {
        WireFormat::Seed => "seed2010",
        WireFormat::Raw => "imu6",
    });
    SensorProfile::by_name(name).with_context(|| {
        format!(
            "unknown profile '{name}' (known: {})",
            SensorProfile::NAMES.join(", ")
        )
    })
}

/// Runs a live session; `recording` is where it goes (None: not recorded).
pub fn run_teleop(args: TeleopArgs, recording: Option<PathBuf>) -> Result<ExitCode> {
    let robot = match (&args.robot, &args.config) {
        (None, None) => Robot::default_arm()?,
        (u, c) => Robot::load(u.as_deref(), c.as_deref(), &args.package_paths)?,
    };
    let mut profile = profile_for(args.profile.as_deref(), args.format)?;
    for (given, slot, what) in [
        (&args.grip_open, &mut profile.flex_open, "--grip-open"),
        (&args.grip_closed, &mut profile.flex_closed, "--grip-closed"),
    ] {
        if let Some(v) = given {
            if v.len() != slot.len() || !v.iter().all(|x| x.is_finite()) {
                bail!(
                    "{what} needs {} finite counts, one per flex channel",
                    slot.len()
                );
            }
            *slot = v.clone();
        }
    }
    if !(args.scale.is_finite() && args.scale > 0.0) {
        bail!("--scale must be a positive number");
    }
    if let Some(c) = args.calibrate_grip
        && !(c.is_finite() && c > 0.0)
    {
        bail!("--calibrate-grip needs a positive number of seconds");
    }
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--duration must be a positive number of seconds");
    }
    let baud = args.baud.unwrap_or(args.format.default_baud());
    if baud == 0 {
        bail!("--baud must be positive");
    }
    if !(args.stale_after.is_finite() && args.stale_after > 0.0) {
        bail!("--stale-after must be a positive number of seconds");
    }
    if !(args.max_tool_speed.is_finite() && args.max_tool_speed > 0.0) {
        bail!("--max-tool-speed must be a positive speed (m/s)");
    }
    let mut options = demo::DemoOptions::new(Scenario::default_scenario()?);
    if let Some(path) = &args.scene {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        options.scene =
            toml::from_str(&text).with_context(|| format!("scene {}", path.display()))?;
    }
    let mut glove = demo::GloveInput::new(profile.clone(), args.estimator, 0);
    glove.noise = false;
    glove.mapping.translation_scale = args.scale;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        eprintln!("warning: Ctrl-C will not finish the recording: {e}");
    }
    let (tx, rx) = mpsc::channel();
    let reader_stop = Arc::new(AtomicBool::new(false));
    let reader = {
        let options = LinkOptions {
            path: args.port.clone(),
            baud,
            max_line: 256,
            max_backoff: Duration::from_secs(2),
            trust_first_line: args.format == WireFormat::Raw,
        };
        let stop = reader_stop.clone();
        std::thread::Builder::new()
            .name("glove-reader".into())
            .spawn(move || read_link(options, stop, tx))?
    };
    let feed = LiveFeed::new(rx, args.format, profile, Instant::now());
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let quiet = args.quiet;
    let last_print = Mutex::new(None::<Instant>);
    let status: glovetwin::session::live::StatusSink = Arc::new(move |s| {
        if quiet {
            return;
        }
        if terminal {
            eprint!("\r{}\x1b[K", s.line());
            let _ = std::io::stderr().flush();
        } else if let Ok(mut last) = last_print.lock() {
            // Not a terminal: a line every 2 s.
            if last.is_none_or(|l| l.elapsed() >= Duration::from_secs(2)) {
                eprintln!("{}", s.line());
                *last = Some(Instant::now());
            }
        }
    });
    options.input = demo::DemoInput::Live(Box::new(LiveInput {
        glove,
        format: args.format,
        feed: Arc::new(Mutex::new(feed)),
        stale_after: args.stale_after,
        max_tool_speed: args.max_tool_speed,
        status: Some(status),
        grip_calibration: args.calibrate_grip,
    }));
    options.duration = args.duration;
    if !args.no_foxglove {
        let (host, port) = args
            .foxglove
            .rsplit_once(':')
            .and_then(|(h, p)| p.parse::<u16>().ok().map(|p| (h.to_string(), p)))
            .with_context(|| format!("--foxglove {}: not HOST:PORT", args.foxglove))?;
        match glovetwin::record::LiveServer::start(&host, port) {
            Ok(server) => {
                eprintln!(
                    "live view: open {} in Foxglove (Open connection → Foxglove WebSocket)",
                    server.url()
                );
                options.live_view = Some(Arc::new(server));
            }
            // The session matters more than its view.
            Err(e) => eprintln!("warning: no live view: {e}"),
        }
    }
    options.stop = Some(stop);
    options.record = recording;
    options.metadata.set(
        "command_line",
        std::env::args().collect::<Vec<_>>().join(" "),
    );
    options.metadata.set("serial_port", args.port.clone());
    options.metadata.set("baud", baud.to_string());
    if !args.quiet {
        eprintln!(
            "teleop: {} at {baud} baud, {:?} format; hold the hand still to calibrate; Ctrl-C ends",
            args.port, args.format
        );
    }
    let report = demo::run(robot, &options);
    reader_stop.store(true, Ordering::Relaxed);
    let _ = reader.join();
    if terminal && !args.quiet {
        eprintln!();
    }
    let report = report?;
    if let Some(e) = &report.recording_error {
        eprintln!("warning: recording failed: {e}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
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
                "latency        line arrival → motor targets p50 {:.0} µs, p99 {:.0} µs ({} updates); control ticks late p50 {:.0} µs, p99 {:.0} µs",
                timing.latency_p50_us,
                timing.latency_p99_us,
                timing.updates,
                timing.tick_late_p50_us,
                timing.tick_late_p99_us
            );
        }
        for (why, n) in &live.bad {
            println!("  bad lines ({why}): {n}");
        }
        println!(
            "grasp success  {}",
            if report.grasp.success { "yes" } else { "NO" }
        );
        if let Some(r) = &report.recording {
            println!("recording      {r}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(Args)]
pub struct EmulateArgs {
    /// What to send.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(WireFormat::ALL.map(|f| clap::builder::PossibleValue::new(f.name()).help(f.description()))).try_map(|s| s.parse::<WireFormat>()), default_value_t = WireFormat::Raw)]
    pub format: WireFormat,
    /// Scenario TOML the hand performs (default: the demo's reach-grasp-lift).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Sensor profile (default: seed2010 for seed, imu6 for raw).
    #[arg(long)]
    pub profile: Option<String>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub no_noise: bool,
    /// Write to this serial port.
    #[arg(long, conflicts_with = "pty")]
    pub port: Option<String>,
    /// Make a pseudo-terminal and print the path to give `teleop --port`.
    #[arg(long)]
    pub pty: bool,
    /// With --pty: also make this symbolic link to it (a stable name across restarts).
    #[arg(long, requires = "pty")]
    pub link: Option<PathBuf>,
    /// Baud rate paced (default: 9600 for seed, 115200 for raw).
    #[arg(long)]
    pub baud: Option<u32>,
    /// What a seed-format glove prints: its 2010 firmware's estimate, or the true pose.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(SeedSource::ALL.map(|f| clap::builder::PossibleValue::new(f.name()).help(f.description()))).try_map(|s| s.parse::<SeedSource>()), default_value_t = SeedSource::Firmware)]
    pub seed_source: SeedSource,
    /// Seconds of rest before the motion (calibration).
    #[arg(long, default_value_t = 3.0)]
    pub rest: f64,
    /// Wait this long after the port is ready before sending (s), so a receiver can open it.
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
}

pub fn run_emulate(args: EmulateArgs) -> Result<ExitCode> {
    let robot = Robot::default_arm()?;
    let scenario = crate::load_scenario(args.scenario.as_deref())?;
    let profile = profile_for(args.profile.as_deref(), args.format)?;
    let baud = args.baud.unwrap_or(args.format.default_baud());
    if baud == 0 {
        bail!("--baud must be positive");
    }
    if !(args.rest.is_finite() && args.rest >= 0.0) {
        bail!("--rest must be a non-negative number of seconds");
    }
    let options = demo::DemoOptions::new(scenario);
    let mut glove = demo::GloveInput::new(profile, EstimatorKind::Full, args.seed);
    glove.noise = !args.no_noise;
    glove.rest = args.rest;
    let session = demo::glove_session(&robot, &options, &glove);
    let lines = seed_glove::lines_from(&session, args.format, baud, args.seed_source);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let mut port: Box<dyn serialport::SerialPort> = match (&args.port, args.pty) {
        (Some(path), _) => serialport::new(path.as_str(), baud)
            .timeout(Duration::from_millis(10))
            .open()
            .with_context(|| format!("cannot open {path}"))?,
        (None, true) => {
            let (mut master, slave) =
                serialport::TTYPort::pair().context("cannot make a pseudo-terminal")?;
            let name = slave.name().context("the pseudo-terminal has no path")?;
            // The receiver opens the path itself; nobody reading drops lines, as a glove
            // streaming into nothing would.
            drop(slave);
            master.set_timeout(Duration::from_millis(10))?;
            if let Some(link) = &args.link {
                let tmp = link.with_extension("glovetwin-new");
                let _ = std::fs::remove_file(&tmp);
                std::os::unix::fs::symlink(&name, &tmp)
                    .with_context(|| format!("cannot link {}", tmp.display()))?;
                std::fs::rename(&tmp, link)
                    .with_context(|| format!("cannot link {}", link.display()))?;
                println!("{name} (linked from {})", link.display());
            } else {
                println!("{name}");
            }
            Box::new(master)
        }
        (None, false) => bail!("give --port PATH or --pty"),
    };
    let _ = std::io::stdout().flush();
    eprintln!(
        "emulating a {} glove ({:?} format, {baud} baud): {} lines over {:.1} s; Ctrl-C stops",
        session.profile.name,
        args.format,
        lines.len(),
        lines.last().map_or(0.0, |l| l.t)
    );
    if args.delay > 0.0 && args.delay.is_finite() {
        std::thread::sleep(Duration::from_secs_f64(args.delay));
    }
    let report = emulate::play(&lines, &mut port, baud, Instant::now(), &|| {
        stop.load(Ordering::Relaxed)
    });
    eprintln!(
        "sent {} lines ({} bytes) in {:.1} s; {} not taken (nobody reading)",
        report.lines, report.bytes, report.seconds, report.not_taken
    );
    Ok(ExitCode::SUCCESS)
}

/// `glovetwin ports`.
pub fn run_ports(json: bool) -> Result<ExitCode> {
    let ports = glovetwin::serial::ports().context("cannot list serial ports")?;
    if json {
        println!("{}", serde_json::to_string_pretty(&ports)?);
        return Ok(ExitCode::SUCCESS);
    }
    if ports.is_empty() {
        println!("no serial ports found (pseudo-terminals are not listed)");
    }
    for p in ports {
        let usb = match (p.vid, p.pid) {
            (Some(v), Some(d)) => format!(" {v:04x}:{d:04x}"),
            _ => String::new(),
        };
        let names: Vec<String> = [p.manufacturer, p.product, p.serial_number]
            .into_iter()
            .flatten()
            .collect();
        println!("{}  {}{usb}  {}", p.path, p.kind, names.join(" / "));
    }
    Ok(ExitCode::SUCCESS)
}
