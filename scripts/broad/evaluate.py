#!/usr/bin/env python3
"""Scores glovetwin's `glove estimate` on converted BROAD trials, beside VQF and imufusion.

    python3 scripts/broad/evaluate.py --data DIR --glovetwin target/debug/glovetwin
        [--trials 05 14 ...] [--broad BROAD] [--json OUT] [--per-trial] [--jobs N]

DIR holds what scripts/broad/convert.py wrote (NN_name.raw.csv and NN_name.truth.csv). For each
trial, glovetwin's `full` estimator runs live and offline; VQF 6D, offline VQF 6D and imufusion
run on the same quantised imu6 samples (counts back to SI); imufusion twice: with AhrsSettings'
defaults, and with the settings tests/tools/imufusion_orientation.py uses. With --broad, VQF 6D
also runs on BROAD's original floats, to show what the quantisation costs.

Numbers (see scripts/broad/README.md):
- inclination RMSE (°): BROAD's official metric (broad_utils.calculateRMSE) over the samples of
  BROAD's movement mask; invariant to the heading of each estimator's reference frame;
- heading RMSE (°): the same metric after turning each estimator's reference frame about the
  vertical so its heading matches the optical one over the first second of optical data
  (6D estimators know no north; what is left is the heading drift);
- rest recognised (%): of the samples the optical truth calls rest (after the first 2 s), the
  share the estimator flags as still (glovetwin's `still` column, VQF's restDetected);
- false still (%): of the movement samples (movement mask and not rest), the share flagged still;
- break-end position error (cm): |glovetwin position - optical displacement from the start| at
  the last rest sample of each break between movement phases, the optical displacement turned
  from ENU into glovetwin's start frame by the heading offset above; "stay put" is the error of
  an estimate that never leaves the start (|optical displacement|);
- position RMS (cm): the same error's RMS over every sample with optical data, and stay put's;
- saturated samples: samples with a gyro or accelerometer axis at the imu6 count limit.

Trials whose number is divisible by 3 are the held-out set: not to be used for tuning.
"""
import argparse
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import broad_utils
from broad_io import (G, BroadError, BroadSource, read_raw_csv, read_truth_csv, sample_period,
                      saturated_counts)

ESTIMATORS = ("ours_live", "ours_offline", "vqf", "offline_vqf", "imufusion",
              "imufusion_recommended", "vqf_float")
LABELS = {
    "ours_live": "glovetwin live",
    "ours_offline": "glovetwin offline",
    "vqf": "VQF 6D",
    "offline_vqf": "offline VQF 6D",
    "imufusion": "imufusion (defaults)",
    "imufusion_recommended": "imufusion (tests/tools settings)",
    "vqf_float": "VQF 6D (float input)",
}
REST_SKIP_S = 2.0
"""Rest recognition ignores the first seconds of a file (estimators start up there)."""
BREAK_MIN_REST_S = 2.0
"""A gap in the movement mask counts as a break when it holds this much optical rest."""
HEADING_WINDOW_S = 1.0
"""Optical data over which each estimator's heading offset is taken."""
OPTIONAL_POSE_COLUMNS = ("position_reliable",)
"""Pose columns used where the binary writes them: `position_reliable` (0/1, glovetwin's own
verdict on its position) gets the position RMS also over the samples it vouches for."""


# --------------------------------------------------------------------------------------------
# Quaternions
# --------------------------------------------------------------------------------------------


def quat_z(angle):
    """The rotation by `angle` (rad) about the vertical, wxyz."""
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def heading_offset(q_est, q_opt, idx):
    """Heading (rad) of the estimator's reference frame relative to ENU: the circular mean, over
    samples `idx`, of the vertical-axis part of q_est ⊗ q_opt⁻¹ (BROAD's earth-frame error)."""
    d = broad_utils.quatmult(q_est[idx], broad_utils.invquat(q_opt[idx]))
    psi = 2.0 * np.arctan2(d[:, 3], d[:, 0])
    return float(np.angle(np.mean(np.exp(1j * psi))))


