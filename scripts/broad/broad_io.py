"""Shared helpers for the BROAD scripts: finding and loading trials, the imu6 quantisation, and
reading and writing glovetwin's raw stream and the converted truth files.

BROAD (Laidig, Caruso, Cereatti, Seel, "BROAD - A Benchmark for Robust Inertial Orientation
Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072) is published under CC BY 4.0 at
https://github.com/dlaidig/broad. Nothing of the dataset is stored here; the scripts read a copy
the user provides: a plain checkout (or a download of its data_hdf5/ folder) or a git directory
(bare or not) read through `git show`.
"""
import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np

G = 9.80665
"""Standard gravity (m/s²), as glovetwin's imu6 profile uses it."""

GYRO_PER_RAD_S = 16.4 * 180.0 / math.pi
"""imu6 gyro counts per rad/s (16.4 LSB per °/s)."""
ACCEL_PER_M_S2 = 4096.0 / G
"""imu6 accelerometer counts per m/s² (4096 LSB per g)."""
GYRO_RANGE = math.radians(2000.0)
"""imu6 gyro range (rad/s): readings clip there (and at the 16-bit count limit)."""
ACCEL_RANGE = 8.0 * G
"""imu6 accelerometer range (m/s²)."""
COUNT_MIN, COUNT_MAX = -32768, 32767
"""Signed 16-bit count range."""

ATTRIBUTION = (
    "BROAD dataset (Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, "
    "doi:10.3390/data6070072), CC BY 4.0, converted to glovetwin's raw format"
)

RAW_HEADER = "t,phase,clock_ms,gx,gy,gz,ax,ay,az"
TRUTH_HEADER = "t,qw,qx,qy,qz,px,py,pz,movement,rest"

DATA_FOLDERS = ("data_hdf5", "data_mat")


class BroadError(Exception):
    """A problem with the BROAD copy or a converted file, reported to the user as is."""


# --------------------------------------------------------------------------------------------
# The BROAD copy
# --------------------------------------------------------------------------------------------


