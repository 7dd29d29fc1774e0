//! `glovetwin campaign plan|run|report`: a spec expanded into a manifest of trials, a shard of
//! it run over the machine's cores, and the results aggregated.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use glovetwin::campaign::{self, CampaignSpec, Shard, read_manifest};
use glovetwin::files;

use super::common;

/// Campaign tools.
#[derive(Subcommand)]
pub enum CampaignCommand {
    /// Expand a spec (TOML) into a manifest of trials (JSON lines).
    Plan(PlanArgs),
    /// Run one shard of a manifest, in parallel, one result line per trial; a rerun skips the
    /// trials already done.
    Run(RunArgs),
    /// Aggregate results: success with 95 % intervals, per parameter, the range each holds
    /// over, flips against a baseline; Markdown or JSON, and PNG plots.
    Report(ReportArgs),
}

/// `glovetwin campaign plan` options.
#[derive(Args)]
pub struct PlanArgs {
    /// The campaign spec.
    spec: PathBuf,
    /// The manifest to write.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

/// `glovetwin campaign run` options.
#[derive(Args)]
pub struct RunArgs {
    /// The manifest.
    manifest: PathBuf,
    /// This run's shard, `I/N` (default: all of it; or the index from JOB_COMPLETION_INDEX or
    /// SLURM_ARRAY_TASK_ID with `--shards N`).
    #[arg(long, conflicts_with = "shards")]
    shard: Option<String>,
    /// How many shards, the index from the environment (a Kubernetes Indexed Job's
    /// JOB_COMPLETION_INDEX, a Slurm array's SLURM_ARRAY_TASK_ID).
    #[arg(long)]
    shards: Option<usize>,
    /// The results directory (one `results-I-of-N.jsonl` per shard).
    #[arg(long)]
    out: PathBuf,
    /// Trials at once (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress on standard error.
    #[arg(long)]
    quiet: bool,
    /// Print the run's summary as JSON.
    #[arg(long)]
    json: bool,
}

/// `glovetwin campaign report` options.
#[derive(Args)]
pub struct ReportArgs {
    /// Result files or directories.
    #[arg(required = true)]
    results: Vec<PathBuf>,
    /// Results of a baseline (e.g. before a code change): list the outcomes that flip.
    #[arg(long)]
    against: Vec<PathBuf>,
    /// Write the Markdown report here (default: print it).
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Write PNG plots of success against each numeric parameter into this directory.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overwrite: common::Overwrite,
}

/// Runs a campaign subcommand.
pub fn run(command: CampaignCommand) -> Result<ExitCode> {
    match command {
        CampaignCommand::Plan(args) => plan(args).map(|()| ExitCode::SUCCESS),
        CampaignCommand::Run(args) => run_shard(args),
        CampaignCommand::Report(args) => report(args).map(|()| ExitCode::SUCCESS),
    }
}

fn plan(args: PlanArgs) -> Result<()> {
    files::ensure_not_input(&args.out, &[&args.spec])?;
    args.overwrite.check([args.out.as_path()])?;
    let text = common::read_toml(&args.spec)?;
    let spec = CampaignSpec::from_toml(&text, &args.spec.display().to_string())?;
    let dir = args
        .spec
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let trials = campaign::plan(&spec, dir)?;
    files::write_atomic(&args.out, |w| {
        for t in &trials {
            serde_json::to_writer(&mut *w, t)?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })?;
    eprintln!(
        "campaign '{}': {} trials -> {}",
        spec.name,
        trials.len(),
        args.out.display()
    );
    Ok(())
}

/// The shard: `--shard I/N`, or `--shards N` with the index from the environment.
fn shard_of(args: &RunArgs) -> Result<Shard> {
    if let Some(text) = &args.shard {
        return Ok(Shard::parse(text)?);
    }
    let Some(count) = args.shards else {
        return Ok(Shard::ALL);
    };
    let (var, value) = ["JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"]
        .iter()
        .find_map(|v| std::env::var(v).ok().map(|x| (*v, x)))
        .context("--shards needs the shard index in JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID")?;
    let index: usize = value
        .trim()
        .parse()
        .with_context(|| format!("{var}='{value}' is not a shard index"))?;
    Shard::new(index, count).with_context(|| format!("{var}={index} is not below --shards {count}"))
}

fn run_shard(args: RunArgs) -> Result<ExitCode> {
    let shard = shard_of(&args)?;
    if args.out.is_file() {
        bail!(
            "--out {} is a file: give a results directory",
            args.out.display()
        );
    }
    let trials = read_manifest(&args.manifest)?;
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let stop = common::stop_flag();
    let finished = AtomicUsize::new(0);
    let quiet = args.quiet;
    let progress = |r: &campaign::TrialResult| {
        let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
        if !quiet {
            eprintln!(
                "trial {} {} ({n} done, {:.2} s)",
                r.id,
                match (&r.error, r.success) {
                    (Some(e), _) => format!("ERROR {e}"),
                    (None, true) => "grasped".into(),
                    (None, false) => "failed".into(),
                },
                r.wall_time
            );
        }
    };
    let summary = campaign::run_shard(&trials, shard, &args.out, jobs, &stop, &progress)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "shard {}/{}: {} trials, {} already done, {} run ({} grasped, {} errors){} -> {}",
            shard.index,
            shard.count,
            summary.in_shard,
            summary.already_done,
            summary.ran,
            summary.succeeded,
            summary.errors,
            if summary.interrupted {
                ", interrupted"
            } else {
                ""
            },
            summary.results.display()
        );
    }
    Ok(if summary.interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

fn report(args: ReportArgs) -> Result<()> {
    let inputs: Vec<&std::path::Path> = args
        .results
        .iter()
        .chain(&args.against)
        .map(PathBuf::as_path)
        .collect();
    if let Some(md) = &args.markdown {
        files::ensure_not_input(md, &inputs)?;
        args.overwrite.check([md.as_path()])?;
    }
    let (results, skipped) = campaign::read_results(&args.results)?;
    if results.is_empty() {
        bail!("no results in {:?}", args.results);
    }
    let baseline = if args.against.is_empty() {
        None
    } else {
        Some(campaign::read_results(&args.against)?.0)
    };
    let r = campaign::report(&results, skipped, baseline.as_deref());
    if let Some(dir) = &args.plots {
        for f in r.write_plots(dir)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let md = r.to_markdown();
    if let Some(path) = &args.markdown {
        files::write_atomic(path, |w| w.write_all(md.as_bytes()))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else if args.markdown.is_none() {
        print!("{md}");
    }
    Ok(())
}
