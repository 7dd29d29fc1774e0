//! `glovetwin glove calibrate RAW --out glove.toml`: the glove's own calibration, fitted from a
//! raw recording of the six-face procedure.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use glovetwin::estimate::calibrate::{self, CalibrationFit, FitError, Hold};
use glovetwin::files;
use glovetwin::glove::MIN_FACE_HOLD_S;

use super::common;

/// `glovetwin glove calibrate` options.
#[derive(Args)]
pub struct CalibrateArgs {
    /// Raw recording of the procedure (the CSV formats `glove estimate` reads): start at rest
    /// palm down, then rest the glove on each of its six faces in any order, each still for at
    /// least 2 s, moved between by hand.
    file: PathBuf,
    /// Sensor profile (default: the one the file names).
    #[arg(long)]
    profile: Option<String>,
    /// Where to write the calibration (TOML), for `--calibration` of `glove estimate`, `demo`
    /// and `teleop`.
    #[arg(long)]
    out: PathBuf,
    /// Print the fit as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

/// Fits, reports and writes the calibration; a recording that lacks a face is an error that
/// lists every hold found, and nothing is written.
pub fn run(args: CalibrateArgs) -> Result<()> {
    files::ensure_not_input(&args.out, &[args.file.as_path()])?;
    args.overwrite.check([args.out.as_path()])?;
    let origin = args.file.display().to_string();
    let (stream, profile) = common::raw_stream(&args.file, args.profile.as_deref())?;
    let samples: Vec<_> = stream.samples.iter().map(|r| profile.to_si(r)).collect();
    let fit = match calibrate::fit(&samples, &profile) {
        Ok(fit) => fit,
        Err(e) => {
            if let FitError::MissingFaces { holds, .. } | FitError::Implausible { holds, .. } = &e {
                let mut err = std::io::stderr().lock();
                writeln!(err, "holds found in {origin}:")?;
                print_holds(&mut err, holds)?;
            }
            return Err(e.into());
        }
    };
    let notes = [
        format!("fitted from {origin} ({} samples)", samples.len()),
        format!(
            "accelerometer residual {:.2} mg; gravity across {} turns {:.3} deg before the gyro correction, {:.3} deg after",
            fit.accel_residual_mg, fit.turns, fit.turn_error_before_deg, fit.turn_error_after_deg
        ),
    ];
    let text = fit.calibration.to_toml(&notes);
    files::write_atomic(&args.out, |w| w.write_all(text.as_bytes()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&fit)?);
    } else {
        println!("holds found in {origin}:");
        print_holds(&mut std::io::stdout().lock(), &fit.holds)?;
        print_fit(&fit);
        println!("wrote {}", args.out.display());
    }
    Ok(())
}

fn print_holds(w: &mut dyn Write, holds: &[Hold]) -> std::io::Result<()> {
    for h in holds {
        let verdict = h.problem.map(|p| p.to_string()).unwrap_or("used".into());
        writeln!(
            w,
            "  {:7.2} – {:7.2} s  face {} ({:.1}° off it)  {verdict}",
            h.start, h.end, h.face, h.off_face_deg
        )?;
    }
    if holds.is_empty() {
        writeln!(
            w,
            "  none (no stretch where the glove was still for {MIN_FACE_HOLD_S} s)"
        )?;
    }
    Ok(())
}

fn print_fit(fit: &CalibrationFit) {
    let c = &fit.calibration;
    let per_axis =
        |v: [f64; 3], k: f64| format!("{:+.3} {:+.3} {:+.3}", v[0] * k, v[1] * k, v[2] * k);
    let diag = |m: [[f64; 3]; 3]| per_axis([m[0][0] - 1.0, m[1][1] - 1.0, m[2][2] - 1.0], 100.0);
    let cross = |m: [[f64; 3]; 3]| {
        let mut max = 0.0f64;
        for (r, row) in m.iter().enumerate() {
            for (col, v) in row.iter().enumerate() {
                if r != col {
                    max = max.max(v.abs());
                }
            }
        }
        max * 100.0
    };
    println!(
        "accelerometer: offset {} mg, scale correction {} %, cross-axis up to {:.2} %; residual {:.2} mg",
        per_axis(c.accel.offset, 1000.0 / glovetwin::glove::G),
        diag(c.accel.matrix),
        cross(c.accel.matrix),
        fit.accel_residual_mg
    );
    if fit.gyro_matrix_fitted {
        println!(
            "gyro: offset {} °/s, scale correction {} %, cross-axis up to {:.2} %; gravity across {} turns {:.3}° → {:.3}°",
            per_axis(c.gyro.offset, 180.0 / std::f64::consts::PI),
            diag(c.gyro.matrix),
            cross(c.gyro.matrix),
            fit.turns,
            fit.turn_error_before_deg,
            fit.turn_error_after_deg
        );
    } else {
        println!(
            "gyro: offset {} °/s; scale and cross-axis not fitted (the glove has no gyro on every axis)",
            per_axis(c.gyro.offset, 180.0 / std::f64::consts::PI)
        );
    }
}
