//! `glovetwin demo`: a synthetic glove's hand (or the script itself) reaches, grasps and lifts
//! the ball; exit 0 when the grasp succeeds.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;

use glovetwin::analysis::frames;
use glovetwin::estimate::{EstimatorKind, calibrate};
use glovetwin::glove::SensorCalibration;
use glovetwin::glove::synthetic::SyntheticOptions;
use glovetwin::record;
use glovetwin::session::{GloveSettings, SessionInput, SessionOptions, SessionReport};
use glovetwin::teleop::{Prediction, TeleopMode, TremorFilter};
use glovetwin::world;

use super::common::{self, RobotArgs, named, parse_xy};
use super::render_args::{RenderArgs, print_frames};

/// `glovetwin demo` options.
#[derive(Args)]
pub struct DemoArgs {
    /// Randomise the ball's place within the reachable part of the table.
    #[arg(long)]
    seed: Option<u64>,
    /// Ball place on the table, `X,Y` in metres (world frame).
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true, conflicts_with = "seed")]
    ball: Option<[f64; 2]>,
    #[command(flatten)]
    robot: RobotArgs,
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
    #[arg(long, allow_negative_numbers = true, default_value_t = 100.0)]
    control_hz: f64,
    /// Drive the arm straight from the scenario's tool targets, without the glove.
    #[arg(long)]
    direct: bool,
    /// Estimator turning the glove's readings into a hand pose.
    #[arg(long, default_value = "full", value_parser = named::<EstimatorKind>(EstimatorKind::NAMES))]
    estimator: EstimatorKind,
    /// Sensor profile of the synthetic glove (seed2010, imu6, imu6-datasheet): by default a
    /// glove with a datasheet part's errors, which calibrates itself first (see
    /// --uncalibrated).
    #[arg(long, default_value = "imu6-datasheet")]
    profile: String,
    /// The glove's calibration (`glove calibrate --out`) instead of the one the synthetic
    /// glove fits by performing the six-face procedure before the session.
    #[arg(long, conflicts_with = "uncalibrated")]
    calibration: Option<PathBuf>,
    /// Use the glove's readings as the profile converts them, without its own calibration.
    #[arg(long)]
    uncalibrated: bool,
    /// Seed of the glove's sensor noise (default: --seed, or 0).
    #[arg(long)]
    noise_seed: Option<u64>,
    /// A noise-free glove (quantisation only).
    #[arg(long)]
    no_noise: bool,
    /// Translation scale of the teleop mapping (tool displacement per hand displacement).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    scale: f64,
    /// How the hand drives the tool: `position` (the hand performs the scenario's motion) or
    /// `rate` (a user who steers by tilting, watching where the tool goes, through the
    /// scenario's places).
    #[arg(long, default_value = "position", value_parser = TeleopMode::parse)]
    mode: TeleopMode,
    /// Position mode: a user who watches the tool and corrects (a primary movement, then
    /// corrective sub-movements) instead of a hand that performs the scenario blind.
    #[arg(long)]
    closed_loop: bool,
    /// Extrapolate the hand ahead by its velocity: `off`, `auto` (the smoothing's lag plus the
    /// estimate's measured age each tick) or a lead in seconds (0 to 0.2). Position only.
    #[arg(long, default_value = "off", value_parser = Prediction::parse)]
    predict: Prediction,
    /// The synthetic hand's tremor from the end of its rest on: `none`, `essential`
    /// (8 ± 1.5 Hz, 1 cm, 3°) or `parkinsonian` (5 ± 0.8 Hz, 1.5 cm, 4°).
    #[arg(long, value_enum, default_value_t = common::TremorKind::None)]
    tremor: common::TremorKind,
    /// Cancel a 4–12 Hz tremor from the hand's pose before the mapping.
    #[arg(long)]
    tremor_filter: bool,
    /// Other balls beside the ball (0 to 8), alternately left and right of it along its arc
    /// around the base, 12 cm apart: objects the hand might head for instead.
    #[arg(long, default_value_t = 0)]
    other_balls: usize,
    /// Grasp assist: how strongly the target is drawn toward the object the hand heads for,
    /// from 0 (off) to 1 (at the object when the goal is certain and near).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    assist: f64,
    /// An imprecise hand: where it aims off the script's places, `X,Y` in metres (world axes).
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true, conflicts_with = "aim_scatter")]
    aim: Option<[f64; 2]>,
    /// An imprecise hand whose aim is off by a normal draw of this spread (m, each axis),
    /// seeded by --noise-seed (or --seed).
    #[arg(long, allow_negative_numbers = true)]
    aim_scatter: Option<f64>,
    #[command(flatten)]
    hand: common::HandLimitArgs,
    /// Follow the hand's estimate through its rests too, playing out what the estimator
    /// corrects there (by default the target holds at a rest and re-anchors after it).
    #[arg(long)]
    no_hold_at_rest: bool,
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
    #[arg(long, allow_negative_numbers = true)]
    pace: Option<f64>,
    /// Add the rendered frames (at --fps, --size) to the session's recording on /camera/image.
    #[arg(long, conflicts_with = "no_record")]
    images: bool,
    #[command(flatten)]
    render: RenderArgs,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

