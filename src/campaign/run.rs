//! Running one shard of a manifest: in parallel over the machine's cores, one JSON line per
//! finished trial, resumable, and safe to kill.
//!
//! Why a line per trial, synced: a node killed mid-campaign (a pre-empted Slurm job, a Ray
//! worker lost) keeps every result it wrote; the rerun reads them and runs only the rest. A
//! line cut by the kill does not parse and is skipped (and terminated, so the next result
//! starts on a line of its own). Results are matched by trial id, the first one read winning,
//! so a trial that two nodes both finished is counted once.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::OpenOptions;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::spec::MAX_TRIALS;
use super::trial::{Trial, TrialResult, run_trial};
use super::{CampaignError, ManifestProblem};

/// Longest manifest or result line read (bytes): a trial is ~400, a result ~800.
pub const MAX_LINE: usize = 64 * 1024;

/// The part of a manifest one run takes: the trials whose position `p` has `p % count ==
/// index`, so that shards interleave and each gets every kind of trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// How many shards there are.
    pub count: usize,
}

impl Shard {
    /// The whole manifest.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N`, with `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Self, CampaignError> {
        let bad = || CampaignError::Shard {
            given: text.to_string(),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Self::new(index, count).ok_or_else(bad)
    }

    /// Shard `index` of `count`, if `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// The shard's file name in a results directory.
    pub fn file_name(&self) -> String {
        format!("results-{}-of-{}.jsonl", self.index, self.count)
    }

    fn takes(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

/// Reads lines of at most [`MAX_LINE`] bytes: `Ok(None)` at the end, `Err` for a longer one.
fn read_line(reader: &mut impl BufRead, buf: &mut Vec<u8>) -> std::io::Result<Option<bool>> {
    buf.clear();
    let n = reader
        .by_ref()
        .take(MAX_LINE as u64 + 1)
        .read_until(b'\n', buf)?;
    if n == 0 {
        return Ok(None);
    }
    let whole = buf.last() == Some(&b'\n');
    if !whole && buf.len() > MAX_LINE {
        // Skip the rest of the overlong line.
        let mut rest = Vec::new();
        while reader
            .by_ref()
            .take(MAX_LINE as u64)
            .read_until(b'\n', &mut rest)?
            > 0
        {
            if rest.last() == Some(&b'\n') {
                break;
            }
            rest.clear();
        }
        return Ok(Some(false));
    }
    Ok(Some(true))
}

/// Reads a manifest (JSON lines of trials): ids unique, at most [`MAX_TRIALS`] trials.
pub fn read_manifest(path: &Path) -> Result<Vec<Trial>, CampaignError> {
    let file = std::fs::File::open(path).map_err(|e| CampaignError::io(path, e))?;
    let mut reader = BufReader::new(file);
    let (mut trials, mut ids, mut buf) = (Vec::new(), BTreeSet::new(), Vec::new());
    let mut line = 0;
    while let Some(fits) =
        read_line(&mut reader, &mut buf).map_err(|e| CampaignError::io(path, e))?
    {
        line += 1;
        let bad = |problem| CampaignError::Manifest {
            origin: format!("{}:{line}", path.display()),
            problem,
        };
        if !fits {
            return Err(bad(ManifestProblem::TooLong));
        }
        let text = String::from_utf8_lossy(&buf);
        if text.trim().is_empty() {
            continue;
        }
        let trial: Trial =
            serde_json::from_str(&text).map_err(|e| bad(ManifestProblem::NotATrial(e)))?;
        if !ids.insert(trial.id.clone()) {
            return Err(bad(ManifestProblem::DuplicateId { id: trial.id }));
        }
        if trials.len() == MAX_TRIALS {
            return Err(bad(ManifestProblem::TooManyTrials));
        }
        trials.push(trial);
    }
    Ok(trials)
}

/// Results read from files and directories (every `*.jsonl` in a directory), one per trial
/// id (the first read), with how many lines did not parse (cut by a kill, or not results).
pub fn read_results(paths: &[PathBuf]) -> Result<(Vec<TrialResult>, usize), CampaignError> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut in_dir: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| CampaignError::io(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "jsonl"))
                .collect();
            in_dir.sort();
            files.extend(in_dir);
        } else {
            files.push(p.clone());
        }
    }
    let (mut by_id, mut skipped, mut buf) = (BTreeMap::new(), 0, Vec::new());
    for f in &files {
        let file = std::fs::File::open(f).map_err(|e| CampaignError::io(f, e))?;
        let mut reader = BufReader::new(file);
        while let Some(fits) =
            read_line(&mut reader, &mut buf).map_err(|e| CampaignError::io(f, e))?
        {
            let text = String::from_utf8_lossy(&buf);
            if text.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<TrialResult>(&text) {
                Ok(r) if fits => {
                    by_id.entry(r.id.clone()).or_insert(r);
                }
                _ => skipped += 1,
            }
        }
    }
    Ok((by_id.into_values().collect(), skipped))
}

/// What a shard's run did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Trials in this shard.
    pub in_shard: usize,
    /// Of those, already in the results directory (skipped).
    pub already_done: usize,
    /// Run now.
    pub ran: usize,
    /// Of those run now, successful.
    pub succeeded: usize,
    /// Of those run now, stopped by an error (named in their results).
    pub errors: usize,
    /// Stopped before running them all (Ctrl-C).
    pub interrupted: bool,
    /// The file the results went to.
    pub results: PathBuf,
}

