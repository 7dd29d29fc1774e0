//! The `glovetwin` binary: parses the command line and dispatches to [`cli`]; the work is
//! done by the library.

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    cli::quiet_broken_pipes();
    cli::quiet_display_probe();
    let args = cli::Cli::parse();
    cli::init_logging(&args.log);
    cli::finish(cli::dispatch(args.command))
}
