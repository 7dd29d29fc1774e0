//! A campaign's results, aggregated: the success rate with its Wilson interval, the rate
//! against each parameter that varied, the range of each numeric one over which grasps hold,
//! and the outcomes that flip between two result sets (a regression check for a change).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::trial::{Trial, TrialResult};
use crate::analysis::{PlotError, chart};

/// The success rate a parameter's value must keep for the grasp to count as holding there.
pub const HOLDS_AT: f64 = 0.9;

/// A parameter's value in one trial.
#[derive(Clone, Debug, PartialEq, PartialOrd)]
enum Value {
    Number(f64),
    Text(String),
}

impl Value {
    fn label(&self) -> String {
        match self {
            Self::Number(v) => format!("{v}"),
            Self::Text(t) => t.clone(),
        }
    }
}

/// The parameters a trial is made of (the ball's place excepted: a point, not a dimension).
fn parameters(t: &Trial) -> Vec<(&'static str, Value)> {
    let text = |s: &str| Value::Text(s.to_string());
    let mut out = vec![
        ("robot", text(&t.robot)),
        ("input", text(&format!("{:?}", t.input).to_lowercase())),
    ];
    if let Some(r) = &t.recording {
        out.push(("recording", text(&r.display().to_string())));
    }
    if let Some(n) = t.other_balls {
        out.push(("other_balls", Value::Number(n as f64)));
    }
    for (name, v) in [
        ("ball_radius", t.ball_radius),
        ("ball_mass", t.ball_mass),
        ("ball_friction", t.ball_friction),
        ("table_friction", t.table_friction),
    ] {
        if let Some(v) = v {
            out.push((name, Value::Number(v)));
        }
    }
    if let Some(g) = &t.glove {
        out.push(("glove.profile", text(&g.profile)));
        out.push(("glove.estimator", text(g.estimator.name())));
        out.push(("glove.noise_seed", Value::Number(g.noise_seed as f64)));
        out.push(("glove.calibrated", text(&g.calibrated.to_string())));
        out.push(("glove.error_scale", Value::Number(g.conditions.error_scale)));
        out.push(("glove.latency", Value::Number(g.conditions.latency)));
        out.push(("glove.sample_loss", Value::Number(g.conditions.sample_loss)));
        out.push(("glove.user", text(g.user.name())));
        out.push(("glove.mode", text(g.mode.name())));
        out.push(("glove.closed_loop", text(&g.closed_loop.to_string())));
        out.push(("glove.assist", Value::Number(g.assist)));
        if let Some(scale) = g.scale {
            out.push(("glove.scale", Value::Number(scale)));
        }
    }
    out
}

/// Successes out of trials, with the rate's 95 % Wilson interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// Trials.
    pub trials: usize,
    /// Of those, successful.
    pub succeeded: usize,
    /// `succeeded / trials` (0 without trials).
    pub rate: f64,
    /// The 95 % Wilson score interval of the rate: unlike p ± 1.96·σ it stays in [0, 1] and
    /// is not empty at 0 or all successes (10 of 10 is [0.72, 1.0]).
    pub ci95: [f64; 2],
}

impl Rate {
    /// `k` of `n`.
    pub fn new(k: usize, n: usize) -> Self {
        if n == 0 {
            return Self {
                trials: 0,
                succeeded: 0,
                rate: 0.0,
                ci95: [0.0, 1.0],
            };
        }
        let (p, nf, z) = (k as f64 / n as f64, n as f64, 1.959_963_984_540_054);
        let denom = 1.0 + z * z / nf;
        let centre = (p + z * z / (2.0 * nf)) / denom;
        let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
        // At none or all the bound is exactly 0 or 1 (rounding would leave 0.9999999999999999).
        let lo = if k == 0 {
            0.0
        } else {
            (centre - half).max(0.0)
        };
        let hi = if k == n {
            1.0
        } else {
            (centre + half).min(1.0)
        };
        Self {
            trials: n,
            succeeded: k,
            rate: p,
            ci95: [lo, hi],
        }
    }
}

/// The success rate at one value of a parameter, and how the trials there went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValueRate {
    /// The value as written.
    pub value: String,
    /// Its number, for numeric parameters.
    pub number: Option<f64>,
    /// The rate there.
    pub rate: Rate,
    /// Median time to grasp over the successful trials (s); `None` if none succeeded.
    pub time_to_grasp_median: Option<f64>,
    /// Median tool-target path length over the glove trials (m); `None` without any.
    pub target_path_median: Option<f64>,
    /// Median phantom path (target motion the true hand did not make) over the synthetic
    /// glove trials (m); `None` without any.
    pub phantom_path_median: Option<f64>,
    /// Safety interventions per trial, on average.
    pub interventions_mean: f64,
}

