//! `glovetwin eval`: scores recorded sessions — grasp, tracking, smoothness, limits, glove
//! stream health — one file at a time and aggregated; many files in parallel.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

use crate::glove::RawSample;
use std::collections::BTreeMap;

use super::replay::{self, ReplayError};
use crate::record::{
    self, BallMsg, ContactsMsg, HandEstimateMsg, HandTruthMsg, JointStateMsg, LatencyMsg,
    Recording, SafetyEdge, SafetyMsg,
};
use crate::session::safety::KindTotals;
use crate::session::{percentile, rms_max};
use crate::world::{GraspEvent, GraspEventKind};

/// The scores of one recorded session.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RecordingScore {
    /// The recording.
    pub file: String,
    /// From its first to its last message (s).
    pub duration: f64,
    /// A `held` event was recorded.
    pub grasp_success: bool,
    /// Session time of the first `held` event (s).
    pub time_to_grasp: Option<f64>,
    /// Highest ball lift while every finger touched it (m).
    pub lift_height: f64,
    /// Longest time lifted ≥ 5 cm with every finger on the ball (s).
    pub hold_time: f64,
    /// `dropped` events.
    pub drops: usize,
    /// Tool target vs achieved tool position (m): RMS and max. `None` when the robot could
    /// not be rebuilt from the recording (the reason is in `warnings`): never a zero that was
    /// not measured.
    pub tracking_rms: Option<f64>,
    /// Largest tracking error (m).
    pub tracking_max: Option<f64>,
    /// The achieved tool position against where the true hand, mapped, puts it (m): the whole
    /// chain's error (sensors, estimator, mapping lag, arm lag), where the session is
    /// synthetic: RMS and max.
    pub follow_rms: Option<f64>,
    /// Largest such error (m).
    pub follow_max: Option<f64>,
    /// Estimated vs true hand position (m), where the session is synthetic.
    pub hand_error_rms: Option<f64>,
    /// Largest hand position error (m).
    pub hand_error_max: Option<f64>,
    /// Path length (m) and normalised jerk (dimensionless, lower is smoother) of hand and tool.
    pub hand_path: Option<f64>,
    /// Normalised jerk of the hand's path.
    pub hand_jerk: Option<f64>,
    /// Length of the achieved tool path (m).
    pub tool_path: Option<f64>,
    /// Normalised jerk of the achieved tool path.
    pub tool_jerk: Option<f64>,
    /// Control ticks with an arm joint within 1 mrad of a limit, or any joint above 98 % of its
    /// velocity limit (`None` without the robot, as the tracking).
    pub joint_limit_hits: Option<usize>,
    /// Ticks with a joint above 98 % of its velocity limit.
    pub velocity_limit_hits: Option<usize>,
    /// The fastest an arm joint was measured to move, as a share of its velocity limit (1 at
    /// the limit): what the physical arm did, where the safety layer holds only its targets.
    pub joint_speed_ratio_max: Option<f64>,
    /// Glove stream: mean rate (Hz), longest gap (s), gaps longer than twice the mean period.
    pub glove_rate: Option<f64>,
    /// Longest gap between two glove samples of the loop (s).
    pub glove_max_gap: Option<f64>,
    /// Gaps longer than twice the mean period.
    pub glove_gaps: Option<usize>,
    /// Control-loop latency (glove → joint command) per tick, µs: median, p99, max.
    pub latency_us: Option<[f64; 3]>,
    /// The safety layer's interventions per kind, from `/safety`: how many, how long in all,
    /// the least share of motion let through. Kinds that never acted are absent; a recording
    /// from before the topic has none.
    pub safety: BTreeMap<String, KindTotals>,
    /// A live session's latency per stage from `/latency` (µs: p50, p99), in the stages'
    /// order: `queued`, `estimate`, `map`, `ik`, `motors`, `physics`, `total`, `recorded`;
    /// empty for a simulated session.
    pub latency_stages: Vec<(String, [f64; 2])>,
    /// Tool-target motion the true hand did not make, where a synthetic glove recorded its
    /// truth ([`super::score_phantom`]).
    pub phantom: Option<super::phantom::Phantom>,
    /// Set when the file was truncated or a part could not be scored.
    pub warnings: Vec<String>,
}