def rot_z(angle, v):
    """Vectors v (N×3) turned by `angle` (rad) about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)


# --------------------------------------------------------------------------------------------
# Estimators
# --------------------------------------------------------------------------------------------


def glovetwin_has_force(binary):
    """Whether `glovetwin glove estimate` takes --force (read from its --help)."""
    proc = subprocess.run([binary, "glove", "estimate", "--help"], capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise BroadError(f"{binary} glove estimate --help failed: {proc.stderr.strip()}")
    return "--force" in proc.stdout


def run_glovetwin(binary, raw_path, mode, out_path, force_flag):
    """Runs `glovetwin glove estimate RAW --mode MODE --out OUT`; returns the poses as a dict of
    columns (by header name) and the run's wall time."""
    cmd = [binary, "glove", "estimate", str(raw_path), "--estimator", "full", "--mode", mode,
           "--out", str(out_path)]
    if force_flag:
        cmd.append("--force")
    start = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.monotonic() - start
    if proc.returncode != 0:
        raise BroadError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    with open(out_path) as f:
        header = f.readline().strip().split(",")
    need = ("t", "x", "y", "z", "qx", "qy", "qz", "qw", "still")
    missing = [c for c in need if c not in header]
    if missing:
        raise BroadError(f"{out_path}: poses lack columns {missing} (header {header})")
    names = list(need) + [c for c in OPTIONAL_POSE_COLUMNS if c in header]
    cols = [header.index(c) for c in names]
    table = np.loadtxt(out_path, delimiter=",", skiprows=1, usecols=cols, ndmin=2,
                       comments="#")
    return dict(zip(names, table.T)), wall


def poses_on_samples(poses, t):
    """Our quaternion (wxyz), position and still flag on the stream's samples (rows matched by
    time; a sample without a row gets NaN / not still)."""
    n = len(t)
    ts = sample_period(t)
    idx = np.rint((poses["t"] - t[0]) / ts).astype(np.int64)
    ok = (idx >= 0) & (idx < n)
    if np.any(np.abs(poses["t"][ok] - t[idx[ok]]) > 0.25 * ts):
        raise BroadError("pose times do not fall on the stream's samples")
    quat = np.full((n, 4), np.nan)
    pos = np.full((n, 3), np.nan)
    still = np.zeros(n, bool)
    quat[idx[ok]] = np.stack([poses["qw"], poses["qx"], poses["qy"], poses["qz"]], 1)[ok]
    pos[idx[ok]] = np.stack([poses["x"], poses["y"], poses["z"]], 1)[ok]
    still[idx[ok]] = poses["still"][ok] != 0
    reliable = None
    if "position_reliable" in poses:
        reliable = np.zeros(n, bool)
        reliable[idx[ok]] = poses["position_reliable"][ok] != 0
    return dict(quat=quat, pos=pos, still=still, reliable=reliable, rows=int(ok.sum()))


def run_vqf(gyr, acc, ts):
    """VQF 6D with default parameters, sample by sample: (quat6D, restDetected)."""
    import vqf

    out = vqf.VQF(ts).updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc))
    return out["quat6D"], out["restDetected"].astype(bool)


def run_offline_vqf(gyr, acc, ts):
    """Offline VQF 6D (whole stream, acausal) with default parameters: (quat6D, restDetected)."""
    import vqf

    out = vqf.offlineVQF(np.ascontiguousarray(gyr), np.ascontiguousarray(acc), None, ts)
    return out["quat6D"], out["restDetected"].astype(bool)


def run_imufusion(gyr, acc, ts, recommended):
    """x-io Fusion (imufusion), no magnetometer, NWU (z up). `recommended`: the settings
    tests/tools/imufusion_orientation.py uses (gain 0.5, gyro range 2000 °/s, acceleration
    rejection 10°, recovery after 5 s, Fusion's gyro bias estimator); otherwise AhrsSettings'
    defaults. Either way the sample rate is the stream's."""
    import imufusion

    fs = 1.0 / ts
    settings = imufusion.AhrsSettings()
    settings.convention = imufusion.CONVENTION_NWU
    settings.sample_rate = fs
    bias = None
    if recommended:
        settings.gain = 0.5
        settings.gyroscope_range = 2000.0
        settings.acceleration_rejection = 10.0
        settings.rejection_timeout = int(5 * fs)
        bias_settings = imufusion.BiasSettings()
        bias_settings.sample_rate = fs
        bias = imufusion.Bias()
        bias.set_settings(bias_settings)
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(settings)
    ahrs.set_sample_period(ts)
    gyr_deg = np.degrees(gyr)
    acc_g = acc / G
    out = np.empty((len(gyr), 4))
    for i in range(len(gyr)):
        g = bias.update(gyr_deg[i]) if bias is not None else gyr_deg[i]
        ahrs.update_no_magnetometer(g, acc_g[i])
        out[i] = ahrs.get_quaternion()
    return out


