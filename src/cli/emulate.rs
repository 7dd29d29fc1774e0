//! `glovetwin glove emulate`: a synthetic glove played onto a serial port or a fresh
//! pseudo-terminal, in real time, in either wire format.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use serialport::SerialPort;

use glovetwin::estimate::{EstimatorKind, wire_lines};
use glovetwin::glove::synthetic::{SyntheticOptions, generate};
use glovetwin::glove::{ProcedureOptions, six_face_motion};
use glovetwin::robot::Robot;
use glovetwin::serial::{Frame, LineFramer, SeedSource, WireFormat, parse_feedback, play_lines};
use glovetwin::session::{GloveSettings, glove_session, motion_session};
use glovetwin::world::SceneConfig;

use super::common::{self, named};
use super::teleop::profile_for;

/// Longest rest before the motion (s): the synthetic glove generates every sample up front
/// (at 200 Hz, an hour is 720 000 samples, ~100 MB).
const MAX_REST_S: f64 = 3600.0;
/// Longest wait before sending (s).
const MAX_DELAY_S: f64 = 3600.0;

/// `glovetwin glove emulate` options.
#[derive(Args)]
pub struct EmulateArgs {
    /// What to send.
    #[arg(long, default_value = "raw", value_parser = named::<WireFormat>(WireFormat::NAMES))]
    format: WireFormat,
    /// Scenario TOML the hand performs (default: the demo's reach-grasp-lift).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// A hand motion TOML to perform instead of a scenario: `name`, then `[[keyframe]]`
    /// tables with `t`, `position` (m, from where the hand starts), `yaw_deg`, `pitch_deg`,
    /// `roll_deg`, `grip` (0 open … 1 fist) or `clutch = true` (thumb flexed, index straight).
    /// It says what the hand does, so it can clutch and re-centre, which a scenario cannot.
    #[arg(long, conflicts_with = "scenario")]
    motion: Option<PathBuf>,
    /// Sensor profile (default: seed2010 for seed, imu6 for raw).
    #[arg(long)]
    profile: Option<String>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[arg(long)]
    no_noise: bool,
    /// The hand's tremor from the end of its rest on: `none`, `essential` (8 ± 1.5 Hz, 1 cm,
    /// 3°) or `parkinsonian` (5 ± 0.8 Hz, 1.5 cm, 4°).
    #[arg(long, value_enum, default_value_t = common::TremorKind::None)]
    tremor: common::TremorKind,
    #[command(flatten)]
    hand: common::HandLimitArgs,
    /// Write to this serial port.
    #[arg(long, conflicts_with = "pty")]
    port: Option<String>,
    /// Make a pseudo-terminal and print the path to give `teleop --port`.
    #[arg(long)]
    pty: bool,
    /// With --pty: also make this symbolic link to it (a stable name across restarts). An
    /// existing link there is replaced; any other file is left alone and is an error.
    #[arg(long, requires = "pty")]
    link: Option<PathBuf>,
    /// Baud rate paced (default: 9600 for seed, 115200 for raw).
    #[arg(long)]
    baud: Option<u32>,
    /// What a seed-format glove prints: its 2010 firmware's estimate, or the true pose.
    #[arg(long, default_value = "firmware", value_parser = named::<SeedSource>(SeedSource::NAMES))]
    seed_source: SeedSource,
    /// Seconds of rest before the motion (calibration).
    #[arg(long, allow_negative_numbers = true, default_value_t = 3.0)]
    rest: f64,
    /// First perform the six-face calibration procedure (as `teleop --calibrate` guides a
    /// user through it), then the rest and the scenario. Raw format only.
    #[arg(long)]
    six_face: bool,
    /// Wait this long after the port is ready before sending (s), so a receiver can open it.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    delay: f64,
}