impl ValueRate {
    /// The median time to grasp, target path and phantom path as the report prints them
    /// (`–` for none).
    fn figures(&self) -> (String, String, String) {
        let metres = |m: Option<f64>| m.map_or_else(|| "–".into(), |m| format!("{m:.3} m"));
        (
            self.time_to_grasp_median
                .map_or_else(|| "–".into(), |t| format!("{t:.2} s")),
            metres(self.target_path_median),
            metres(self.phantom_path_median),
        )
    }
}

/// What one trial contributes to a value's figures.
#[derive(Clone, Copy, Debug)]
struct Outcome {
    success: bool,
    time_to_grasp: Option<f64>,
    target_path: Option<f64>,
    phantom_path: Option<f64>,
    interventions: usize,
}

impl Outcome {
    fn of(r: &TrialResult) -> Self {
        Self {
            success: r.success,
            time_to_grasp: r.time_to_grasp,
            target_path: r.target_path,
            phantom_path: r.phantom_path,
            interventions: r.interventions,
        }
    }
}

/// The median of `values` (`None` if empty).
fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    Some(if values.len() % 2 == 1 {
        values[m]
    } else {
        0.5 * (values[m - 1] + values[m])
    })
}

/// One parameter that varied.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterRate {
    /// `ball_friction`, `glove.latency`, …
    pub name: String,
    /// The rate at each value, in order.
    pub values: Vec<ValueRate>,
    /// For a numeric parameter: the contiguous range of values, around the best one, over
    /// which the success rate stays at or above [`HOLDS_AT`] — its robustness margin. `None`
    /// when no value reaches it (or for noise seeds, which have no order).
    pub holds_over: Option<[f64; 2]>,
}

/// A numeric parameter's margin with every other varied parameter held at one value (noise
/// seeds aside: they are replicates, pooled): the pooled table can hide that a friction holds
/// for a light ball and not for a heavy one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Margin {
    /// The parameter whose margin this is.
    pub parameter: String,
    /// The other varied parameters' values, `name=value`.
    pub given: Vec<String>,
    /// The rate at each of its values, with the others held.
    pub values: Vec<ValueRate>,
    /// The range it holds over there, as in [`ParameterRate::holds_over`].
    pub holds_over: Option<[f64; 2]>,
}

/// Outcomes that differ between two result sets, over the trials both ran with the same
/// parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Flips {
    /// Trials in both sets, with identical parameters.
    pub compared: usize,
    /// Ids that succeeded in the baseline and fail now.
    pub now_failing: Vec<String>,
    /// Ids that failed in the baseline and succeed now.
    pub now_succeeding: Vec<String>,
    /// Trials whose outcome is the same but whose final state is not, bit for bit.
    pub other_bits: usize,
}

/// The aggregate of a campaign's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignReport {
    /// Every result.
    pub overall: Rate,
    /// Trials an error stopped (counted as failures; see their results).
    pub errors: usize,
    /// Lines in the result files that did not parse (cut by a kill).
    pub skipped_lines: usize,
    /// Mean wall time per trial on one core (s).
    pub mean_trial_s: f64,
    /// Per varied parameter.
    pub parameters: Vec<ParameterRate>,
    /// Per numeric parameter and combination of the others, where more than one varied.
    pub margins: Vec<Margin>,
    /// Against a baseline, where one was given.
    pub flips: Option<Flips>,
}

/// Aggregates `results` (and compares them with `baseline`).
pub fn report(
    results: &[TrialResult],
    skipped_lines: usize,
    baseline: Option<&[TrialResult]>,
) -> CampaignReport {
    let n = results.len();
    let mut by_param: BTreeMap<&str, Vec<(Value, Outcome)>> = BTreeMap::new();
    for r in results {
        for (name, v) in parameters(&r.trial) {
            by_param.entry(name).or_default().push((v, Outcome::of(r)));
        }
    }
    let parameters: Vec<ParameterRate> = by_param
        .into_iter()
        .filter_map(|(name, seen)| parameter_rate(name, seen))
        .collect();
    let margins = margins(results, &parameters);
    CampaignReport {
        overall: Rate::new(results.iter().filter(|r| r.success).count(), n),
        errors: results.iter().filter(|r| r.error.is_some()).count(),
        skipped_lines,
        mean_trial_s: results.iter().map(|r| r.wall_time).sum::<f64>() / n.max(1) as f64,
        parameters,
        margins,
        flips: baseline.map(|b| flips(b, results)),
    }
}