# --------------------------------------------------------------------------------------------
# Scores
# --------------------------------------------------------------------------------------------


def orientation_scores(q_est, truth, window):
    """BROAD's metric (inclination, and heading/total after the heading alignment) in degrees."""
    q_opt, movement = truth["quat"], truth["movement"]
    ok = np.isfinite(q_est).all(axis=1)
    if not ok.all():
        q_est = np.where(ok[:, None], q_est, np.nan)
    win = window[ok[window]]
    offset = heading_offset(q_est, q_opt, win) if len(win) else float("nan")
    raw = broad_utils.calculateRMSE(np.nan_to_num(q_est, nan=1.0), q_opt, movement & ok)
    aligned_q = broad_utils.quatmult(quat_z(-offset), q_est) if math.isfinite(offset) else q_est
    aligned = broad_utils.calculateRMSE(np.nan_to_num(aligned_q, nan=1.0), q_opt, movement & ok)
    return dict(
        inclination_rmse_deg=float(raw["inclination_rmse_deg"]),
        heading_rmse_deg=float(aligned["heading_rmse_deg"]),
        total_rmse_deg=float(aligned["total_rmse_deg"]),
        heading_rmse_unaligned_deg=float(raw["heading_rmse_deg"]),
        heading_offset_deg=math.degrees(offset),
        missing_estimates=int((~ok).sum()),
    )


def rest_scores(flag, truth, t):
    """Rest recognised and false still (%), with the sample counts behind them."""
    rest = truth["rest"] & (t >= t[0] + REST_SKIP_S)
    moving = truth["movement"] & ~truth["rest"]
    return dict(
        rest_recognised_pct=100.0 * float(flag[rest].mean()) if rest.any() else float("nan"),
        false_still_pct=100.0 * float(flag[moving].mean()) if moving.any() else float("nan"),
        rest_samples=int(rest.sum()),
        moving_samples=int(moving.sum()),
    )


