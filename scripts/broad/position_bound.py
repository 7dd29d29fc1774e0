#!/usr/bin/env python3
"""How well any 6D strapdown estimate could follow BROAD's position, given oracle help.

    python3 scripts/broad/position_bound.py --data DIR [--trials 14 18 ...]

For each converted trial with breaks (what scripts/broad/convert.py wrote into DIR), the
accelerometer is turned into the earth frame by a chosen orientation, gravity (its mean over
the rests) is taken off, and the result is integrated twice. Every help a real-time or offline
estimator could have is given, and more:

- the rests are the optical truth's (`rest` column), not detected;
- each motion between two rests is de-drifted after the fact: its velocity error, known to be
  zero at both ends, is taken off as a linear ramp (a constant acceleration error, removed
  exactly);
- the orientation is either offline VQF 6D's (`offlineVQF`, the best 6D filter on BROAD) or the
  optical one (`opt`), on the same samples;
- for offline VQF, the heading of its frame is fitted to the optical positions by least squares.

What it prints, per trial and as means: the position RMS against the optical displacement from
the start, beside "stay put" (an estimate that never leaves the start point), over every sample
with optical data. BROAD's motions last 20-30 s between breaks; this measures what is left of
strapdown over that long. It is the bound quoted in docs/real-imu.md.
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np
import vqf
from scipy.spatial.transform import Rotation

from broad_io import BroadError, read_raw_csv, read_truth_csv, sample_period


def optical_orientation(quat):
    """The optical orientation (wxyz) with occluded samples held at the last seen one (the
    first seen one before any)."""
    ok = np.isfinite(quat).all(axis=1)
    if not ok.any():
        raise BroadError("no optical orientation in the trial")
    idx = np.maximum.accumulate(np.where(ok, np.arange(len(quat)), 0))
    q = quat[idx]
    q[~ok & (idx == 0)] = quat[int(np.argmax(ok))]
    return q


def integrate(lin, rest, ts):
    """Positions from earth-frame linear acceleration: zero velocity at every rest, each motion
    closed by a rest de-drifted by a linear velocity ramp."""
    pos = np.zeros_like(lin)
    p = np.zeros(3)
    n, i = len(lin), 0
    while i < n:
        if rest[i]:
            pos[i] = p
            i += 1
            continue
        s = i
        while i < n and not rest[i]:
            i += 1
        vel = np.cumsum(lin[s:i], axis=0) * ts
        if i < n:
            steps = np.arange(1, i - s + 1) / (i - s)
            vel -= np.outer(steps, vel[-1])
        seg = p + np.cumsum(vel, axis=0) * ts
        pos[s:i] = seg
        p = seg[-1]
    return pos


def fit_heading(ours, truth, valid):
    """`ours` (N×3) turned about z by the angle that best matches `truth` over the `valid`
    samples in least squares."""
    a, b = ours[valid, :2], truth[valid, :2]
    ang = math.atan2(float((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()), float((a * b).sum()))
    c, s = math.cos(ang), math.sin(ang)
    return ours @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def bound(raw, truth, source):
    """(position RMS, stay put RMS, motion lengths) in cm, cm, s for one trial."""
    ts = sample_period(raw["t"])
    if source == "opt":
        q = optical_orientation(truth["quat"])
    else:
        gyr = np.ascontiguousarray(raw["gyr"])
        acc = np.ascontiguousarray(raw["acc"])
        q = vqf.offlineVQF(gyr, acc, None, ts)["quat6D"]
    earth = Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(raw["acc"])
    rest = truth["rest"]
    lin = earth - earth[rest].mean(axis=0)
    lin[rest] = 0.0
    pos = integrate(lin, rest, ts)
    valid = np.isfinite(truth["pos"]).all(axis=1)
    disp = truth["pos"] - truth["pos"][int(np.argmax(valid))]
    if source != "opt":
        pos = fit_heading(pos, disp, valid) if valid.any() else pos
    err = np.linalg.norm(pos - disp, axis=1)[valid]
    stay = np.linalg.norm(disp, axis=1)[valid]
    edges = np.diff(np.concatenate([[0], (~rest).astype(np.int8), [0]]))
    lengths = (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)) * ts
    rms = lambda x: 100.0 * float(np.sqrt(np.mean(x**2)))  # noqa: E731
    return rms(err), rms(stay), lengths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, type=Path, help="directory convert.py wrote")
    ap.add_argument("--trials", nargs="*", default=[], help="trial numbers (default: all with breaks)")
    args = ap.parse_args(argv)
    names = sorted(p.name[: -len(".raw.csv")] for p in args.data.glob("*_with_breaks_*.raw.csv"))
    if args.trials:
        names = [n for n in names if n[:2] in {t.zfill(2) for t in args.trials}]
    if not names:
        print(f"position_bound: no trials with breaks in {args.data}", file=sys.stderr)
        return 1
    print("| trial | motions | longest | offline VQF | optical orientation | stay put |")
    print("|---|---|---|---|---|---|")
    sums = np.zeros(3)
    for name in names:
        try:
            raw = read_raw_csv(args.data / f"{name}.raw.csv")
            truth = read_truth_csv(args.data / f"{name}.truth.csv")
            vqf_rms, stay, lengths = bound(raw, truth, "vqf")
            opt_rms, _, _ = bound(raw, truth, "opt")
        except BroadError as e:
            print(f"position_bound: {name}: {e}", file=sys.stderr)
            return 1
        sums += (vqf_rms, opt_rms, stay)
        print(f"| {name} | {len(lengths)} | {lengths.max():.0f} s | {vqf_rms:.1f} cm | "
              f"{opt_rms:.1f} cm | {stay:.1f} cm |")
    m = sums / len(names)
    print(f"| mean of {len(names)} | | | {m[0]:.1f} cm | {m[1]:.1f} cm | {m[2]:.1f} cm |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