/// Plays the glove until its session ends or Ctrl-C.
pub fn run(args: EmulateArgs) -> Result<ExitCode> {
    let robot = Robot::default_arm()?;
    let scenario = common::load_scenario(args.scenario.as_deref())?;
    let profile = profile_for(args.profile.as_deref(), args.format)?;
    let baud = args.baud.unwrap_or(args.format.default_baud());
    if baud == 0 {
        bail!("--baud must be positive");
    }
    if !(args.rest.is_finite() && (0.0..=MAX_REST_S).contains(&args.rest)) {
        bail!(
            "--rest must be between 0 and {MAX_REST_S} s, not {}",
            args.rest
        );
    }
    if !(args.delay.is_finite() && (0.0..=MAX_DELAY_S).contains(&args.delay)) {
        bail!(
            "--delay must be between 0 and {MAX_DELAY_S} s, not {}",
            args.delay
        );
    }
    let mut glove = GloveSettings::new(profile, EstimatorKind::Full, args.seed);
    glove.noise = !args.no_noise;
    glove.rest = args.rest;
    glove.tremor = args.tremor.tremor();
    glove.limits = args.hand.limits()?;
    let session = match &args.motion {
        Some(path) => motion_session(&common::load_motion(path)?, &glove),
        None => glove_session(&robot, &SceneConfig::default(), &scenario, None, &glove),
    };
    let session = if args.six_face {
        if args.format != WireFormat::Raw {
            bail!(
                "--six-face needs --format raw: a seed-format glove sends its estimate, not its readings"
            );
        }
        let options = SyntheticOptions {
            seed: args.seed,
            noise: !args.no_noise,
            quantise: true,
        };
        let procedure = generate(
            &six_face_motion(ProcedureOptions::default()),
            &session.profile,
            options,
        );
        procedure.followed_by(session)
    } else {
        session
    };
    let lines = wire_lines(&session, args.format, baud, args.seed_source);
    let stop = common::stop_flag();
    let mut port = open_port(&args, baud)?;
    if args.format == WireFormat::Raw {
        // What a glove's firmware does with the host's feedback lines: here, log them.
        let reader = port
            .try_clone()
            .context("cannot listen on the port for feedback")?;
        std::thread::Builder::new()
            .name("feedback".into())
            .spawn(move || log_feedback(reader))?;
    }
    let _ = std::io::stdout().flush();
    eprintln!(
        "emulating a {} glove ({:?} format, {baud} baud): {} lines over {:.1} s; Ctrl-C stops",
        session.profile.name,
        args.format,
        lines.len(),
        lines.last().map_or(0.0, |l| l.t)
    );
    std::thread::sleep(Duration::from_secs_f64(args.delay));
    let report = play_lines(&lines, &mut port, baud, Instant::now(), &|| {
        stop.load(Ordering::Relaxed)
    });
    eprintln!(
        "sent {} lines ({} bytes) in {:.1} s; {} not taken (nobody reading)",
        report.lines, report.bytes, report.seconds, report.not_taken
    );
    Ok(ExitCode::SUCCESS)
}

/// The port to write to: a named one, or the master side of a new pseudo-terminal whose slave
/// path is printed on standard output.
fn open_port(args: &EmulateArgs, baud: u32) -> Result<Box<dyn SerialPort>> {
    match (&args.port, args.pty) {
        (Some(path), _) => Ok(serialport::new(path.as_str(), baud)
            .timeout(Duration::from_millis(10))
            .open()
            .with_context(|| format!("cannot open {path}"))?),
        (None, true) => {
            let (mut master, slave) =
                serialport::TTYPort::pair().context("cannot make a pseudo-terminal")?;
            let name = slave.name().context("the pseudo-terminal has no path")?;
            // The receiver opens the path itself; nobody reading drops lines, as a glove
            // streaming into nothing would.
            drop(slave);
            master.set_timeout(Duration::from_millis(10))?;
            match &args.link {
                Some(link) => {
                    make_link(Path::new(&name), link)?;
                    println!("{name} (linked from {})", link.display());
                }
                None => println!("{name}"),
            }
            Ok(Box::new(master))
        }
        (None, false) => bail!("give --port PATH or --pty"),
    }
}

/// Reads the host's `$GF` feedback lines from `port` and logs each on stderr
/// (`feedback 3 held`), as a glove's firmware would drive its motor; until the process ends.
fn log_feedback(mut port: Box<dyn SerialPort>) {
    let mut framer = LineFramer::new(64).starting_at_line_boundary();
    let (mut buf, mut frames) = ([0u8; 256], Vec::new());
    loop {
        match port.read(&mut buf) {
            Ok(n) if n > 0 => framer.push(&buf[..n], &mut frames),
            Ok(_) => std::thread::sleep(Duration::from_millis(10)),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            // A pseudo-terminal nobody has open reads as an error: wait for the receiver.
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
        for frame in frames.drain(..) {
            match frame {
                Frame::Line(text) if text.trim().is_empty() => {}
                Frame::Line(text) => match parse_feedback(&text) {
                    Ok((seq, pattern)) => eprintln!("feedback {seq} {}", pattern.name()),
                    Err(e) => eprintln!("feedback: skipped `{}`: {e}", text.escape_debug()),
                },
                Frame::Bad(why) => eprintln!("feedback: skipped bytes ({why:?})"),
            }
        }
    }
}

/// Points `link` at `target`: made beside it and renamed into place, so a reader never sees
/// it missing; refuses to replace anything but a symbolic link.
fn make_link(target: &Path, link: &Path) -> Result<()> {
    if let Ok(meta) = std::fs::symlink_metadata(link)
        && !meta.file_type().is_symlink()
    {
        bail!(
            "--link {}: a file that is not a symbolic link is there; not replacing it",
            link.display()
        );
    }
    let tmp = link.with_extension("glovetwin-new");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp)
        .with_context(|| format!("cannot link {}", tmp.display()))?;
    std::fs::rename(&tmp, link).with_context(|| format!("cannot link {}", link.display()))
}
