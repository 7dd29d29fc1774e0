//! `glovetwin eval`: scores recordings — grasp, tracking, smoothness, limits, glove stream —
//! many in parallel, with optional plots.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use glovetwin::analysis;
use glovetwin::record;

/// `glovetwin eval` options.
#[derive(Args)]
pub struct EvalArgs {
    /// Recordings (files or directories of .mcap files).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    #[arg(long)]
    json: bool,
    /// Write PNG plots (hand vs tool trajectory, tracking error over time) per session here.
    #[arg(long)]
    plots: Option<PathBuf>,
}

/// Scores every recording named (directories: their `.mcap` files, sorted).
pub fn run(args: EvalArgs) -> Result<()> {
    let files = recordings(&args.files)?;
    let scores = analysis::score_files(&files);
    let agg = analysis::aggregate_scores(&scores);
    if let Some(dir) = &args.plots {
        for file in &files {
            let drawn = record::read(file)
                .map_err(anyhow::Error::from)
                .and_then(|rec| Ok(analysis::plot_session(&rec, dir)?));
            match drawn {
                Ok(paths) => paths
                    .iter()
                    .for_each(|p| eprintln!("wrote {}", p.display())),
                Err(e) => eprintln!("warning: no plots for {}: {e:#}", file.display()),
            }
        }
    }
    if args.json {
        let sessions = scores
            .iter()
            .map(|s| match s {
                Ok(s) => serde_json::to_value(s),
                Err(e) => Ok(serde_json::json!({ "error": e.to_string() })),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let out = serde_json::json!({ "sessions": sessions, "aggregate": agg });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", analysis::scores_markdown(&scores, &agg));
    }
    Ok(())
}

fn recordings(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        if !path.is_dir() {
            files.push(path.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("cannot list {}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        found.sort();
        files.extend(found);
    }
    Ok(files)
}