/// Normalised jerk of a sampled path: √(½ ∫|j|² dt · T⁵ / L²) (Hogan & Sternad), 0 for a path
/// too short to tell.
fn normalised_jerk(t: &[f64], p: &[Vector3<f64>]) -> (f64, f64) {
    let length: f64 = p.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    if p.len() < 4 || length < 1e-6 {
        return (length, 0.0);
    }
    let mut integral = 0.0;
    for i in 0..p.len() - 3 {
        let dt = (t[i + 3] - t[i]) / 3.0;
        if dt <= 0.0 {
            continue;
        }
        let jerk = (p[i + 3] - p[i + 2] * 3.0 + p[i + 1] * 3.0 - p[i]) / (dt * dt * dt);
        integral += jerk.norm_squared() * dt;
    }
    let duration = t[t.len() - 1] - t[0];
    (
        length,
        (0.5 * integral * duration.powi(5) / (length * length)).sqrt(),
    )
}

/// Scores one recording.
pub fn score_recording(rec: &Recording) -> Result<RecordingScore, ReplayError> {
    let mut s = RecordingScore {
        file: rec.path.clone(),
        duration: rec.duration(),
        ..RecordingScore::default()
    };
    if let Some(t) = &rec.truncated {
        s.warnings.push(format!("truncated: {t}"));
    }
    score_grasp(rec, &mut s)?;
    let joints: Vec<JointStateMsg> = rec.json(record::topics_names::JOINTS)?;
    match replay::recorded_robot(rec) {
        Ok(robot) => score_tool(rec, &joints, &robot, &mut s),
        Err(e) => s.warnings.push(format!("tool tracking not scored: {e}")),
    }
    score_hand(rec, &mut s)?;
    let ik: Vec<record::IkMsg> = rec.json(record::topics_names::IK)?;
    let mut lat: Vec<f64> = ik
        .iter()
        .map(|m| m.compute_us)
        .filter(|v| *v > 0.0)
        .collect();
    if !lat.is_empty() {
        s.latency_us = Some([
            percentile(&mut lat, 50.0),
            percentile(&mut lat, 99.0),
            percentile(&mut lat, 100.0),
        ]);
    }
    score_glove_stream(rec, &mut s)?;
    match super::phantom::score_phantom(rec) {
        Ok(p) => s.phantom = p,
        Err(e) => s.warnings.push(format!("phantom motion not scored: {e}")),
    }
    s.safety = score_safety(rec)?;
    s.latency_stages = score_latency(rec)?;
    Ok(s)
}

/// One stage's figure of a `/latency` message.
type StageOf = fn(&LatencyMsg) -> Option<f64>;

/// p50 and p99 of each stage on `/latency`.
fn score_latency(rec: &Recording) -> Result<Vec<(String, [f64; 2])>, ReplayError> {
    let msgs: Vec<LatencyMsg> = rec.json(record::topics_names::LATENCY)?;
    if msgs.is_empty() {
        return Ok(Vec::new());
    }
    let stages: [(&str, StageOf); 8] = [
        ("queued", |m| Some(m.queued_us)),
        ("estimate", |m| Some(m.estimate_us)),
        ("map", |m| Some(m.map_us)),
        ("ik", |m| Some(m.ik_us)),
        ("motors", |m| Some(m.motors_us)),
        ("physics", |m| Some(m.physics_us)),
        ("total", |m| Some(m.total_us)),
        ("recorded", |m| m.recorded_us),
    ];
    Ok(stages
        .iter()
        .filter_map(|(name, f)| {
            let mut v: Vec<f64> = msgs.iter().filter_map(f).collect();
            (!v.is_empty()).then(|| {
                let p = [percentile(&mut v, 50.0), percentile(&mut v, 99.0)];
                (name.to_string(), p)
            })
        })
        .collect())
}

