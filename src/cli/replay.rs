//! `glovetwin replay`: a recording's states, a re-run from its raw glove input (`--resim`),
//! or its frames rendered.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use glovetwin::analysis::{self, frames};
use glovetwin::estimate::EstimatorKind;
use glovetwin::record;

use super::common::{Overwrite, named, parse_param};
use super::render_args::{RenderArgs, print_frames};

/// `glovetwin replay` options.
#[derive(Args)]
pub struct ReplayArgs {
    file: PathBuf,
    /// Re-run the session from its recorded raw glove input through the current pipeline.
    #[arg(long)]
    resim: bool,
    /// With --resim: another estimator than the recorded one.
    #[arg(long, value_parser = named::<EstimatorKind>(EstimatorKind::NAMES))]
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
    #[command(flatten)]
    overwrite: Overwrite,
}

/// Replays, re-simulates or renders; a re-run that differs from the recording exits 1.
pub fn run(args: ReplayArgs) -> Result<ExitCode> {
    // Outputs first: nothing is read (or computed) for an output that would destroy the input.
    for out in [&args.images_into, &args.out].into_iter().flatten() {
        glovetwin::files::ensure_not_input(out, &[&args.file])?;
    }
    let outputs = [&args.images_into, &args.out].into_iter().flatten();
    args.overwrite
        .check(outputs.map(PathBuf::as_path).chain(args.render.files()))?;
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
        for line in analysis::playback(&rec)? {
            println!("{line}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    let outcome = analysis::resim(&rec, args.estimator, &args.params, args.out.as_deref())?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&outcome)?);
    } else {
        println!("{}", resim_line(&args.file, &outcome));
    }
    Ok(if outcome.identical() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// What `replay --resim` prints: the counts, and where the re-run is not bit for bit the same,
/// by how much each quantity differs at most.
fn resim_line(file: &std::path::Path, outcome: &analysis::ResimOutcome) -> String {
    let grasp = if outcome.report.grasp.success {
        "success"
    } else {
        "none"
    };
    let head = format!(
        "resim of {}: grasp {grasp}; {} joint states compared, {} differ",
        file.display(),
        outcome.compared,
        outcome.differing,
    );
    if outcome.identical() {
        return format!("{head}; grasp events the same: identical, bit for bit");
    }
    let d = &outcome.differences;
    let events = if d.same_event_kinds {
        format!("{} grasp events of the same kinds", d.events[0])
    } else {
        format!(
            "grasp events DIFFERENT ({} recorded, {} re-run)",
            d.events[0], d.events[1]
        )
    };
    format!(
        "{head}; {events}; largest differences: joint position {:.3e}, joint velocity {:.3e}, \
         ball position {:.3e} m, event time {:.3e} s, states missing {}: NOT identical",
        d.joint_position, d.joint_velocity, d.ball_position, d.event_time, d.missing_states
    )
}