/// Whether a parameter has a robustness margin: numeric, and not a noise seed.
fn has_margin(p: &ParameterRate) -> bool {
    p.values.iter().all(|v| v.number.is_some()) && !p.name.ends_with("noise_seed")
}

/// Each numeric varied parameter's margin per combination of the other varied ones.
fn margins(results: &[TrialResult], varied: &[ParameterRate]) -> Vec<Margin> {
    if varied.len() < 2 {
        return Vec::new();
    }
    let names: Vec<&str> = varied.iter().map(|p| p.name.as_str()).collect();
    let mut out = Vec::new();
    for p in varied.iter().filter(|p| has_margin(p)) {
        let mut groups: BTreeMap<Vec<String>, Vec<(Value, Outcome)>> = BTreeMap::new();
        for r in results {
            let params = parameters(&r.trial);
            let Some((_, v)) = params.iter().find(|(n, _)| *n == p.name) else {
                continue;
            };
            let given: Vec<String> = params
                .iter()
                .filter(|(n, _)| *n != p.name && names.contains(n) && !n.ends_with("noise_seed"))
                .map(|(n, v)| format!("{n}={}", v.label()))
                .collect();
            groups
                .entry(given)
                .or_default()
                .push((v.clone(), Outcome::of(r)));
        }
        for (given, seen) in groups {
            if let Some(rate) = parameter_rate(&p.name, seen) {
                out.push(Margin {
                    parameter: p.name.clone(),
                    given,
                    holds_over: rate.holds_over,
                    values: rate.values,
                });
            }
        }
    }
    out
}

/// The rates of one parameter, if it took more than one value.
fn parameter_rate(name: &str, mut seen: Vec<(Value, Outcome)>) -> Option<ParameterRate> {
    seen.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
    let mut values: Vec<ValueRate> = Vec::new();
    let mut i = 0;
    while i < seen.len() {
        let j = seen[i..].iter().take_while(|s| s.0 == seen[i].0).count() + i;
        values.push(value_rate(&seen[i].0, &seen[i..j]));
        i = j;
    }
    if values.len() < 2 {
        return None;
    }
    let numeric = values.iter().all(|v| v.number.is_some()) && !name.ends_with("noise_seed");
    let holds_over = numeric.then(|| holds_over(&values)).flatten();
    Some(ParameterRate {
        name: name.to_string(),
        values,
        holds_over,
    })
}

/// The rate and figures of the trials `at` one value.
fn value_rate(value: &Value, at: &[(Value, Outcome)]) -> ValueRate {
    let outcomes = || at.iter().map(|(_, o)| o);
    ValueRate {
        value: value.label(),
        number: match value {
            Value::Number(v) => Some(*v),
            Value::Text(_) => None,
        },
        rate: Rate::new(outcomes().filter(|o| o.success).count(), at.len()),
        time_to_grasp_median: median(
            outcomes()
                .filter(|o| o.success)
                .filter_map(|o| o.time_to_grasp)
                .collect(),
        ),
        target_path_median: median(outcomes().filter_map(|o| o.target_path).collect()),
        phantom_path_median: median(outcomes().filter_map(|o| o.phantom_path).collect()),
        interventions_mean: outcomes().map(|o| o.interventions as f64).sum::<f64>()
            / at.len().max(1) as f64,
    }
}

