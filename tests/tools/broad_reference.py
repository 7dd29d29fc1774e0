#!/usr/bin/env python3
r"""VQF 6D (the `vqf` package, default parameters) on a glovetwin raw stream: the reference a Rust
VQF port is checked against on the same samples.

    python3 -m pip install vqf==2.1.2
    python3 tests/tools/broad_reference.py \
        tests/fixtures/broad/05_undisturbed_slow_rotation_with_breaks_B.raw.csv out.json

Reads an imu6 stream (`t,phase,clock_ms,gx,gy,gz,ax,ay,az`, as scripts/broad/convert.py writes
it): gyro counts / (16.4 * 180/pi) → rad/s, accel counts / (4096 / 9.80665) → m/s², the sample
period Ts = (t[-1] - t[0]) / (N - 1) from the `t` column. Runs `vqf.VQF(Ts).updateBatch(gyr,
acc)` and writes JSON {"Ts": s, "every": 1, "samples": N, "quat6D": [[w,x,y,z], ...],
"restDetected": [0/1, ...], "bias": [[bx,by,bz], ...]} (bias in rad/s), one entry per sample
(every --every-th sample, if given, starting with the first); with --offline also
"offline_quat6D", `vqf.offlineVQF`'s 6D orientation of the same samples.
"""
import argparse
import json
import math
import sys

import numpy as np
import vqf

GYRO_PER_RAD_S = 16.4 * 180.0 / math.pi
ACCEL_PER_M_S2 = 4096.0 / 9.80665
HEADER = ["t", "phase", "clock_ms", "gx", "gy", "gz", "ax", "ay", "az"]


def read_stream(path):
    """(t, gyr rad/s, acc m/s²) of an imu6 raw stream."""
    profile, header, rows = None, None, []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                if header is None and line[1:].strip().startswith("profile "):
                    profile = line[1:].split()[1]
                continue
            fields = line.split(",")
            if header is None:
                header = fields
                if header[:9] != HEADER:
                    sys.exit(f"{path}:{n}: not a glovetwin raw stream header: {line}")
                continue
            try:
                rows.append([float(fields[0])] + [int(x) for x in fields[3:9]])
            except (ValueError, IndexError) as e:
                sys.exit(f"{path}:{n}: bad sample ({e})")
    if profile != "imu6":
        sys.exit(f"{path}: profile {profile!r}, expected imu6")
    if len(rows) < 2:
        sys.exit(f"{path}: fewer than two samples")
    a = np.array(rows)
    return a[:, 0], a[:, 1:4] / GYRO_PER_RAD_S, a[:, 4:7] / ACCEL_PER_M_S2


def main():
    ap = argparse.ArgumentParser(description="VQF 6D reference outputs for a raw imu6 stream")
    ap.add_argument("raw_csv")
    ap.add_argument("out_json")
    ap.add_argument("--every", type=int, default=1, help="keep every N-th sample's outputs")
    ap.add_argument("--offline", action="store_true", help="also offlineVQF's orientation")
    args = ap.parse_args()
    t, gyr, acc = read_stream(args.raw_csv)
    dt = np.diff(t)
    ts = float((t[-1] - t[0]) / (len(t) - 1))  # the file's times are rounded to 1 µs
    if np.max(np.abs(dt - ts)) > 1e-3 * ts:
        sys.exit(f"{args.raw_csv}: irregular sample times (VQF needs a fixed period)")
    out = vqf.VQF(ts).updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc))
    keep = slice(None, None, max(1, args.every))
    doc = {
        "Ts": ts,
        "every": max(1, args.every),
        "samples": len(t),
        "quat6D": out["quat6D"][keep].tolist(),
        "restDetected": out["restDetected"][keep].astype(int).tolist(),
        "bias": out["bias"][keep].tolist(),
    }
    if args.offline:
        off = vqf.offlineVQF(np.ascontiguousarray(gyr), np.ascontiguousarray(acc), None, ts)
        doc["offline_quat6D"] = off["quat6D"][keep].tolist()
    with open(args.out_json, "w") as f:
        json.dump(doc, f)
        f.write("\n")


if __name__ == "__main__":
    main()
