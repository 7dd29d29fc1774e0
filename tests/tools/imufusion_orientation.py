#!/usr/bin/env python3
"""Orientation of a glove stream by x-io Fusion (the `imufusion` package), an independent AHRS,
scored against the stream's truth: the anchor tests/suite/imufusion.rs holds glovetwin's `full`
estimator to.

    python3 -m pip install imufusion==1.3.3
    glovetwin glove synthesize motion-60s --out m.csv --truth m.truth.csv --si-out m.si.csv
    python3 tests/tools/imufusion_orientation.py m.si.csv m.truth.csv --from 3.0

Fusion's own recommended settings (gain 0.5, acceleration rejection 10°, recovery after 5 s,
its gyro bias estimator); no magnetometer, so heading starts at 0 as glovetwin's start frame
does. Prints JSON: the RMS and largest angle between estimate and truth (°) over samples at or
after --from seconds.
"""
import argparse
import csv
import json
import math

import imufusion
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("si_csv")
    ap.add_argument("truth_csv")
    ap.add_argument("--from", dest="start", type=float, default=0.0)
    ap.add_argument("--rate", type=float, default=200.0)
    args = ap.parse_args()

    with open(args.si_csv) as f:
        samples = [[float(x) for x in row] for row in list(csv.reader(f))[1:]]
    with open(args.truth_csv) as f:
        rows = list(csv.reader(f))[1:]
        truth = [(float(r[0]), [float(r[10]), float(r[7]), float(r[8]), float(r[9])]) for r in rows]
    if len(samples) != len(truth):
        raise SystemExit(f"{len(samples)} samples but {len(truth)} truth rows")

    settings = imufusion.AhrsSettings()
    settings.convention = imufusion.CONVENTION_NWU
    settings.gain = 0.5
    settings.gyroscope_range = 2000.0
    settings.acceleration_rejection = 10.0
    settings.rejection_timeout = int(5 * args.rate)
    settings.sample_rate = args.rate
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(settings)
    bias_settings = imufusion.BiasSettings()
    bias_settings.sample_rate = args.rate
    bias = imufusion.Bias()
    bias.set_settings(bias_settings)

    g = 9.80665
    sq, n, worst, last_t = 0.0, 0, 0.0, None
    for (t, gx, gy, gz, ax, ay, az), (tt, q_true) in zip(samples, truth):
        if abs(t - tt) > 1e-6:
            raise SystemExit(f"sample at {t} s but truth at {tt} s")
        if last_t is not None and t > last_t:
            ahrs.set_sample_period(t - last_t)
        last_t = t
        gyro = np.degrees(np.array([gx, gy, gz]))
        accel = np.array([ax, ay, az]) / g
        ahrs.update_no_magnetometer(bias.update(gyro), accel)
        if t < args.start:
            continue
        q = ahrs.get_quaternion()  # w, x, y, z
        dot = abs(sum(a * b for a, b in zip(q, q_true)))
        err = math.degrees(2.0 * math.acos(min(1.0, dot)))
        sq += err * err
        n += 1
        worst = max(worst, err)
    print(json.dumps({"rms_deg": math.sqrt(sq / max(n, 1)), "max_deg": worst, "samples": n}))


if __name__ == "__main__":
    main()
