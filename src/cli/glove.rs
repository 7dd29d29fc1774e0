//! `glovetwin glove accuracy|estimate|emulate|calibrate|synthesize`: the estimators on synthetic
//! sessions, on a logged raw stream, a synthetic glove played onto a serial port, the glove's
//! own calibration, and a synthetic glove's raw stream written out.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use glovetwin::estimate::EstimatorKind;
use glovetwin::estimate::evaluation;
use glovetwin::estimate::evaluation::accuracy::{self, Mode};
use glovetwin::files;

use super::common::{self, named};

/// Glove tools.
#[derive(Subcommand)]
pub enum GloveCommand {
    /// Estimator accuracy on synthetic sessions (reaches, turns, tilts, rest, motion), for each
    /// sensor profile and estimator, side by side.
    Accuracy(AccuracyArgs),
    /// Estimate hand poses from a logged raw glove stream (CSV).
    Estimate(EstimateArgs),
    /// Play a synthetic glove onto a serial port or a fresh pseudo-terminal, in real time.
    Emulate(super::emulate::EmulateArgs),
    /// Fit the glove's own calibration (accelerometer offset, scale, cross-axis; gyro offset,
    /// scale, cross-axis) from a raw recording of the six-face procedure.
    Calibrate(super::calibrate::CalibrateArgs),
    /// Write a synthetic glove's raw stream of a motion (the six-face procedure or an accuracy
    /// session), with its truth and SI samples.
    Synthesize(super::synthesize::SynthesizeArgs),
}

