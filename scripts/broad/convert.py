#!/usr/bin/env python3
"""Converts BROAD trials to glovetwin's raw stream (profile imu6) and a truth file.

    python3 scripts/broad/convert.py --broad /path/to/broad --out DIR [--trials 05 14 ...]
        [--start S] [--duration D] [--force]

For each trial writes DIR/NN_name.raw.csv (t,phase,clock_ms,gx,gy,gz,ax,ay,az: imu6 counts,
BROAD's IMU axes unchanged) and DIR/NN_name.truth.csv (t,qw,qx,qy,qz,px,py,pz,movement,rest:
BROAD's optical orientation w.r.t. ENU and position, its movement mask, and a rest flag derived
from the optical data). `--broad` is a BROAD checkout (a directory with data_hdf5/ or data_mat/),
either folder itself, or a git directory (a bare mirror is read with `git show`).

BROAD dataset (Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, doi:10.3390/data6070072),
CC BY 4.0, https://github.com/dlaidig/broad.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

from broad_io import (ATTRIBUTION, BroadError, BroadSource, quantise_imu6, raw_csv_text,
                      truth_csv_text, write_text)

REST_RATE = 0.1
"""Optical angular rate below which the IMU may be at rest (rad/s)."""
REST_SPEED = 0.01
"""Optical speed below which the IMU may be at rest (m/s)."""
REST_HOLD = 0.5
"""How long both must hold without a break for the samples to count as rest (s)."""
REST_DIFF_HALF = 0.05
"""Half-width of the central differences that give the optical rate and speed (s): wide enough
to average the cameras' noise (about 0.1 mm, 0.01°) down well below the thresholds."""

REST_RULE = (
    f"rest = optical angular rate < {REST_RATE} rad/s and speed < {REST_SPEED} m/s (central "
    f"differences over +-{REST_DIFF_HALF} s), held without a break for >= {REST_HOLD} s; "
    "a sample without optical data (or next to one) is not rest"
)


