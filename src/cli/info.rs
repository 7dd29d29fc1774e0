//! `glovetwin info`: a short summary of a recording — duration, robot, input, outcome, and
//! every topic with its message count, schema and encodings.

use glovetwin::analysis;
use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use glovetwin::analysis::RecordingSummary;
use glovetwin::record::{self, TopicInfo};
use glovetwin::session::MeshSource;

/// `glovetwin info` options.
#[derive(Args)]
pub struct InfoArgs {
    file: PathBuf,
    #[arg(long)]
    json: bool,
}

/// The summary plus what the file holds, as `--json` prints it.
#[derive(Serialize)]
struct Info<'a> {
    file: String,
    #[serde(flatten)]
    summary: RecordingSummary,
    /// Per topic: schema, schema and message encodings, count, first and last log time (ns).
    topic_list: &'a BTreeMap<String, TopicInfo>,
    attachments: Vec<&'a str>,
    /// Where a replay takes the robot's meshes from: `original files`, `attachments` (the
    /// originals are gone), or why the robot does not load.
    meshes: String,
    /// What was left out as damaged: byte offset and length, record kind, chunk time span.
    damage: &'a [record::Damage],
}

/// Prints the summary.
pub fn run(args: InfoArgs) -> Result<()> {
    let rec = record::read(&args.file)?;
    let info = Info {
        file: args.file.display().to_string(),
        summary: analysis::summarise(&rec)?,
        topic_list: &rec.topics,
        attachments: rec.attachments.iter().map(|a| a.0.as_str()).collect(),
        meshes: match analysis::recorded_mesh_source(&rec) {
            Ok(MeshSource::OriginalFiles) => "original files".into(),
            Ok(MeshSource::Attachments) => {
                "attachments (the original files are gone: replays use the recording's copies)"
                    .into()
            }
            Err(e) => format!("the robot does not load: {e}"),
        },
        damage: &rec.damage,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    let s = &info.summary;
    println!("{}", info.file);
    println!("  duration   {:.2} s", s.duration);
    println!("  robot      {}", s.robot);
    println!("  input      {}", s.input);
    if info.damage.is_empty() {
        if let Some(t) = &s.truncated {
            println!("  truncated  yes: {t}");
        }
    } else {
        println!("  damaged    {} regions left out:", info.damage.len());
        info.damage.iter().for_each(|d| println!("    {d}"));
    }
    let grasp = if s.grasp_success { "success" } else { "none" };
    println!(
        "  outcome    grasp {grasp}, {} events, {} drops",
        s.events, s.drops
    );
    println!("  topics");
    for (name, t) in info.topic_list {
        println!(
            "    {:<16} {:>7} msgs  {:<26} {}",
            name, t.count, t.schema, t.message_encoding
        );
    }
    println!("  attachments {}", info.attachments.join(", "));
    println!("  meshes     {}", info.meshes);
    Ok(())
}