/// The results file of `shard` in `out`, opened for appending, its last line terminated.
fn open_results(out: &Path, shard: Shard) -> Result<(std::fs::File, PathBuf), CampaignError> {
    std::fs::create_dir_all(out).map_err(|e| CampaignError::io(out, e))?;
    let path = out.join(shard.file_name());
    let mut file = OpenOptions::new()
        .create(true)
        .append(true)
        .read(true)
        .open(&path)
        .map_err(|e| CampaignError::io(&path, e))?;
    let len = file
        .metadata()
        .map_err(|e| CampaignError::io(&path, e))?
        .len();
    if len > 0 {
        let mut last = [0u8];
        file.seek(SeekFrom::End(-1))
            .and_then(|_| file.read_exact(&mut last))
            .map_err(|e| CampaignError::io(&path, e))?;
        if last[0] != b'\n' {
            // A line cut by a kill: end it, so it is skipped and the next result is whole.
            file.write_all(b"\n")
                .map_err(|e| CampaignError::io(&path, e))?;
        }
    }
    Ok((file, path))
}

/// Runs `shard` of `trials` on `jobs` threads, appending each result to its shard's file in
/// `out` as it finishes, skipping trials whose results `out` already holds; `stop` ends it
/// between trials, `done` hears of each result.
pub fn run_shard(
    trials: &[Trial],
    shard: Shard,
    out: &Path,
    jobs: usize,
    stop: &AtomicBool,
    done: &(dyn Fn(&TrialResult) + Sync),
) -> Result<RunSummary, CampaignError> {
    let (file, path) = open_results(out, shard)?;
    let (finished, _) = read_results(&[out.to_path_buf()])?;
    let finished: BTreeSet<String> = finished.into_iter().map(|r| r.id).collect();
    let mine: Vec<&Trial> = trials
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.takes(*i))
        .map(|(_, t)| t)
        .collect();
    let todo: Vec<&Trial> = mine
        .iter()
        .copied()
        .filter(|t| !finished.contains(&t.id))
        .collect();
    let file = Mutex::new(file);
    let failure: Mutex<Option<CampaignError>> = Mutex::new(None);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()?;
    let results: Vec<TrialResult> = pool.install(|| {
        todo.par_iter()
            .filter_map(|t| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let r = run_trial(t);
                let mut line = serde_json::to_string(&r).ok()?;
                line.push('\n');
                let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
                if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.sync_data()) {
                    failure
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .get_or_insert(CampaignError::io(&path, e));
                    stop.store(true, Ordering::Relaxed);
                    return None;
                }
                drop(f);
                done(&r);
                Some(r)
            })
            .collect()
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    Ok(RunSummary {
        in_shard: mine.len(),
        already_done: mine.len() - todo.len(),
        ran: results.len(),
        succeeded: results.iter().filter(|r| r.success).count(),
        errors: results.iter().filter(|r| r.error.is_some()).count(),
        interrupted: results.len() < todo.len(),
        results: path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::trial::{DEFAULT_ROBOT, TrialInput};

    fn trial(id: &str) -> Trial {
        Trial::new(id, DEFAULT_ROBOT, TrialInput::Direct)
    }

    #[test]
    fn shards_parse_and_interleave() {
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
        for bad in ["3/3", "1", "a/2", "-1/2", "0/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let s = Shard::parse("1/3").unwrap();
        let taken: Vec<usize> = (0..9).filter(|&p| s.takes(p)).collect();
        assert_eq!(taken, [1, 4, 7]);
    }

    #[test]
    fn a_cut_line_is_skipped_and_ended_and_results_count_once() {
        let dir = tempfile::tempdir().unwrap();
        let r = run_trial(&trial("a"));
        let line = serde_json::to_string(&r).unwrap();
        let path = dir.path().join(Shard::ALL.file_name());
        // A whole result, the same again (another node finished it too), then a cut one.
        std::fs::write(
            &path,
            format!("{line}\n{line}\n{}", &line[..line.len() / 2]),
        )
        .unwrap();
        let (results, skipped) = read_results(&[dir.path().to_path_buf()]).unwrap();
        assert_eq!((results.len(), skipped), (1, 1));
        let (mut f, _) = open_results(dir.path(), Shard::ALL).unwrap();
        f.write_all(b"{}\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with("\n{}\n"), "the cut line was not ended");
    }

    #[test]
    fn a_manifest_with_a_repeated_id_or_a_bad_line_is_refused_by_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.jsonl");
        let t = serde_json::to_string(&trial("x")).unwrap();
        std::fs::write(&path, format!("{t}\n{t}\n")).unwrap();
        let e = read_manifest(&path).unwrap_err().to_string();
        assert!(e.contains("m.jsonl:2") && e.contains("twice"), "{e}");
        std::fs::write(&path, format!("{t}\nnot json\n")).unwrap();
        assert!(
            read_manifest(&path)
                .unwrap_err()
                .to_string()
                .contains("m.jsonl:2")
        );
        std::fs::write(&path, "x".repeat(MAX_LINE + 10)).unwrap();
        assert!(
            read_manifest(&path)
                .unwrap_err()
                .to_string()
                .contains("over")
        );
    }
}
