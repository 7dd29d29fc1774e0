//! `glovetwin recover`: a truncated or damaged recording rewritten as a well-formed file.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use glovetwin::record;

/// `glovetwin recover` options.
#[derive(Args)]
pub struct RecoverArgs {
    input: PathBuf,
    output: PathBuf,
}

/// Copies everything readable of `input` into `output`.
pub fn run(args: RecoverArgs) -> Result<()> {
    let rec = record::recover(&args.input, &args.output)?;
    let n = rec.messages.len();
    let out = args.output.display();
    match &rec.truncated {
        Some(why) => println!(
            "recovered {n} messages ({:.2} s) into {out}; the input stopped early: {why}",
            rec.duration()
        ),
        None => println!(
            "copied {n} messages ({:.2} s) into {out}; the input was complete",
            rec.duration()
        ),
    }
    Ok(())
}