class BroadSource:
    """A copy of BROAD: a directory holding data_hdf5/ (and/or data_mat/), a directory that is
    itself the data_hdf5/ (or data_mat/) folder, or a git directory (bare mirror or clone) whose
    HEAD is read with `git show` (its blobs may be missing: such trials count as absent)."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise BroadError(f"{self.path}: no such file or directory")
        self._git = None
        self._info = None
        self._folders = {}
        for folder in DATA_FOLDERS:
            if (self.path / folder).is_dir():
                self._folders[folder] = self.path / folder
        if not self._folders and (self.path / "trials.json").is_file():
            # The user pointed at data_hdf5/ or data_mat/ itself.
            kind = "data_mat" if any(self.path.glob("*.mat")) else "data_hdf5"
            self._folders[kind] = self.path
        if not self._folders:
            if not self._is_git():
                raise BroadError(
                    f"{self.path}: neither a BROAD checkout (no data_hdf5/ or data_mat/ folder, "
                    "no trials.json) nor a git directory holding one"
                )
            self._git = self._git_listing()

    def _run_git(self, *args, binary=False):
        """Runs a git command on the copy; returns stdout (bytes if `binary`)."""
        proc = subprocess.run(
            ["git", "-C", str(self.path), *args], capture_output=True, check=False
        )
        if proc.returncode != 0:
            raise BroadError(
                f"git {' '.join(args)} in {self.path} failed: "
                f"{proc.stderr.decode(errors='replace').strip()}"
            )
        return proc.stdout if binary else proc.stdout.decode()

    def _is_git(self):
        try:
            self._run_git("rev-parse", "--git-dir")
            return True
        except (BroadError, FileNotFoundError):
            return False

    def _git_listing(self):
        """{path: present} for every file of HEAD under the data folders."""
        out = self._run_git("ls-tree", "-r", "-l", "HEAD", "--", *DATA_FOLDERS)
        listing = {}
        for line in out.splitlines():
            meta, path = line.split("\t", 1)
            size = meta.split()[3]
            # A blob the mirror lacks shows its size as "BAD" (or "-" for non-blobs).
            listing[path] = size.isdigit()
        return listing

    @property
    def description(self):
        """How the copy is read, for file headers."""
        if self._git is not None:
            rev = self._run_git("rev-parse", "HEAD").strip()
            return f"git commit {rev[:12]} of the BROAD repository"
        return "a plain copy of the BROAD repository's data folders"

    def _read(self, relpath):
        """Bytes of one file (relative to the dataset root, e.g. data_hdf5/x.hdf5)."""
        if self._git is not None:
            return self._run_git("show", f"HEAD:{relpath}", binary=True)
        folder, name = relpath.split("/", 1)
        return (self._folders[folder] / name).read_bytes()

    def _exists(self, relpath):
        if self._git is not None:
            return self._git.get(relpath, False)
        folder, name = relpath.split("/", 1)
        return folder in self._folders and (self._folders[folder] / name).is_file()

    def trial_info(self):
        """BROAD's trials.json: {'groups': [...], 'trials': {name: {'groups', 'description'}}}."""
        if self._info is not None:
            return self._info
        for folder in DATA_FOLDERS:
            if self._exists(f"{folder}/trials.json"):
                self._info = json.loads(self._read(f"{folder}/trials.json"))
                return self._info
        raise BroadError(f"{self.path}: no trials.json in data_hdf5/ or data_mat/")

    def data_file(self, name):
        """The file (relative path) holding trial `name`'s data, HDF5 preferred, or None."""
        for folder, ext in (("data_hdf5", "hdf5"), ("data_mat", "mat")):
            rel = f"{folder}/{name}.{ext}"
            if self._exists(rel):
                return rel
        return None

    def available(self):
        """Names of the trials whose data this copy holds, in order."""
        return [n for n in sorted(self.trial_info()["trials"]) if self.data_file(n)]

    def resolve(self, selectors):
        """Trial names for `selectors` (numbers like '05' or '5', or full names); all available
        trials when `selectors` is empty. A trial that is unknown or whose data is missing is an
        error naming it."""
        names = sorted(self.trial_info()["trials"])
        if not selectors:
            return self.available()
        chosen = []
        for sel in selectors:
            if sel in names:
                match = sel
            else:
                try:
                    number = int(sel)
                except ValueError:
                    raise BroadError(f"unknown trial '{sel}' (give its number, e.g. 05)") from None
                found = [n for n in names if int(n.split("_", 1)[0]) == number]
                if not found:
                    raise BroadError(f"BROAD has no trial {sel} (trials are 01..{len(names):02})")
                match = found[0]
            if not self.data_file(match):
                raise BroadError(
                    f"trial {match}: this copy of BROAD ({self.path}) holds no data for it "
                    "(neither data_hdf5/ nor data_mat/ has its file"
                    + (", or git lacks the blob)" if self._git is not None else ")")
                )
            if match not in chosen:
                chosen.append(match)
        return chosen

    def load(self, name):
        """Trial `name` as a dict of numpy arrays: imu_acc, imu_gyr, imu_mag (N×3), movement
        (bool N), opt_pos (N×3), opt_quat (N×4, wxyz), and sampling_rate (float, Hz), plus the
        file it came from."""
        rel = self.data_file(name)
        if rel is None:
            raise BroadError(f"trial {name}: no data in {self.path}")
        raw = self._read(rel)
        keys = ("imu_acc", "imu_gyr", "imu_mag", "opt_pos", "opt_quat", "movement")
        if rel.endswith(".hdf5"):
            import h5py

            with h5py.File(io.BytesIO(raw), "r") as f:
                data = {k: np.asarray(f[k]) for k in keys}
                fs = float(np.asarray(f.attrs["sampling_rate"]).squeeze())
        else:
            import scipy.io as spio

            mat = spio.loadmat(io.BytesIO(raw))
            data = {k: np.asarray(mat[k]) for k in keys}
            fs = float(np.asarray(mat["sampling_rate"]).squeeze())
        data["movement"] = data["movement"].reshape(-1).astype(bool)
        for k in keys[:5]:
            data[k] = np.ascontiguousarray(data[k], dtype=float)
        n = len(data["movement"])
        for k in keys[:5]:
            if data[k].shape[0] != n:
                raise BroadError(f"{rel}: {k} has {data[k].shape[0]} rows, movement {n}")
        data["sampling_rate"] = fs
        data["file"] = rel
        return data


