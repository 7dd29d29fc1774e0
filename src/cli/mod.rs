//! The command line: one file per subcommand (or group), the set-up they share in
//! [`common`]. Each subcommand parses its own options, calls the library, and prints.

mod calibrate;
mod campaign;
mod common;
mod demo;
mod emulate;
mod eval;
mod export;
mod glove;
mod info;
mod ports;
mod recover;
mod render_args;
mod replay;
mod robot;
mod synthesize;
mod teleop;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The `glovetwin` command line.
#[derive(Parser)]
#[command(
    name = "glovetwin",
    version,
    about = "Digital twin of a glove-driven assistive robot arm"
)]
pub struct Cli {
    /// Log filter, e.g. `info` or `glovetwin=debug` (also RUST_LOG).
    #[arg(long, global = true, default_value = "warn")]
    pub log: String,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Scripted reach, grasp and lift of a ball; exit 0 when the grasp succeeds without a drop.
    Demo(Box<demo::DemoArgs>),
    /// Robot description tools.
    #[command(subcommand)]
    Robot(robot::RobotCommand),
    /// Glove tools: estimator accuracy, offline estimation of logged streams, an emulator.
    #[command(subcommand)]
    Glove(glove::GloveCommand),
    /// A short summary of a recording: duration, topics, message counts, robot, outcome.
    Info(info::InfoArgs),
    /// Rewrite a truncated or damaged recording as a well-formed file, keeping all it can read.
    Recover(recover::RecoverArgs),
    /// Replay a recording: its recorded states, or (`--resim`) a re-run from its raw glove input.
    Replay(replay::ReplayArgs),
    /// Score recordings: grasp, tracking, smoothness, limits, glove stream; many in parallel.
    Eval(eval::EvalArgs),
    /// Live teleoperation: a glove on a serial port drives the arm in real time.
    Teleop(teleop::TeleopArgs),
    /// List serial ports (USB vendor/product ids and names where the OS gives them).
    Ports(ports::PortsArgs),
    /// Campaigns: many trials planned from a spec, run in shards anywhere, aggregated.
    #[command(subcommand)]
    Campaign(campaign::CampaignCommand),
    /// Export recordings to other tools' formats: a LeRobot v3.0 dataset.
    #[command(subcommand)]
    Export(export::ExportCommand),
}

/// Runs a parsed command: its exit status, or the error to report.
pub fn dispatch(command: Command) -> anyhow::Result<ExitCode> {
    let ok = |r: anyhow::Result<()>| r.map(|()| ExitCode::SUCCESS);
    match command {
        Command::Demo(args) => demo::run(*args),
        Command::Robot(command) => ok(robot::run(command)),
        Command::Glove(command) => glove::run(command),
        Command::Info(args) => ok(info::run(args)),
        Command::Recover(args) => ok(recover::run(args)),
        Command::Replay(args) => replay::run(args),
        Command::Eval(args) => ok(eval::run(args)),
        Command::Teleop(args) => teleop::run(args),
        Command::Ports(args) => ok(ports::run(args)),
        Command::Campaign(command) => campaign::run(command),
        Command::Export(command) => export::run(command),
    }
}

/// A closed standard output (`glovetwin info F --json | head -c 10`) ends the process quietly,
/// as it does any Unix tool, instead of a panic in `println!`: Rust ignores SIGPIPE by
/// default, which turns the reader's choice into an error on every later write.
pub fn quiet_broken_pipes() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread starts; SIG_DFL is the
    // platform's default action, which every other tool in a pipeline runs with.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Mesa's Vulkan device-select layer looks for a Wayland or X display to choose a default
/// GPU, and on a headless machine libwayland prints "error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment." before rendering goes on fine: a scary line on a run that
/// succeeds. glovetwin renders off-screen and ranks the adapters itself (`render::Gpu`), so
/// where there is no runtime directory (and so no display to find) the layer is turned off for
/// this process, unless the user steers it (`MESA_VK_DEVICE_SELECT`, `NODEVICE_SELECT`).
pub fn quiet_display_probe() {
    let runtime_dir =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    let steered = ["MESA_VK_DEVICE_SELECT", "NODEVICE_SELECT"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    if runtime_dir || steered {
        return;
    }
    // SAFETY: called first thing in `main`, before any thread starts, so nothing reads the
    // environment while it changes.
    unsafe {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// Logs to standard error, filtered by `RUST_LOG` or `--log`. Unless either names wgpu_hal,
/// its EGL messages are left out: on a machine without a GPU, Mesa's EGL fails to load a DRI
/// driver, says so as an ERROR, and then renders on llvmpipe all the same. A render that
/// really fails says why in its own error, listing every adapter tried.
pub fn init_logging(filter: &str) {
    use tracing_subscriber::EnvFilter;
    let from_env = std::env::var("RUST_LOG")
        .ok()
        .filter(|text| !text.trim().is_empty())
        .and_then(|text| Some((EnvFilter::try_new(&text).ok()?, text)));
    let (mut filter, chosen) =
        from_env.unwrap_or_else(|| (EnvFilter::new(filter), filter.to_string()));
    if !chosen.contains("wgpu_hal")
        && let Ok(quiet) = "wgpu_hal::gles::egl=off".parse()
    {
        filter = filter.add_directive(quiet);
    }
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}

/// The exit status for a command's result, with the error printed: its chain of causes, each
/// said once (a cause already quoted in the message above it is not repeated).
pub fn finish(result: anyhow::Result<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        // A closed pipe (`glovetwin glove estimate FILE | head`) is the reader's choice.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

fn error_chain(e: &anyhow::Error) -> String {
    let mut message = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if message.contains(&text) {
            continue;
        }
        if !message.is_empty() {
            message.push_str(": ");
        }
        message.push_str(&text);
    }
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_quoted_in_its_message_is_said_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file");
        let e = anyhow::Error::new(io).context("cannot read x.toml: No such file");
        assert_eq!(error_chain(&e), "cannot read x.toml: No such file");
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_chain(&e), "outer: inner");
    }
}