/// `glovetwin glove accuracy` options.
#[derive(Args)]
pub struct AccuracyArgs {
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

/// `glovetwin glove estimate` options.
#[derive(Args)]
pub struct EstimateArgs {
    /// Raw stream: the 2010 fixture format or glovetwin's own.
    file: PathBuf,
    /// Sensor profile (default: the one the file names).
    #[arg(long)]
    profile: Option<String>,
    #[arg(long, default_value = "full", value_parser = named::<EstimatorKind>(EstimatorKind::NAMES))]
    estimator: EstimatorKind,
    /// Causal, sample by sample (`live`), or using the whole stream (`offline`, `full` only).
    #[arg(long, default_value = "live", value_parser = named::<Mode>(Mode::NAMES))]
    mode: Mode,
    /// Where to write the poses (CSV); default: standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With `--estimator seed`: write the lines the 2010 firmware would have printed.
    #[arg(long)]
    serial_out: Option<PathBuf>,
    /// A truth file (`t_s,segment,x_m,y_m,z_m,yaw_deg,...`) to report the errors against.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// The glove's own calibration (`glove calibrate --out`), applied to every sample.
    #[arg(long)]
    calibration: Option<PathBuf>,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

/// Runs a glove subcommand.
pub fn run(command: GloveCommand) -> Result<std::process::ExitCode> {
    match command {
        GloveCommand::Accuracy(args) => accuracy(args)?,
        GloveCommand::Estimate(args) => estimate(args)?,
        GloveCommand::Emulate(args) => return super::emulate::run(args),
        GloveCommand::Calibrate(args) => super::calibrate::run(args)?,
        GloveCommand::Synthesize(args) => super::synthesize::run(args)?,
    }
    Ok(std::process::ExitCode::SUCCESS)
}

fn accuracy(args: AccuracyArgs) -> Result<()> {
    let scores = accuracy::evaluate(args.seed, !args.no_noise);
    let summary = accuracy::summarise(&scores);
    if args.json {
        let out = serde_json::json!({ "summary": summary, "sessions": scores });
        println!("{}", serde_json::to_string_pretty(&out)?);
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

fn estimate(args: EstimateArgs) -> Result<()> {
    let (stream, profile) = common::raw_stream(&args.file, args.profile.as_deref())?;
    if args.mode == Mode::Offline && args.estimator == EstimatorKind::Seed {
        bail!("the seed estimator has no offline mode (it is the 2010 firmware, sample by sample)");
    }
    if args.serial_out.is_some() && args.estimator != EstimatorKind::Seed {
        bail!("--serial-out needs --estimator seed");
    }
    let calibration = common::calibration(args.calibration.as_deref(), &profile)?;
    if calibration.is_some() && args.estimator == EstimatorKind::Seed {
        bail!(
            "--calibration does not apply to the seed estimator: it is the 2010 firmware, which works on counts"
        );
    }
    let inputs: Vec<&std::path::Path> = std::iter::once(args.file.as_path())
        .chain(args.truth.as_deref())
        .chain(args.calibration.as_deref())
        .collect();
    for out in [&args.out, &args.serial_out].into_iter().flatten() {
        files::ensure_not_input(out, &inputs)?;
    }
    let outputs = [&args.out, &args.serial_out].into_iter().flatten();
    args.overwrite.check(outputs.map(PathBuf::as_path))?;
    report_stream(&args.file, &stream.samples, &profile);
    let rows = evaluation::estimate_stream(
        &stream.samples,
        &profile,
        calibration.as_ref(),
        args.estimator,
        args.mode,
    );
    match &args.out {
        Some(path) => files::write_atomic(path, |w| evaluation::write_poses(w, &rows))?,
        None if args.truth.is_none() => evaluation::write_poses(std::io::stdout().lock(), &rows)?,
        None => {}
    }
    report_unreliable(&rows);
    if let Some(path) = &args.serial_out {
        let text: String = rows.iter().filter_map(|r| r.serial.clone()).collect();
        files::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    }
    if let Some(path) = &args.truth {
        let f =
            std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        let truth =
            evaluation::read_truth(std::io::BufReader::new(f), &path.display().to_string())?;
        let c = evaluation::compare_truth(&rows, &truth);
        if c.rows == 0 {
            bail!(
                "{}: no estimate to compare with the truth (the stream has no samples after calibration)",
                args.file.display()
            );
        }
        eprintln!(
            "{} estimator ({:?}) vs truth, {} rows: position RMS {:.2} cm, max {:.2} cm, final {:.2} cm, largest step beyond the truth's {:.2} cm; yaw RMS {:.2}°",
            args.estimator.name(),
            args.mode,
            c.rows,
            c.position_rms_cm,
            c.position_max_cm,
            c.final_position_error_cm,
            c.max_step_cm,
            c.yaw_rms_deg
        );
    }
    Ok(())
}

/// Warns of what the stream itself says is wrong: samples at a sensor's full scale.
fn report_stream(
    file: &std::path::Path,
    raw: &[glovetwin::glove::RawSample],
    profile: &glovetwin::glove::SensorProfile,
) {
    let n = evaluation::saturation(raw, profile);
    if n.gyro + n.accel > 0 {
        eprintln!(
            "warning: {}: {} samples with the accelerometer at its ±{:.1} g full scale and {} with the gyro at ±{:.0} °/s (profile {}): the estimate is wrong there; a part with a larger range, or a profile that says its range, is needed",
            file.display(),
            n.accel,
            profile.accel_range / glovetwin::glove::G,
            n.gyro,
            profile.gyro_range.to_degrees(),
            profile.name
        );
    }
}

/// Warns where the position was not to be followed (a motion too long without a rest).
fn report_unreliable(rows: &[evaluation::PoseRow]) {
    let unreliable = rows
        .iter()
        .filter(|r| !r.estimate.position_reliable)
        .count();
    if unreliable > 0 {
        let spells = rows
            .windows(2)
            .filter(|w| w[0].estimate.position_reliable && !w[1].estimate.position_reliable)
            .count();
        eprintln!(
            "warning: position unreliable in {unreliable} of {} samples ({spells} motions went on too long without a rest; the position held there and was re-anchored at the next rest)",
            rows.len()
        );
    }
}