# --------------------------------------------------------------------------------------------
# imu6 counts
# --------------------------------------------------------------------------------------------


def _round_half_away(x):
    """Rounds as Rust's f64::round does (half away from zero), not numpy's half-to-even."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def quantise_imu6(gyr, acc):
    """SI (rad/s, m/s²) → imu6 counts as glovetwin's SensorProfile::quantise gives them: clip to
    the range, round, clip to the 16-bit count range. Returns (gyro counts, accel counts,
    gyro-saturated mask, accel-saturated mask), the masks per sample (any axis at its limit or
    beyond)."""
    g = np.clip(_round_half_away(np.clip(gyr, -GYRO_RANGE, GYRO_RANGE) * GYRO_PER_RAD_S),
                COUNT_MIN, COUNT_MAX).astype(np.int64)
    a = np.clip(_round_half_away(np.clip(acc, -ACCEL_RANGE, ACCEL_RANGE) * ACCEL_PER_M_S2),
                COUNT_MIN, COUNT_MAX).astype(np.int64)
    gyro_sat = (np.abs(gyr) >= min(GYRO_RANGE, COUNT_MAX / GYRO_PER_RAD_S)).any(axis=1)
    accel_sat = (np.abs(acc) >= min(ACCEL_RANGE, COUNT_MAX / ACCEL_PER_M_S2)).any(axis=1)
    return g, a, gyro_sat, accel_sat


def counts_to_si(gyro_counts, accel_counts):
    """imu6 counts → (gyr rad/s, acc m/s²), as glovetwin's profile reads them."""
    return (np.asarray(gyro_counts, float) / GYRO_PER_RAD_S,
            np.asarray(accel_counts, float) / ACCEL_PER_M_S2)


def saturated_counts(gyro_counts, accel_counts):
    """Per-sample masks (gyro, accel): any axis at a count limit (what clipping leaves)."""
    gyro_lim = min(COUNT_MAX, int(_round_half_away(GYRO_RANGE * GYRO_PER_RAD_S)))
    accel_lim = min(COUNT_MAX, int(_round_half_away(ACCEL_RANGE * ACCEL_PER_M_S2)))
    return ((np.abs(gyro_counts) >= gyro_lim).any(axis=1),
            (np.abs(accel_counts) >= accel_lim).any(axis=1))


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


def format_time(t):
    """Sample times as short exact decimals (BROAD's 285.714 Hz period is 3.5 ms)."""
    return [repr(round(float(x), 6)) for x in t]


def _fmt(values, digits):
    """Floats with `digits` decimals; NaN → empty field."""
    return ["" if not math.isfinite(v) else f"{v:.{digits}f}" for v in values]


def write_text(path, text, force):
    """Writes `text` to `path`, refusing to replace an existing file unless `force`."""
    path = Path(path)
    if path.exists() and not force:
        raise BroadError(f"{path} exists (pass --force to replace it)")
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    tmp.replace(path)


