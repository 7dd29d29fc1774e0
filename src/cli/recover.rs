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
    #[command(flatten)]
    overwrite: super::common::Overwrite,
}

/// Copies everything readable of `input` into `output`.
pub fn run(args: RecoverArgs) -> Result<()> {
    glovetwin::files::ensure_not_input(&args.output, &[&args.input])?;
    args.overwrite.check([args.output.as_path()])?;
    let rec = record::recover(&args.input, &args.output)?;
    let n = rec.messages.len();
    let out = args.output.display();
    match &rec.truncated {
        Some(_) if !rec.damage.is_empty() => {
            println!(
                "recovered {n} messages ({:.2} s) into {out}; left out as damaged:",
                rec.duration()
            );
            rec.damage.iter().for_each(|d| println!("  {d}"));
            println!("(noted in the copy's recovery_reason metadata)");
        }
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