def runs(mask):
    """(start, end) index pairs of the True runs of a boolean array (end exclusive)."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def quat_conj(q):
    """Conjugate of wxyz quaternions (N×4)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_mul(a, b):
    """Row-wise product of wxyz quaternions (N×4)."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ], axis=1)


def optical_rate_speed(quat, pos, fs):
    """Optical angular rate (rad/s) and speed (m/s) per sample by central differences over
    ±REST_DIFF_HALF; NaN at the ends and wherever a sample involved is NaN."""
    n = len(quat)
    h = max(1, int(round(REST_DIFF_HALF * fs)))
    rate = np.full(n, np.nan)
    speed = np.full(n, np.nan)
    if n > 2 * h:
        rel = quat_mul(quat_conj(quat[:-2 * h]), quat[2 * h:])
        norm = np.linalg.norm(rel, axis=1)
        angle = 2.0 * np.arccos(np.clip(np.abs(rel[:, 0]) / norm, 0.0, 1.0))
        rate[h:-h] = angle * fs / (2 * h)
        speed[h:-h] = np.linalg.norm(pos[2 * h:] - pos[:-2 * h], axis=1) * fs / (2 * h)
    return rate, speed


def optical_rest(quat, pos, fs):
    """The rest flag (see REST_RULE) for a whole trial."""
    rate, speed = optical_rate_speed(quat, pos, fs)
    with np.errstate(invalid="ignore"):
        quiet = (rate < REST_RATE) & (speed < REST_SPEED)  # NaN compares False
    rest = np.zeros(len(quat), bool)
    hold = int(round(REST_HOLD * fs))
    for a, b in runs(quiet):
        if b - a >= hold:
            rest[a:b] = True
    return rest


def excerpt_range(n, fs, start, duration):
    """Sample indices [a, b) for --start/--duration (seconds from the trial's first sample)."""
    a = int(round(start * fs)) if start else 0
    if a < 0 or a >= n:
        raise BroadError(f"--start {start} s is outside the trial ({n / fs:.1f} s long)")
    b = n if duration is None else min(n, a + int(round(duration * fs)))
    if b - a < 2:
        raise BroadError(f"--duration {duration} s leaves fewer than two samples")
    return a, b


def convert_trial(source, name, out_dir, start, duration, force):
    """Converts one trial; returns a summary dict (for printing)."""
    raw_path = out_dir / f"{name}.raw.csv"
    truth_path = out_dir / f"{name}.truth.csv"
    for p in (raw_path, truth_path):
        if p.exists() and not force:
            raise BroadError(f"{p} exists (pass --force to replace it)")
    data = source.load(name)
    fs = data["sampling_rate"]
    n = len(data["movement"])
    rest_full = optical_rest(data["opt_quat"], data["opt_pos"], fs)
    a, b = excerpt_range(n, fs, start, duration)
    sl = slice(a, b)
    gyro, accel, gyro_sat, accel_sat = quantise_imu6(data["imu_gyr"][sl], data["imu_acc"][sl])
    t = np.arange(b - a) / fs
    quat, pos = data["opt_quat"][sl], data["opt_pos"][sl]
    movement, rest = data["movement"][sl], rest_full[sl]
    nan_rows = np.isnan(quat).any(axis=1) | np.isnan(pos).any(axis=1)

    span = (f"samples {a}..{b} of {n} (t = 0 at trial time {a / fs:.4f} s, {(b - a) / fs:.3f} s)"
            if (a, b) != (0, n) else f"all {n} samples ({n / fs:.3f} s)")
    common = [
        f"source: BROAD trial {name} ({data['file']}), {span}, {fs:.6f} Hz",
        ATTRIBUTION,
        f"read from {source.description}",
    ]
    raw_comments = common + [
        "imu6 counts: gyro round(rad/s * 16.4 * 180/pi) clipped to +-2000 deg/s and +-32767, "
        "accel round(m/s^2 * 4096 / 9.80665) clipped to +-8 g and [-32768, 32767]; "
        "axes are BROAD's IMU axes unchanged; magnetometer dropped",
        f"saturated samples: gyro {int(gyro_sat.sum())}, accel {int(accel_sat.sum())}",
    ]
    info = source.trial_info()["trials"].get(name, {})
    truth_comments = common + [
        f"groups: {' '.join(info.get('groups', []))}",
        f"description: {info.get('description', '')}",
        "qw..qz: optical IMU orientation w.r.t. ENU (BROAD opt_quat, already aligned to the IMU); "
        "px..pz: optical position (m, BROAD opt_pos); empty where the markers were occluded",
        "movement: BROAD's mask of the samples its error metric counts",
        REST_RULE,
    ]
    write_text(raw_path, raw_csv_text(raw_comments, t, gyro, accel), force)
    write_text(truth_path, truth_csv_text(truth_comments, t, quat, pos, movement, rest), force)
    return dict(
        name=name, samples=b - a, seconds=(b - a) / fs, gyro_sat=int(gyro_sat.sum()),
        accel_sat=int(accel_sat.sum()), nan=int(nan_rows.sum()), rest=float(rest.mean()),
        movement=float(movement.mean()), rest_in_movement=int((rest & movement).sum()),
        still_not_rest=int((~movement & ~rest & ~nan_rows).sum()),
        raw_bytes=raw_path.stat().st_size, truth_bytes=truth_path.stat().st_size,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--broad", required=True, type=Path,
                    help="BROAD checkout, its data_hdf5/ folder, or a git directory of it")
    ap.add_argument("--out", required=True, type=Path, help="output directory (created)")
    ap.add_argument("--trials", nargs="*", default=[],
                    help="trial numbers (05 14 ...) or names; default: every trial with data")
    ap.add_argument("--start", type=float, default=0.0,
                    help="excerpt start (s from the trial's first sample)")
    ap.add_argument("--duration", type=float, default=None, help="excerpt length (s)")
    ap.add_argument("--force", action="store_true", help="replace existing output files")
    args = ap.parse_args(argv)
    try:
        source = BroadSource(args.broad)
        names = source.resolve(args.trials)
        if not args.force:
            for name in names:
                for suffix in (".raw.csv", ".truth.csv"):
                    p = args.out / f"{name}{suffix}"
                    if p.exists():
                        raise BroadError(f"{p} exists (pass --force to replace it)")
        args.out.mkdir(parents=True, exist_ok=True)
        print("| trial | samples | s | gyro sat | accel sat | optical NaN | movement % | rest % "
              "| rest∧movement | ¬movement∧¬rest | raw MB | truth MB |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name in names:
            s = convert_trial(source, name, args.out, args.start, args.duration, args.force)
            print(f"| {s['name']} | {s['samples']} | {s['seconds']:.1f} | {s['gyro_sat']} "
                  f"| {s['accel_sat']} | {s['nan']} | {100 * s['movement']:.1f} "
                  f"| {100 * s['rest']:.1f} | {s['rest_in_movement']} | {s['still_not_rest']} "
                  f"| {s['raw_bytes'] / 1e6:.2f} | {s['truth_bytes'] / 1e6:.2f} |", flush=True)
    except BroadError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