def raw_csv_text(comments, t, gyro_counts, accel_counts):
    """glovetwin's raw stream (profile imu6): `# profile imu6`, the comment lines, the header
    and one `run` row per sample."""
    for c in comments:
        if "profile " in c:
            # glovetwin reads the profile from any comment line before the header.
            raise ValueError(f"comment line would be read as the sensor profile: {c!r}")
    lines = ["# profile imu6"] + [f"# {c}" for c in comments] + [RAW_HEADER]
    ts = format_time(t)
    g, a = gyro_counts, accel_counts
    lines += [
        f"{ts[i]},run,,{g[i, 0]},{g[i, 1]},{g[i, 2]},{a[i, 0]},{a[i, 1]},{a[i, 2]}"
        for i in range(len(ts))
    ]
    return "\n".join(lines) + "\n"


def truth_csv_text(comments, t, quat, pos, movement, rest):
    """The truth file: optical quaternion (wxyz, w.r.t. ENU) and position (m) as BROAD gives
    them, movement and rest flags; a NaN optical sample leaves its fields empty."""
    lines = [f"# {c}" for c in comments] + [TRUTH_HEADER]
    ts = format_time(t)
    cols = [_fmt(quat[:, k], 6) for k in range(4)] + [_fmt(pos[:, k], 5) for k in range(3)]
    mv = movement.astype(int)
    rs = rest.astype(int)
    lines += [
        ",".join([ts[i]] + [c[i] for c in cols] + [str(mv[i]), str(rs[i])])
        for i in range(len(ts))
    ]
    return "\n".join(lines) + "\n"


def _read_table(path):
    """(comment lines, header names, rows as lists of strings) of a CSV with `#` comments."""
    comments, header, rows = [], None, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                if header is None:
                    comments.append(line[1:].strip())
                continue
            if header is None:
                header = line.split(",")
                continue
            rows.append(line.split(","))
    if header is None:
        raise BroadError(f"{path}: no header line")
    return comments, header, rows


def read_raw_csv(path):
    """A converted raw stream: dict t (s), gyro_counts, accel_counts (N×3 int), gyr (rad/s),
    acc (m/s²), comments."""
    comments, header, rows = _read_table(path)
    if header[:9] != RAW_HEADER.split(","):
        raise BroadError(f"{path}: not a glovetwin raw stream (header {','.join(header)})")
    if not any(c.startswith("profile imu6") for c in comments):
        raise BroadError(f"{path}: not an imu6 stream")
    try:
        t = np.array([float(r[0]) for r in rows])
        counts = np.array([[int(x) for x in r[3:9]] for r in rows], dtype=np.int64)
    except (ValueError, IndexError) as e:
        raise BroadError(f"{path}: bad sample row: {e}") from None
    counts = counts.reshape(-1, 6)
    gyr, acc = counts_to_si(counts[:, :3], counts[:, 3:])
    return dict(t=t, gyro_counts=counts[:, :3], accel_counts=counts[:, 3:], gyr=gyr, acc=acc,
                comments=comments)


def read_truth_csv(path):
    """A converted truth file: dict t, quat (N×4 wxyz, NaN where occluded), pos (N×3), movement
    and rest (bool), comments."""
    comments, header, rows = _read_table(path)
    if header != TRUTH_HEADER.split(","):
        raise BroadError(f"{path}: not a converted BROAD truth file (header {','.join(header)})")
    try:
        table = np.array([[float(x) if x else np.nan for x in r] for r in rows], dtype=float)
    except ValueError as e:
        raise BroadError(f"{path}: bad row: {e}") from None
    table = table.reshape(-1, len(header))
    return dict(t=table[:, 0], quat=table[:, 1:5], pos=table[:, 5:8],
                movement=table[:, 8] == 1, rest=table[:, 9] == 1, comments=comments)


def sample_period(t):
    """The sample period (s) of a stream's time column: (t[-1] - t[0]) / (N - 1), exact to far
    better than the 1 µs the files round times to (checked to be regular)."""
    if len(t) < 2:
        raise BroadError("a stream needs at least two samples")
    ts = float((t[-1] - t[0]) / (len(t) - 1))
    if np.max(np.abs(np.diff(t) - ts)) > 0.01 * ts:
        raise BroadError("irregular sample times")
    return ts
