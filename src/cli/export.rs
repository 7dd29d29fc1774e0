//! `glovetwin export`: recordings to other tools' formats (`export lerobot`).

use glovetwin::export;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Subcommand};

use glovetwin::export::LeRobotOptions;
use glovetwin::render::RenderSettings;

use super::common::parse_size;

/// `glovetwin export` subcommands.
#[derive(Subcommand)]
pub enum ExportCommand {
    /// A LeRobot v3.0 dataset: one episode per recording, parquet frames
    /// (observation.state: joint positions; action: joint targets; action.tool_target),
    /// metadata and statistics, one H.264 video per camera rendered off-screen.
    Lerobot(LerobotArgs),
}

/// `glovetwin export lerobot` options.
#[derive(Args)]
pub struct LerobotArgs {
    /// Recordings (MCAP), one episode each, in this order.
    #[arg(required = true)]
    recordings: Vec<PathBuf>,
    /// The dataset directory to create.
    #[arg(long)]
    out: PathBuf,
    /// Frames per second of the dataset (and its videos).
    #[arg(long, default_value_t = 30)]
    fps: u32,
    /// Cameras to render, one video each: three-quarter, front, side, top (repeatable or
    /// comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "three-quarter")]
    camera: Vec<String>,
    /// No videos: frames and metadata only (needs no ffmpeg and no renderer).
    #[arg(long, conflicts_with = "camera")]
    no_video: bool,
    /// Video frame size, WIDTHxHEIGHT (even numbers).
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    size: (u32, u32),
    /// The task text of every episode.
    #[arg(long, default_value = export::DEFAULT_TASK)]
    task: String,
    /// Replace the directory if it exists.
    #[arg(long)]
    force: bool,
    /// Print the export's report as JSON.
    #[arg(long)]
    json: bool,
}

/// Runs an export subcommand.
pub fn run(command: ExportCommand) -> Result<ExitCode> {
    match command {
        ExportCommand::Lerobot(args) => run_lerobot(args),
    }
}

fn run_lerobot(args: LerobotArgs) -> Result<ExitCode> {
    let options = LeRobotOptions {
        fps: args.fps,
        task: Some(args.task),
        cameras: if args.no_video { vec![] } else { args.camera },
        settings: RenderSettings {
            width: args.size.0,
            height: args.size.1,
            ..Default::default()
        },
        replace: args.force,
    };
    let report = export::export_lerobot(&args.recordings, &args.out, &options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}: {} episodes ({} held the ball), {} frames at {} fps, videos [{}]{}, {:.1} MB in {:.1} s",
            report.dir,
            report.episodes,
            report.grasped,
            report.frames,
            report.fps,
            report.videos.join(", "),
            report
                .adapter
                .as_ref()
                .map(|a| format!(" on {a}"))
                .unwrap_or_default(),
            report.bytes as f64 / 1e6,
            report.wall_s
        );
    }
    Ok(ExitCode::SUCCESS)
}