/// Runs the demo; exit 0 on a successful grasp (or a reach-only session of a robot without a
/// gripper) in a sane world, 1 otherwise.
pub fn run(args: DemoArgs) -> Result<ExitCode> {
    // Outputs first: an existing file is not replaced without --force, and nothing runs.
    args.overwrite.check(
        args.record
            .as_deref()
            .into_iter()
            .chain(args.render.files()),
    )?;
    let robot = args.robot.load()?;
    let scenario = common::load_scenario(args.scenario.as_deref())?;
    let scenario = if args.no_close {
        scenario.never_closing()
    } else {
        scenario
    };
    let mut options = SessionOptions {
        control_hz: args.control_hz,
        scene: common::load_scene(args.scene.as_deref())?,
        pace: args.pace,
        stop: Some(common::stop_flag()),
        ..SessionOptions::default()
    };
    place_ball(&args, &robot, &scenario, &mut options.scene)?;
    if args.other_balls > world::MAX_OTHER_BALLS {
        bail!(
            "--other-balls {}: at most {}",
            args.other_balls,
            world::MAX_OTHER_BALLS
        );
    }
    options
        .scene
        .other_balls
        .extend(world::balls_beside(&options.scene, args.other_balls));
    let input = if args.direct {
        SessionInput::Scripted(scenario)
    } else {
        let profile = common::profile(&args.profile)?;
        let scale = common::positive(args.scale, "--scale", "")?;
        let seed = args.noise_seed.or(args.seed).unwrap_or(0);
        let mut glove = GloveSettings::new(profile, args.estimator, seed);
        glove.noise = !args.no_noise;
        glove.calibration = glove_calibration(&args, &glove)?;
        glove.mapping.translation_scale = scale;
        glove.mapping.predict = args.predict;
        glove.mapping.mode = args.mode;
        glove.closed_loop = args.closed_loop;
        glove.mapping.hold_at_rest = !args.no_hold_at_rest;
        glove.tremor = args.tremor.tremor();
        if args.tremor_filter {
            glove.mapping.tremor_filter = TremorFilter::TREMOR_BAND;
        }
        glove.mapping.assist.authority = args.assist;
        glove.aim = match (args.aim, args.aim_scatter) {
            (Some(aim), _) => aim,
            (None, Some(spread)) => {
                let spread = common::positive(spread, "--aim-scatter", " (m)")?;
                glovetwin::glove::synthetic::aim_error(spread, seed)
            }
            (None, None) => [0.0; 2],
        };
        glove.limits = args.hand.limits()?;
        SessionInput::SyntheticGlove { scenario, glove }
    };
    // Rendering works from the recording: without one, record to a temporary file.
    let render = args.render.wanted() || args.images;
    let scratch = if args.no_record && render {
        Some(tempfile::Builder::new().suffix(".mcap").tempfile()?)
    } else {
        None
    };
    options.record = match &scratch {
        Some(tmp) => Some(tmp.path().to_path_buf()),
        None => common::recording_path(args.record.as_deref(), args.no_record, "demo"),
    };
    options.note("command_line", common::command_line());
    if let Some(seed) = args.seed {
        options.note("ball_seed", seed.to_string());
    }
    let report = glovetwin::session::run(robot, &options, input)?;
    if report.interrupted {
        eprintln!(
            "interrupted at {:.2} s; the recording is complete up to there",
            report.sim_time
        );
    }
    common::print_outcome(&report, args.json, print_report)?;
    if render {
        let Some(path) = &options.record else {
            bail!("rendering needs the session's recording");
        };
        let rec = record::read(path)?;
        let into = args.images.then(|| path.clone());
        let r = frames::render_recording(&rec, &args.render.options(into))?;
        print_frames(&r);
    }
    Ok(
        // A ball lifted and held, then dropped on the floor, is not a demo that worked.
        if ((report.grasp.success && report.grasp.drops == 0) || report.reach_only)
            && report.world_sane
        {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        },
    )
}

/// The calibration the demo's glove applies: `--calibration`, none with `--uncalibrated`, else
/// the one the synthetic glove fits from its own six-face procedure (same seed, same glove).
fn glove_calibration(args: &DemoArgs, glove: &GloveSettings) -> Result<Option<SensorCalibration>> {
    if args.uncalibrated {
        return Ok(None);
    }
    if let Some(path) = &args.calibration {
        return common::calibration(Some(path), &glove.profile);
    }
    let options = SyntheticOptions {
        seed: glove.noise_seed,
        noise: glove.noise,
        quantise: true,
    };
    let fit = calibrate::fit_synthetic(&glove.profile, options)
        .context("the synthetic glove's six-face calibration")?;
    Ok(Some(fit.calibration))
}

