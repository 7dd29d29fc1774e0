//! `glovetwin glove synthesize MOTION --out raw.csv`: a synthetic glove performs a motion — the
//! six-face calibration procedure or a session of the accuracy set — and its raw stream is
//! written as a glove would have logged it, with the truth and the SI samples beside it for
//! other tools.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use glovetwin::estimate::evaluation::accuracy;
use glovetwin::files;
use glovetwin::glove::synthetic::{HandMotion, SyntheticOptions, SyntheticSession, generate};
use glovetwin::glove::{ProcedureOptions, six_face_motion};
use glovetwin::glove::{SensorCalibration, write_raw_csv};

use super::common;

/// `glovetwin glove synthesize` options.
#[derive(Args)]
pub struct SynthesizeArgs {
    /// `six-face` (the calibration procedure) or a session of `glove accuracy` (`reach-20cm`,
    /// `motion-60s`, …).
    motion: String,
    /// Sensor profile of the synthetic glove.
    #[arg(long, default_value = "imu6-datasheet")]
    profile: String,
    /// Seed of the sensor errors and noise: the same seed is the same glove.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Noise-free sensors (quantisation only).
    #[arg(long)]
    no_noise: bool,
    /// With `six-face`: how far each face sits off square (°).
    #[arg(long, default_value_t = 0.0)]
    face_tilt: f64,
    /// The raw stream (glovetwin's raw CSV, counts).
    #[arg(long)]
    out: PathBuf,
    /// The truth: `t_s,segment,x_m,y_m,z_m,yaw_deg,tilt_deg,qx,qy,qz,qw` (start_from_hand).
    #[arg(long)]
    truth: Option<PathBuf>,
    /// The samples in SI units as the estimators see them: `t_s,gx,gy,gz` (rad/s),
    /// `ax,ay,az` (m/s²), after `--calibration` if given.
    #[arg(long)]
    si_out: Option<PathBuf>,
    /// A calibration to apply to the SI samples.
    #[arg(long, requires = "si_out")]
    calibration: Option<PathBuf>,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

fn motion(name: &str, face_tilt: f64) -> Result<HandMotion> {
    if name == "six-face" {
        if !(face_tilt.is_finite() && face_tilt.abs() <= 30.0) {
            bail!("--face-tilt {face_tilt}: must be within ±30°");
        }
        return Ok(six_face_motion(ProcedureOptions {
            face_tilt_deg: face_tilt,
            ..ProcedureOptions::default()
        }));
    }
    let sessions = accuracy::sessions();
    if let Some(m) = sessions.iter().find(|m| m.name == name) {
        return Ok(m.clone());
    }
    let names: Vec<&str> = sessions.iter().map(|m| m.name.as_str()).collect();
    bail!(
        "unknown motion '{name}' (known: six-face, {})",
        names.join(", ")
    )
}

/// Generates and writes the stream (and the truth and SI samples where asked).
pub fn run(args: SynthesizeArgs) -> Result<()> {
    let motion = motion(&args.motion, args.face_tilt)?;
    let profile = common::profile(&args.profile)?;
    let calibration = match &args.calibration {
        Some(path) => {
            let c = SensorCalibration::load(path)?;
            c.check_profile(&profile.name)?;
            Some(c)
        }
        None => None,
    };
    let outputs: Vec<&std::path::Path> = std::iter::once(args.out.as_path())
        .chain(args.truth.as_deref())
        .chain(args.si_out.as_deref())
        .collect();
    for (i, a) in outputs.iter().enumerate() {
        if outputs[..i].iter().any(|b| b == a) {
            bail!("{} is given twice as an output", a.display());
        }
        if let Some(c) = &args.calibration {
            files::ensure_not_input(a, &[c.as_path()])?;
        }
    }
    args.overwrite.check(outputs.iter().copied())?;
    let options = SyntheticOptions {
        seed: args.seed,
        noise: !args.no_noise,
        quantise: true,
    };
    let session = generate(&motion, &profile, options);
    let raw: Vec<_> = session.samples.iter().map(|s| s.raw.clone()).collect();
    files::write_atomic(&args.out, |w| write_raw_csv(w, &raw, &profile.name))?;
    if let Some(path) = &args.truth {
        files::write_atomic(path, |w| write_truth(w, &session))?;
    }
    if let Some(path) = &args.si_out {
        files::write_atomic(path, |w| write_si(w, &session, calibration.as_ref()))?;
    }
    eprintln!(
        "{}: {} samples of '{}' through {} (seed {})",
        args.out.display(),
        raw.len(),
        motion.name,
        profile.name,
        args.seed
    );
    Ok(())
}

fn write_truth(w: &mut dyn Write, s: &SyntheticSession) -> std::io::Result<()> {
    writeln!(w, "t_s,segment,x_m,y_m,z_m,yaw_deg,tilt_deg,qx,qy,qz,qw")?;
    for t in &s.truth {
        let (_, _, yaw) = t.orientation.euler_angles();
        let up = t.orientation * nalgebra::Vector3::z();
        let tilt = up.z.clamp(-1.0, 1.0).acos().to_degrees();
        let q = t.orientation.coords;
        let p = t.position;
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{}",
            t.t,
            t.label.replace(',', ";"),
            p.x,
            p.y,
            p.z,
            yaw.to_degrees(),
            tilt,
            q.x,
            q.y,
            q.z,
            q.w
        )?;
    }
    Ok(())
}

fn write_si(
    w: &mut dyn Write,
    s: &SyntheticSession,
    calibration: Option<&SensorCalibration>,
) -> std::io::Result<()> {
    writeln!(w, "t_s,gx,gy,gz,ax,ay,az")?;
    for sample in &s.samples {
        let c = calibration.map(|c| c.apply(sample));
        let x = c.as_ref().unwrap_or(sample);
        let (g, a) = (x.gyro, x.accel);
        writeln!(w, "{},{},{},{},{},{},{}", x.t, g.x, g.y, g.z, a.x, a.y, a.z)?;
    }
    Ok(())
}