/// Totals per kind from the ends on `/safety` (an intervention cut off by a truncation has
/// its start only: it counts, with no time).
fn score_safety(rec: &Recording) -> Result<BTreeMap<String, KindTotals>, ReplayError> {
    let msgs: Vec<SafetyMsg> = rec.json(record::topics_names::SAFETY)?;
    let mut out: BTreeMap<String, KindTotals> = BTreeMap::new();
    for m in &msgs {
        let t = out.entry(m.kind.name().to_string()).or_insert(KindTotals {
            least_scale: 1.0,
            ..KindTotals::default()
        });
        t.least_scale = t.least_scale.min(m.scale);
        match m.edge {
            SafetyEdge::Start => t.episodes += 1,
            SafetyEdge::End => t.seconds += m.duration,
        }
    }
    Ok(out)
}

/// `collision 2 (1.3 s), speed_limit 1 (0.1 s)`, or `none`.
fn safety_cell(safety: &BTreeMap<String, KindTotals>) -> String {
    if safety.is_empty() {
        return "none".into();
    }
    safety
        .iter()
        .map(|(k, t)| format!("{k} {} ({:.1} s)", t.episodes, t.seconds))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Success, time to grasp and drops from `/grasp`; lift and hold from `/ball` and `/contacts`.
fn score_grasp(rec: &Recording, s: &mut RecordingScore) -> Result<(), ReplayError> {
    let events: Vec<GraspEvent> = rec.json(record::topics_names::GRASP)?;
    s.grasp_success = events.iter().any(|e| e.kind == GraspEventKind::Held);
    s.time_to_grasp = events
        .iter()
        .find(|e| e.kind == GraspEventKind::Held)
        .map(|e| e.t);
    s.drops = events
        .iter()
        .filter(|e| e.kind == GraspEventKind::Dropped)
        .count();
    let ball: Vec<BallMsg> = rec.json(record::topics_names::BALL)?;
    let contacts: Vec<ContactsMsg> = rec.json(record::topics_names::CONTACTS)?;
    let Some(rest) = ball.first().map(|b| b.position[2]) else {
        return Ok(());
    };
    let mut since: Option<f64> = None;
    for (b, c) in ball.iter().zip(&contacts) {
        let lift = b.position[2] - rest;
        let held = !c.fingers.is_empty() && c.fingers.iter().all(|&f| f);
        if held {
            s.lift_height = s.lift_height.max(lift);
        }
        if held && lift >= 0.05 {
            let start = *since.get_or_insert(b.t);
            s.hold_time = s.hold_time.max(b.t - start);
        } else {
            since = None;
        }
    }
    Ok(())
}

/// Tool tracking, smoothness and limit hits: the recorded joints through the robot's FK.
fn score_tool(
    rec: &Recording,
    joints: &[JointStateMsg],
    robot: &crate::robot::Robot,
    s: &mut RecordingScore,
) {
    let n_arm = robot.config.arm_joints.len();
    let model = robot.model();
    let limits: Vec<_> = robot
        .config
        .arm_joints
        .iter()
        .chain(&robot.config.finger_joints)
        .filter_map(|n| model.joint_index(n).map(|j| model.joints[j].limits))
        .collect();
    let targets = tool_targets(rec);
    let path = tool_path(joints, robot);
    let errors: Vec<f64> = path
        .iter()
        .zip(&targets)
        .map(|((_, p), t)| (p - t).norm())
        .collect();
    let times: Vec<f64> = path.iter().map(|(t, _)| *t).collect();
    let tool: Vec<Vector3<f64>> = path.iter().map(|(_, p)| *p).collect();
    let (mut limit_hits, mut velocity_hits) = (0, 0);
    let mut speed_ratio: f64 = 0.0;
    for j in joints {
        for (v, l) in j.velocity.iter().zip(&limits).take(n_arm) {
            if l.velocity > 0.0 {
                speed_ratio = speed_ratio.max(v.abs() / l.velocity);
            }
        }
        // Arm joints only: fingers rest against their open stop by design.
        let at_limit = j
            .position
            .iter()
            .zip(&limits)
            .take(n_arm)
            .any(|(q, l)| l.is_bounded() && (q - l.lower < 1e-3 || l.upper - q < 1e-3));
        let too_fast = j
            .velocity
            .iter()
            .zip(&limits)
            .any(|(v, l)| l.velocity > 0.0 && v.abs() > 0.98 * l.velocity);
        limit_hits += usize::from(at_limit);
        velocity_hits += usize::from(too_fast);
    }
    s.joint_limit_hits = Some(limit_hits);
    s.velocity_limit_hits = Some(velocity_hits);
    s.joint_speed_ratio_max = Some(speed_ratio);
    let (rms, max) = rms_max(&errors);
    (s.tracking_rms, s.tracking_max) = (Some(rms), Some(max));
    let (length, jerk) = normalised_jerk(&times, &tool);
    (s.tool_path, s.tool_jerk) = (Some(length), Some(jerk));
    match score_follow(rec, &path) {
        Ok(Some((rms, max))) => (s.follow_rms, s.follow_max) = (Some(rms), Some(max)),
        Ok(None) => {}
        Err(e) => s.warnings.push(format!("hand following not scored: {e}")),
    }
}

/// The achieved tool path against the true hand's, where a synthetic glove recorded its truth:
/// the tool should be where it started plus the hand's displacement since then times the
/// mapping's scale (the anchor is the session's start: a synthetic glove neither clutches nor
/// goes stale). RMS and max, or `None` without a truth.
fn score_follow(
    rec: &Recording,
    path: &[(f64, Vector3<f64>)],
) -> Result<Option<(f64, f64)>, ReplayError> {
    let Some((truth, scale)) = super::phantom::truth_and_scale(rec)? else {
        return Ok(None);
    };
    let (Some(first), Some(&(t0, p0))) = (truth.first(), path.first()) else {
        return Ok(None);
    };
    let hand_at = |t: f64| super::phantom::hand_at(&truth, t);
    let h0 = if first.t <= t0 {
        hand_at(t0)
    } else {
        Vector3::from(first.position)
    };
    let errors: Vec<f64> = path
        .iter()
        .map(|(t, p)| (p - (p0 + (hand_at(*t) - h0) * scale)).norm())
        .collect();
    Ok(Some(rms_max(&errors)))
}

/// The hand's path and smoothness, and its error against the truth where there is one.
fn score_hand(rec: &Recording, s: &mut RecordingScore) -> Result<(), ReplayError> {
    let hand: Vec<HandEstimateMsg> = rec.json(record::topics_names::HAND_ESTIMATE)?;
    if hand.is_empty() {
        return Ok(());
    }
    let p: Vec<Vector3<f64>> = hand.iter().map(|h| Vector3::from(h.position)).collect();
    let t: Vec<f64> = hand.iter().map(|h| h.t).collect();
    let (len, jerk) = normalised_jerk(&t, &p);
    s.hand_path = Some(len);
    s.hand_jerk = Some(jerk);
    let truth: Vec<HandTruthMsg> = rec.json(record::topics_names::GLOVE_TRUTH)?;
    if truth.len() == hand.len() {
        let errors: Vec<f64> = hand
            .iter()
            .zip(&truth)
            .filter(|(h, _)| h.calibrated)
            .map(|(h, t)| (Vector3::from(h.position) - Vector3::from(t.position)).norm())
            .collect();
        let (rms, max) = rms_max(&errors);
        s.hand_error_rms = Some(rms);
        s.hand_error_max = Some(max);
    }
    Ok(())
}

/// The glove stream's rate and gaps, of its loop (not its calibration burst).
fn score_glove_stream(rec: &Recording, s: &mut RecordingScore) -> Result<(), ReplayError> {
    let raw: Vec<RawSample> = rec.json(record::topics_names::GLOVE_RAW)?;
    if raw.len() < 2 {
        return Ok(());
    }
    let mean = (raw[raw.len() - 1].t - raw[0].t) / (raw.len() - 1) as f64;
    // The calibration burst runs faster than the loop: rate and gaps are of the loop.
    let run: Vec<f64> = raw
        .windows(2)
        .filter(|w| w[0].phase == crate::glove::Phase::Run)
        .map(|w| w[1].t - w[0].t)
        .collect();
    let run_mean = if run.is_empty() {
        mean
    } else {
        run.iter().sum::<f64>() / run.len() as f64
    };
    s.glove_rate = Some(1.0 / run_mean);
    s.glove_max_gap = Some(run.iter().copied().fold(0.0, f64::max));
    s.glove_gaps = Some(run.iter().filter(|&&g| g > 2.0 * run_mean).count());
    Ok(())
}

/// The achieved tool position (base frame) of each recorded joint state: FK of its arm joints.
pub fn tool_path(
    joints: &[JointStateMsg],
    robot: &crate::robot::Robot,
) -> Vec<(f64, Vector3<f64>)> {
    let n_arm = robot.config.arm_joints.len();
    joints
        .iter()
        .filter_map(|j| {
            j.position
                .get(..n_arm)
                .map(|q| (j.t, robot.chain.forward(q).translation.vector))
        })
        .collect()
}

/// Tool targets (base frame) per control tick, decoded from `/tool/target`.
pub fn tool_targets(rec: &Recording) -> Vec<Vector3<f64>> {
    rec.tool_targets()
        .into_iter()
        .map(|(_, p)| p.translation.vector)
        .collect()
}

/// Scores many files in parallel; a file that cannot be read gets its error (which names it).
pub fn score_files(paths: &[std::path::PathBuf]) -> Vec<Result<RecordingScore, ReplayError>> {
    paths
        .par_iter()
        .map(|p| score_recording(&record::read(p)?))
        .collect()
}

/// Aggregate over scored sessions.
#[derive(Clone, Debug, Serialize)]
pub struct Aggregate {
    /// Sessions scored.
    pub sessions: usize,
    /// Files that could not be read or scored.
    pub failed_to_read: usize,
    /// Share of scored sessions with a `held` event (0–1).
    pub grasp_success_rate: f64,
    /// Mean time to grasp over the successful sessions (s).
    pub mean_time_to_grasp: Option<f64>,
    /// Mean of the longest holds (s).
    pub mean_hold_time: f64,
    /// Drops over all sessions.
    pub drops: usize,
    /// Over the sessions whose tracking was scored; `None` when none was.
    pub mean_tracking_rms: Option<f64>,
    /// The largest tracking error of any session (m).
    pub worst_tracking: Option<f64>,
    /// Interventions per kind over all sessions (episodes).
    pub interventions: BTreeMap<String, usize>,
}

/// Sums and means over the sessions that could be read.
pub fn aggregate_scores(scores: &[Result<RecordingScore, ReplayError>]) -> Aggregate {
    let ok: Vec<&RecordingScore> = scores.iter().filter_map(|s| s.as_ref().ok()).collect();
    let n = ok.len().max(1) as f64;
    let ttg: Vec<f64> = ok.iter().filter_map(|s| s.time_to_grasp).collect();
    Aggregate {
        sessions: ok.len(),
        failed_to_read: scores.len() - ok.len(),
        grasp_success_rate: ok.iter().filter(|s| s.grasp_success).count() as f64 / n,
        mean_time_to_grasp: if ttg.is_empty() {
            None
        } else {
            Some(ttg.iter().sum::<f64>() / ttg.len() as f64)
        },
        mean_hold_time: ok.iter().map(|s| s.hold_time).sum::<f64>() / n,
        drops: ok.iter().map(|s| s.drops).sum(),
        mean_tracking_rms: mean(ok.iter().filter_map(|s| s.tracking_rms)),
        worst_tracking: ok.iter().filter_map(|s| s.tracking_max).reduce(f64::max),
        interventions: ok
            .iter()
            .flat_map(|s| &s.safety)
            .fold(BTreeMap::new(), |mut m, (k, t)| {
                *m.entry(k.clone()).or_insert(0) += t.episodes;
                m
            }),
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The Markdown table of `glovetwin eval`, then the warnings of each session.
pub fn scores_markdown(scores: &[Result<RecordingScore, ReplayError>], agg: &Aggregate) -> String {
    let opt = |v: Option<f64>, scale: f64, unit: &str| {
        v.map(|x| format!("{:.1}{unit}", x * scale))
            .unwrap_or_else(|| "–".into())
    };
    let mut out = String::from(
        "| file | grasp | time to grasp | lift | hold | drops | tool tracking RMS / max | hand error RMS | tool jerk | limit hits (pos / vel) | glove rate / max gap | loop latency p50 / p99 | interventions |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in scores {
        match s {
            Ok(s) => out.push_str(&format!(
                "| {} | {} | {} | {:.1} cm | {:.2} s | {} | {} | {} | {} | {} | {} / {} | {} | {} |\n",
                std::path::Path::new(&s.file)
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                if s.grasp_success { "yes" } else { "no" },
                opt(s.time_to_grasp, 1.0, " s"),
                s.lift_height * 100.0,
                s.hold_time,
                s.drops,
                match (s.tracking_rms, s.tracking_max) {
                    (Some(rms), Some(max)) => format!("{:.1} / {:.1} mm", rms * 1e3, max * 1e3),
                    _ => "not scored: no robot (see warnings)".into(),
                },
                opt(s.hand_error_rms, 1e3, " mm"),
                s.tool_jerk
                    .map_or_else(|| "–".into(), |j| format!("{j:.0}")),
                match (s.joint_limit_hits, s.velocity_limit_hits) {
                    (Some(p), Some(v)) => format!("{p} / {v}"),
                    _ => "–".into(),
                },
                opt(s.glove_rate, 1.0, " Hz"),
                opt(s.glove_max_gap, 1e3, " ms"),
                s.latency_us
                    .map(|l| format!("{:.0} / {:.0} µs", l[0], l[1]))
                    .unwrap_or_else(|| "–".into()),
                safety_cell(&s.safety),
            )),
            Err(e) => out.push_str(&format!("| {e} | error | | | | | | | | | | | |\n")),
        }
    }
    out.push_str(&format!(
        "\n{} sessions ({} unreadable): grasp success {:.0} %, mean time to grasp {}, mean hold {:.2} s, {} drops, tool tracking RMS {} (worst {})\n",
        agg.sessions,
        agg.failed_to_read,
        agg.grasp_success_rate * 100.0,
        opt(agg.mean_time_to_grasp, 1.0, " s"),
        agg.mean_hold_time,
        agg.drops,
        opt(agg.mean_tracking_rms, 1e3, " mm"),
        opt(agg.worst_tracking, 1e3, " mm"),
    ));
    if !agg.interventions.is_empty() {
        let kinds: Vec<String> = agg
            .interventions
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        out.push_str(&format!("interventions: {}\n", kinds.join(", ")));
    }
    for s in scores.iter().filter_map(|s| s.as_ref().ok()) {
        if !s.latency_stages.is_empty() {
            let stages: Vec<String> = s
                .latency_stages
                .iter()
                .map(|(k, p)| format!("{k} {:.0}/{:.0}", p[0], p[1]))
                .collect();
            out.push_str(&format!(
                "latency p50/p99 (µs): {}: {}\n",
                s.file,
                stages.join(", ")
            ));
        }
    }
    for s in scores.iter().filter_map(|s| s.as_ref().ok()) {
        for w in &s.warnings {
            out.push_str(&format!("warning: {}: {w}\n", s.file));
        }
    }
    out
}