fn print_report(r: &SessionReport) {
    let g = &r.grasp;
    println!("glovetwin demo: {} on {}", r.scenario, r.robot);
    let [x, y, z] = r.ball_start;
    println!("  ball start     ({x:.3}, {y:.3}, {z:.3}) m");
    let [x, y, z] = r.ball_end;
    println!("  ball end       ({x:.3}, {y:.3}, {z:.3}) m");
    for e in &g.events {
        println!(
            "  {:>7.3} s  {:<9} lift {:+.3} m",
            e.t,
            format!("{:?}", e.kind).to_lowercase(),
            e.lift
        );
    }
    if r.reach_only {
        println!("  grasp          none: reach-only (the robot has no gripper)");
    } else {
        let verdict = match (g.success, g.drops) {
            (true, 0) => "yes".to_string(),
            (true, n) => format!("held, then DROPPED ({n}×): the demo fails"),
            (false, _) => "NO".to_string(),
        };
        println!("  grasp success  {verdict}");
    }
    println!("  lift height    {:.3} m (max, while grasped)", g.max_lift);
    println!("  hold time      {:.2} s (longest)", g.max_hold);
    println!("  drops          {}", g.drops);
    if let Some(f) = r.grip_force {
        println!(
            "  grip           {f:.1} N per finger (mean, gripper closed on the ball); slip in the fingers up to {:.1} mm",
            r.max_slip * 1e3
        );
    }
    if r.max_mimic_error > 0.0 {
        println!(
            "  mimic joints   up to {:.2} mm (or mrad) off their rule while gripping",
            r.max_mimic_error * 1e3
        );
    }
    println!(
        "  IK             {} of {} ticks unreachable, closest-pose error up to {:.1} mm; tracking error up to {:.1} mm",
        r.ik_unreachable_ticks,
        r.control_ticks,
        r.max_ik_position_error * 1e3,
        r.max_tracking_error * 1e3
    );
    if let Some(gl) = &r.glove {
        println!(
            "  glove          {} profile{}, {} estimator, {} samples",
            gl.profile,
            if gl.calibrated { " (calibrated)" } else { "" },
            gl.estimator,
            gl.samples
        );
        println!(
            "  hand tracking  position RMS {:.1} mm (max {:.1}), orientation RMS {:.2}° (max {:.2}°)",
            gl.hand_position_rms * 1e3,
            gl.hand_position_max * 1e3,
            gl.hand_orientation_rms_deg,
            gl.hand_orientation_max_deg
        );
        if let (Some(rms), Some(max)) = (gl.target_error_rms, gl.target_error_max) {
            println!(
                "  tool target    {:.1} mm RMS from the scripted target (max {:.1}); {} ticks clamped to the workspace",
                rms * 1e3,
                max * 1e3,
                gl.clamped_ticks
            );
        }
    }
    let world = if r.world_sane {
        "stable (all bodies finite and bounded)"
    } else {
        "UNSTABLE"
    };
    println!("  world          {world}");
    println!(
        "  sim time       {:.2} s at {} Hz physics / {} Hz control ({} steps)",
        r.sim_time, r.physics_hz, r.control_hz, r.physics_steps
    );
    println!("  wall time      {:.3} s", r.wall_time);
    println!("  real-time      {:.1}x", r.real_time_factor);
}

/// Where the ball starts: `--ball`, or drawn by `--seed` from the placement (the scene's, or
/// the robot's reach); with neither and the default scene, the default place when the robot
/// can perform the scenario there, else the middle of its reach straight ahead.
fn place_ball(
    args: &DemoArgs,
    robot: &glovetwin::robot::Robot,
    scenario: &glovetwin::scenario::Scenario,
    scene: &mut glovetwin::world::SceneConfig,
) -> Result<()> {
    if let Some(xy) = args.ball {
        scene.ball.position = xy;
        return Ok(());
    }
    if args.seed.is_none() && args.scene.is_some() {
        return Ok(());
    }
    let p = world::placement_for(robot, scene, scenario)?;
    if let Some(seed) = args.seed {
        scene.ball.position = world::random_ball_place(scene, &p, seed);
    } else if !world::is_valid_place(scene, &p, scene.ball.position) {
        let r = 0.5 * (p.min_radius + p.max_radius);
        scene.ball.position = [scene.base_xyz[0] + r, scene.base_xyz[1]];
        eprintln!(
            "the ball starts at ({:.2}, {:.2}), the middle of {}'s reach over the table \
             ({:.2}-{:.2} m from its base; --ball X,Y or --seed N to choose)",
            scene.ball.position[0],
            scene.ball.position[1],
            robot.model().name,
            p.min_radius,
            p.max_radius
        );
    }
    Ok(())
}