/// The contiguous run of values around the best rate that stays at or above [`HOLDS_AT`].
fn holds_over(values: &[ValueRate]) -> Option<[f64; 2]> {
    let best = (0..values.len()).max_by(|&a, &b| {
        values[a]
            .rate
            .rate
            .partial_cmp(&values[b].rate.rate)
            .unwrap_or(std::cmp::Ordering::Equal)
    })?;
    let ok = |i: usize| values[i].rate.rate >= HOLDS_AT;
    if !ok(best) {
        return None;
    }
    let (mut lo, mut hi) = (best, best);
    while lo > 0 && ok(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < values.len() && ok(hi + 1) {
        hi += 1;
    }
    Some([values[lo].number?, values[hi].number?])
}

fn flips(baseline: &[TrialResult], now: &[TrialResult]) -> Flips {
    let before: BTreeMap<&str, &TrialResult> =
        baseline.iter().map(|r| (r.id.as_str(), r)).collect();
    let mut f = Flips {
        compared: 0,
        now_failing: Vec::new(),
        now_succeeding: Vec::new(),
        other_bits: 0,
    };
    for r in now {
        let Some(b) = before.get(r.id.as_str()).filter(|b| b.trial == r.trial) else {
            continue;
        };
        f.compared += 1;
        match (b.success, r.success) {
            (true, false) => f.now_failing.push(r.id.clone()),
            (false, true) => f.now_succeeding.push(r.id.clone()),
            _ if b.digest != r.digest => f.other_bits += 1,
            _ => {}
        }
    }
    f
}

fn pct(r: &Rate) -> String {
    format!(
        "{}/{} = {:.1} % [{:.1}, {:.1}]",
        r.succeeded,
        r.trials,
        100.0 * r.rate,
        100.0 * r.ci95[0],
        100.0 * r.ci95[1]
    )
}

impl CampaignReport {
    /// The report as Markdown.
    pub fn to_markdown(&self) -> String {
        let mut out = format!(
            "# Campaign report\n\nSuccess: {} (95 % Wilson interval); {} stopped by an error; {} unreadable lines skipped; {:.2} s per trial on one core.\n",
            pct(&self.overall),
            self.errors,
            self.skipped_lines,
            self.mean_trial_s
        );
        for p in &self.parameters {
            out.push_str(&format!(
                "\n## {}\n\n| value | success | median time to grasp | median target path | median phantom path | interventions per trial |\n| --- | --- | --- | --- | --- | --- |\n",
                p.name
            ));
            for v in &p.values {
                let (time, path, phantom) = v.figures();
                out.push_str(&format!(
                    "| {} | {} | {time} | {path} | {phantom} | {:.2} |\n",
                    v.value,
                    pct(&v.rate),
                    v.interventions_mean
                ));
            }
            if let Some([lo, hi]) = p.holds_over {
                out.push_str(&format!(
                    "\nHolds (≥ {:.0} %) for {} from {lo} to {hi}.\n",
                    100.0 * HOLDS_AT,
                    p.name
                ));
            } else if p.values.iter().all(|v| v.number.is_some()) && !p.name.ends_with("noise_seed")
            {
                out.push_str(&format!(
                    "\nNo value of {} holds ≥ {:.0} %.\n",
                    p.name,
                    100.0 * HOLDS_AT
                ));
            }
        }
        if !self.margins.is_empty() {
            out.push_str("\n## Margins, the other parameters held\n\nPer value: successes, then the median time to grasp, the median target path, the median phantom path and the interventions per trial.\n\n| parameter | with | per value | holds ≥ 90 % over |\n| --- | --- | --- | --- |\n");
            for m in &self.margins {
                let per: Vec<String> = m
                    .values
                    .iter()
                    .map(|v| {
                        let (time, path, phantom) = v.figures();
                        format!(
                            "{}: {}/{} ({time}, {path}, {phantom}, {:.2})",
                            v.value, v.rate.succeeded, v.rate.trials, v.interventions_mean
                        )
                    })
                    .collect();
                out.push_str(&format!(
                    "| {} | {} | {} | {} |\n",
                    m.parameter,
                    m.given.join(", "),
                    per.join(", "),
                    m.holds_over
                        .map_or_else(|| "none".into(), |[lo, hi]| format!("{lo} … {hi}"))
                ));
            }
        }
        if let Some(f) = &self.flips {
            out.push_str(&format!(
                "\n## Against the baseline\n\n{} trials compared: {} now failing {:?}, {} now succeeding {:?}, {} with the same outcome but other bits.\n",
                f.compared,
                f.now_failing.len(),
                f.now_failing,
                f.now_succeeding.len(),
                f.now_succeeding,
                f.other_bits
            ));
        }
        out
    }

    /// One PNG per numeric parameter in `dir`: the success rate against the value, with its
    /// interval; returns the files.
    pub fn write_plots(&self, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        std::fs::create_dir_all(dir).map_err(|e| PlotError {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        let mut files = Vec::new();
        for p in &self.parameters {
            let points: Vec<(f64, &Rate)> = p
                .values
                .iter()
                .filter_map(|v| v.number.map(|x| (x, &v.rate)))
                .collect();
            if points.len() < 2 {
                continue;
            }
            let series =
                |f: &dyn Fn(&Rate) -> f64| points.iter().map(|(x, r)| (*x, f(r))).collect();
            let path = dir.join(format!("success-vs-{}.png", p.name.replace('.', "-")));
            chart(
                &path,
                &format!("Grasp success against {}", p.name),
                &p.name,
                "success rate",
                &[
                    (
                        "success".into(),
                        plotters::style::RGBColor(30, 90, 200),
                        series(&|r| r.rate),
                    ),
                    (
                        "95 % low".into(),
                        plotters::style::RGBColor(160, 160, 160),
                        series(&|r| r.ci95[0]),
                    ),
                    (
                        "95 % high".into(),
                        plotters::style::RGBColor(160, 160, 160),
                        series(&|r| r.ci95[1]),
                    ),
                ],
            )?;
            files.push(path);
        }
        Ok(files)
    }
}

#[cfg(test)]
mod tests;