def movement_gaps(movement):
    """(start, end, kind) of the stretches between and after movement phases: 'break' when
    movement follows, 'final' for the stretch after the last movement phase."""
    d = np.diff(np.concatenate([[0], movement.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    gaps = []
    for k, e in enumerate(ends):
        nxt = starts[k + 1] if k + 1 < len(starts) else len(movement)
        if nxt > e:
            gaps.append((int(e), int(nxt), "break" if k + 1 < len(starts) else "final"))
    return gaps


def position_scores(ours, offset, truth, t):
    """Break-end errors and the position RMS of our positions against the optical displacement
    from the start, turned into our start frame by `offset` (rad), and stay put's."""
    pos = truth["pos"]
    valid = np.isfinite(pos).all(axis=1) & np.isfinite(truth["quat"]).all(axis=1)
    if not valid.any() or not math.isfinite(offset):
        return dict(breaks=[], position_rms_cm=float("nan"), stay_put_rms_cm=float("nan"))
    i0 = int(np.argmax(valid))
    disp = rot_z(offset, pos - pos[i0])
    err = np.linalg.norm(ours["pos"] - disp, axis=1)
    stay = np.linalg.norm(disp, axis=1)
    ts = sample_period(t)
    breaks = []
    for a, b, kind in movement_gaps(truth["movement"]):
        at_rest = np.flatnonzero(truth["rest"][a:b] & valid[a:b])
        if len(at_rest) * ts < BREAK_MIN_REST_S:
            continue
        k = a + int(at_rest[-1])
        breaks.append(dict(kind=kind, t=float(t[k]), error_cm=100 * float(err[k]),
                           stay_put_cm=100 * float(stay[k]),
                           ours_norm_cm=100 * float(np.linalg.norm(ours["pos"][k]))))
    m = valid & np.isfinite(err)

    def rms(x, sel):
        return 100 * float(np.sqrt(np.mean(x[sel] ** 2))) if sel.any() else float("nan")

    out = dict(breaks=breaks, position_rms_cm=rms(err, m), stay_put_rms_cm=rms(stay, m))
    if ours.get("reliable") is not None:
        r = m & ours["reliable"]
        out.update(position_reliable_pct=100.0 * float(r.sum()) / max(1, int(m.sum())),
                   position_rms_reliable_cm=rms(err, r), stay_put_rms_reliable_cm=rms(stay, r))
    return out


def excerpt_of(comments):
    """(a, b) sample range of the original trial a converted file holds, or None for all."""
    for c in comments:
        m = re.search(r"samples (\d+)\.\.(\d+) of \d+", c)
        if m and c.startswith("source:"):
            return int(m.group(1)), int(m.group(2))
    return None


def groups_of(comments, name):
    """BROAD's groups for a trial, from the truth file's `groups:` line."""
    for c in comments:
        if c.startswith("groups:"):
            return c.split(":", 1)[1].split()
    raise BroadError(f"{name}: the truth file names no groups (convert it again)")


def evaluate_trial(job):
    """Everything for one trial (run in a worker process)."""
    name, raw_path, truth_path, binary, force_flag, broad, workdir = job
    started = time.monotonic()
    raw = read_raw_csv(raw_path)
    truth = read_truth_csv(truth_path)
    t = raw["t"]
    if len(t) != len(truth["t"]) or np.max(np.abs(t - truth["t"])) > 1e-6:
        raise BroadError(f"{name}: the raw stream and its truth file disagree on the samples")
    ts = sample_period(t)
    number = int(name.split("_", 1)[0])
    valid = np.isfinite(truth["quat"]).all(axis=1)
    first = int(np.argmax(valid)) if valid.any() else 0
    window = np.flatnonzero(valid & (t >= t[first]) & (t < t[first] + HEADING_WINDOW_S))

    result = dict(name=name, number=number, held_out=number % 3 == 0,
                  groups=groups_of(truth["comments"], name), samples=len(t), seconds=len(t) * ts,
                  optical_missing=int((~valid).sum()), estimators={}, timing_s={})
    gyro_sat, accel_sat = saturated_counts(raw["gyro_counts"], raw["accel_counts"])
    result["saturated"] = dict(gyro=int(gyro_sat.sum()), accel=int(accel_sat.sum()),
                               any=int((gyro_sat | accel_sat).sum()))

    quats, flags = {}, {}
    for mode in ("live", "offline"):
        out = Path(workdir) / f"{name}.{mode}.poses.csv"
        poses, wall = run_glovetwin(binary, raw_path, mode, out, force_flag)
        ours = poses_on_samples(poses, t)
        key = f"ours_{mode}"
        quats[key], flags[key] = ours["quat"], ours["still"]
        result["timing_s"][key] = wall
        scores = orientation_scores(ours["quat"], truth, window)
        scores.update(rest_scores(ours["still"], truth, t))
        scores.update(position_scores(ours, math.radians(scores["heading_offset_deg"]),
                                      truth, t))
        scores["pose_rows"] = ours["rows"]
        result["estimators"][key] = scores
    gyr, acc = raw["gyr"], raw["acc"]
    tick = time.monotonic()
    quats["vqf"], flags["vqf"] = run_vqf(gyr, acc, ts)
    quats["offline_vqf"], flags["offline_vqf"] = run_offline_vqf(gyr, acc, ts)
    quats["imufusion"] = run_imufusion(gyr, acc, ts, recommended=False)
    quats["imufusion_recommended"] = run_imufusion(gyr, acc, ts, recommended=True)
    if broad is not None:
        data = BroadSource(broad).load(name)
        a, b = excerpt_of(raw["comments"]) or (0, len(data["movement"]))
        if b - a != len(t):
            raise BroadError(f"{name}: {len(t)} samples but BROAD's excerpt {a}..{b}")
        quats["vqf_float"], flags["vqf_float"] = run_vqf(data["imu_gyr"][a:b],
                                                         data["imu_acc"][a:b], ts)
    result["timing_s"]["python_estimators"] = time.monotonic() - tick
    for key in ESTIMATORS[2:]:
        if key not in quats:
            continue
        scores = orientation_scores(quats[key], truth, window)
        if key in flags:
            scores.update(rest_scores(flags[key], truth, t))
        result["estimators"][key] = scores
    result["timing_s"]["total"] = time.monotonic() - started
    return result


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------

GROUPS = (
    ("all trials", lambda r: True),
    ("undisturbed rotation", lambda r: {"undisturbed", "rotation"} <= set(r["groups"])),
    ("undisturbed translation", lambda r: {"undisturbed", "translation"} <= set(r["groups"])),
    ("combined", lambda r: "combined" in r["groups"]),
    ("trial 21", lambda r: r["number"] == 21),
    ("undisturbed with breaks", lambda r: {"undisturbed", "with_breaks"} <= set(r["groups"])),
    ("disturbed (tapping, vibration, magnets)", lambda r: "disturbed" in r["groups"]),
    ("  tapping", lambda r: "tapping" in r["groups"]),
    ("  vibration", lambda r: "vibration" in r["groups"]),
    ("  stationary magnet", lambda r: "stationary_magnet" in r["groups"]),
    ("  attached magnet", lambda r: "attached_magnet" in r["groups"]),
)
SETS = (("all", lambda r: True), ("tuning", lambda r: not r["held_out"]),
        ("held-out", lambda r: r["held_out"]))


def nanmean(values):
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else float("nan")


def nanmedian(values):
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else float("nan")


def summarise(trials):
    """Per group and set: means of the per-trial scores, medians of the break-end errors."""
    out = []
    for set_name, in_set in SETS:
        for group, in_group in GROUPS:
            rows = [r for r in trials if in_set(r) and in_group(r)]
            if not rows:
                continue
            s = dict(set=set_name, group=group.strip(), trials=[r["name"] for r in rows],
                     estimators={})
            for key in ESTIMATORS:
                present = [r["estimators"][key] for r in rows if key in r["estimators"]]
                if not present:
                    continue
                e = {m: nanmean([p.get(m) for p in present]) for m in (
                    "inclination_rmse_deg", "heading_rmse_deg", "total_rmse_deg",
                    "rest_recognised_pct", "false_still_pct", "position_rms_cm",
                    "stay_put_rms_cm", "position_reliable_pct", "position_rms_reliable_cm",
                    "stay_put_rms_reliable_cm") if any(m in p for p in present)}
                if any("breaks" in p for p in present):
                    brk = [b for p in present for b in p["breaks"] if b["kind"] == "break"]
                    fin = [b for p in present for b in p["breaks"] if b["kind"] == "final"]
                    e["breaks"] = len(brk)
                    e["break_end_error_median_cm"] = nanmedian([b["error_cm"] for b in brk])
                    e["break_end_stay_put_median_cm"] = nanmedian(
                        [b["stay_put_cm"] for b in brk])
                    e["final_rest_error_median_cm"] = nanmedian([b["error_cm"] for b in fin])
                    e["final_rest_stay_put_median_cm"] = nanmedian(
                        [b["stay_put_cm"] for b in fin])
                s["estimators"][key] = e
            s["saturated"] = {k: int(sum(r["saturated"][k] for r in rows))
                              for k in ("gyro", "accel", "any")}
            out.append(s)
    return out


def fmt(x, digits=2):
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def markdown(summary, trials, per_trial):
    """The report's tables."""
    keys = [k for k in ESTIMATORS if any(k in s["estimators"] for s in summary)]
    lines = []

    def table(title, cols, rows):
        lines.extend([f"### {title}", "", "| " + " | ".join(cols) + " |",
                      "|" + "---|" * len(cols)])
        lines.extend("| " + " | ".join(r) + " |" for r in rows)
        lines.append("")

    def get(s, key, metric):
        return s["estimators"].get(key, {}).get(metric)

    head = ["set", "group", "n"]
    base = [[s["set"], s["group"], str(len(s["trials"]))] for s in summary]
    table("Inclination RMSE (°), BROAD metric over movement samples, mean over trials",
          head + [LABELS[k] for k in keys],
          [b + [fmt(get(s, k, "inclination_rmse_deg")) for k in keys]
           for b, s in zip(base, summary)])
    table("Heading RMSE (°), each estimator's frame turned to the optical heading over the "
          "first second of optical data, mean over trials",
          head + [LABELS[k] for k in keys],
          [b + [fmt(get(s, k, "heading_rmse_deg")) for k in keys]
           for b, s in zip(base, summary)])
    rest_keys = [k for k in ("ours_live", "ours_offline", "vqf", "offline_vqf") if k in keys]
    table("Rest (%, mean over trials) and position (cm)",
          head + [f"rest recognised: {LABELS[k]}" for k in rest_keys]
          + [f"false still: {LABELS[k]}" for k in rest_keys]
          + ["breaks", "break-end error, median: live / offline / stay put",
             "final-rest error, median: live / offline / stay put",
             "position RMS, mean: live / offline / stay put",
             "position_reliable %: live / offline",
             "position RMS where reliable: live / offline (stay put: live's / offline's samples)",
             "saturated samples (gyro / accel)"],
          [b + [fmt(get(s, k, "rest_recognised_pct"), 1) for k in rest_keys]
           + [fmt(get(s, k, "false_still_pct"), 1) for k in rest_keys]
           + [str(get(s, "ours_live", "breaks") or 0),
              f"{fmt(get(s, 'ours_live', 'break_end_error_median_cm'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'break_end_error_median_cm'), 1)} / "
              f"{fmt(get(s, 'ours_live', 'break_end_stay_put_median_cm'), 1)}",
              f"{fmt(get(s, 'ours_live', 'final_rest_error_median_cm'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'final_rest_error_median_cm'), 1)} / "
              f"{fmt(get(s, 'ours_live', 'final_rest_stay_put_median_cm'), 1)}",
              f"{fmt(get(s, 'ours_live', 'position_rms_cm'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'position_rms_cm'), 1)} / "
              f"{fmt(get(s, 'ours_live', 'stay_put_rms_cm'), 1)}",
              f"{fmt(get(s, 'ours_live', 'position_reliable_pct'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'position_reliable_pct'), 1)}",
              f"{fmt(get(s, 'ours_live', 'position_rms_reliable_cm'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'position_rms_reliable_cm'), 1)} "
              f"({fmt(get(s, 'ours_live', 'stay_put_rms_reliable_cm'), 1)} / "
              f"{fmt(get(s, 'ours_offline', 'stay_put_rms_reliable_cm'), 1)})",
              f"{s['saturated']['gyro']} / {s['saturated']['accel']}"]
           for b, s in zip(base, summary)])
    if per_trial:
        rows = []
        for r in trials:
            e = r["estimators"]
            live, off = e["ours_live"], e["ours_offline"]
            brk = [b["error_cm"] for b in live["breaks"] if b["kind"] == "break"]
            rows.append([r["name"], "held-out" if r["held_out"] else "tuning"]
                        + [fmt(e[k]["inclination_rmse_deg"]) if k in e else "–" for k in keys]
                        + [fmt(live["heading_rmse_deg"]), fmt(e["vqf"]["heading_rmse_deg"]),
                           fmt(live["rest_recognised_pct"], 1), fmt(off["rest_recognised_pct"], 1),
                           fmt(e["vqf"]["rest_recognised_pct"], 1),
                           fmt(live["false_still_pct"], 1), fmt(e["vqf"]["false_still_pct"], 1),
                           " ".join(fmt(x, 1) for x in brk) or "–",
                           f"{fmt(live['position_rms_cm'], 1)} / {fmt(off['position_rms_cm'], 1)}"
                           f" / {fmt(live['stay_put_rms_cm'], 1)}",
                           fmt(live.get("position_reliable_pct"), 1),
                           f"{r['saturated']['gyro']} / {r['saturated']['accel']}",
                           str(r["optical_missing"])])
        table("Per trial",
              ["trial", "set"] + [f"incl. {LABELS[k]}" for k in keys]
              + ["heading: live", "heading: VQF", "rest rec.: live", "rest rec.: offline",
                 "rest rec.: VQF", "false still: live", "false still: VQF",
                 "break-end errors, live (cm)", "pos. RMS live / offline / stay put (cm)",
                 "position_reliable %: live", "saturated gyro / accel",
                 "optical NaN samples"],
              rows)
    return "\n".join(lines)


def clean(obj):
    """JSON-safe copy: numpy scalars to Python, NaN/inf to null."""
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def find_trials(data_dir, selectors):
    """[(name, raw path, truth path)] of the converted trials in `data_dir` (all, or those
    `selectors` name by number or full name)."""
    found = {}
    for raw in sorted(Path(data_dir).glob("*.raw.csv")):
        name = raw.name[: -len(".raw.csv")]
        truth = raw.with_name(f"{name}.truth.csv")
        if not re.match(r"^\d+_", name):
            continue
        if not truth.is_file():
            raise BroadError(f"{raw} has no truth file {truth.name}")
        found[name] = (name, raw, truth)
    if not found:
        raise BroadError(f"{data_dir}: no converted trials (*.raw.csv); run convert.py first")
    if not selectors:
        return list(found.values())
    chosen = []
    for sel in selectors:
        match = [v for n, v in found.items()
                 if n == sel or (sel.isdigit() and int(n.split("_", 1)[0]) == int(sel))]
        if not match:
            raise BroadError(f"trial {sel}: not converted in {data_dir}")
        chosen.extend(m for m in match if m not in chosen)
    return chosen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, type=Path, help="directory convert.py wrote")
    ap.add_argument("--glovetwin", required=True, type=Path, help="the glovetwin binary")
    ap.add_argument("--trials", nargs="*", default=[], help="trial numbers or names")
    ap.add_argument("--broad", type=Path, default=None,
                    help="BROAD copy: also run VQF 6D on its original float samples")
    ap.add_argument("--json", type=Path, default=None, help="write every number here")
    ap.add_argument("--per-trial", action="store_true", help="also print a row per trial")
    ap.add_argument("--jobs", type=int, default=2, help="trials evaluated at once (default 2)")
    ap.add_argument("--keep-poses", type=Path, default=None,
                    help="keep glovetwin's poses CSVs in this directory (default: a temp dir)")
    args = ap.parse_args(argv)
    started = time.monotonic()
    try:
        if not args.glovetwin.is_file() or not os.access(args.glovetwin, os.X_OK):
            raise BroadError(f"{args.glovetwin}: not an executable file")
        jobs_in = find_trials(args.data, args.trials)
        if args.broad is not None:
            BroadSource(args.broad)  # fail early on a bad path
        with tempfile.TemporaryDirectory(prefix="broad-eval-") as tmp:
            # Run a copy, so a rebuild during the run cannot mix two binaries.
            binary = Path(tmp) / "glovetwin"
            shutil.copy2(args.glovetwin, binary)
            digest = hashlib.sha256(binary.read_bytes()).hexdigest()
            built = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(binary.stat().st_mtime))
            force_flag = glovetwin_has_force(str(binary))
            workdir = args.keep_poses or Path(tmp)
            Path(workdir).mkdir(parents=True, exist_ok=True)
            jobs = [(n, r, t, str(binary), force_flag,
                     str(args.broad) if args.broad else None, str(workdir))
                    for n, r, t in jobs_in]
            if args.jobs > 1:
                with ProcessPoolExecutor(max_workers=args.jobs) as pool:
                    results = list(pool.map(evaluate_trial, jobs))
            else:
                results = [evaluate_trial(j) for j in jobs]
        results.sort(key=lambda r: r["number"])
        summary = summarise(results)
        elapsed = time.monotonic() - started
        print(f"## glovetwin on BROAD ({len(results)} trials; held out: trials whose number is "
              "divisible by 3)\n")
        print(f"glovetwin: {args.glovetwin} (sha256 {digest[:16]}, modified {built}); estimator "
              f"full; `--force` {'passed' if force_flag else 'not available'}\n")
        print(markdown(summary, results, args.per_trial))
        print(f"{len(results)} trials in {elapsed:.0f} s with {args.jobs} jobs; glovetwin live "
              f"{sum(r['timing_s']['ours_live'] for r in results):.0f} s, offline "
              f"{sum(r['timing_s']['ours_offline'] for r in results):.0f} s, python estimators "
              f"{sum(r['timing_s']['python_estimators'] for r in results):.0f} s (summed over "
              "trials)")
        if args.json:
            meta = dict(glovetwin=str(args.glovetwin), sha256=digest, modified=built,
                        data=str(args.data), broad=str(args.broad) if args.broad else None,
                        held_out_rule="trial number divisible by 3",
                        rest_skip_s=REST_SKIP_S, break_min_rest_s=BREAK_MIN_REST_S,
                        heading_window_s=HEADING_WINDOW_S, elapsed_s=elapsed,
                        position_error=("|ours - optical displacement from the first optical "
                                        "sample, turned into our start frame by the heading "
                                        "offset of our orientation over the first second|"),
                        labels=LABELS)
            args.json.write_text(json.dumps(clean(dict(meta=meta, summary=summary,
                                                       trials=results)), indent=1) + "\n")
    except BroadError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
