"""Independent check of a LeRobot v3.0 dataset written by `glovetwin export lerobot`.

Reads it only with other people's libraries: pyarrow and pandas for the parquet files (as
LeRobot's metadata loader does), Hugging Face `datasets` with the features LeRobot derives
from info.json (as LeRobotDataset loads its frames), PyAV for the videos, and Python's `mcap`
for the recordings the episodes came from. Prints one JSON line of what it measured; any
mismatch is an AssertionError naming what and where.

    python3 check_lerobot.py DATASET RECORDING... [--frames-dir EPISODE_INDEX:CAMERA:DIR]

--frames-dir gives PNG frames rendered by `glovetwin replay --frames` for one episode and
camera: the video's frames at that episode's timestamps must match them.
"""

import argparse
import json
import math
import pathlib
import sys

try:
    import av
    import datasets
    import numpy as np
    import pandas as pd
    import pyarrow.parquet as pq
    from mcap.reader import make_reader
except ImportError as e:
    print(f"{e.name} is missing: scripts/test installs pyarrow, pandas, datasets, av and mcap",
          file=sys.stderr)
    sys.exit(3)

DEFAULT_FEATURES = ["timestamp", "frame_index", "episode_index", "index", "task_index"]
QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}


def hf_features(features):
    """What LeRobot's get_hf_features_from_features builds from info.json's features."""
    out = {}
    for key, ft in features.items():
        if ft["dtype"] == "video":
            continue
        shape = tuple(ft["shape"])
        if shape == (1,):
            out[key] = datasets.Value(ft["dtype"])
        else:
            assert len(shape) == 1, (key, shape)
            out[key] = datasets.Sequence(length=shape[0], feature=datasets.Value(ft["dtype"]))
    return datasets.Features(out)


def check_info(root, info):
    assert info["codebase_version"] == "v3.0", info["codebase_version"]
    for key in DEFAULT_FEATURES:
        assert key in info["features"], f"info.json lacks the default feature {key}"
    assert info["features"]["timestamp"]["dtype"] == "float32"
    assert info["splits"] == {"train": f"0:{info['total_episodes']}"}
    data = root / info["data_path"].format(chunk_index=0, file_index=0)
    assert data.is_file(), f"{data}: the data_path template names no file"
    return data


def check_frames(data, info, episodes):
    table = pq.read_table(data)
    assert table.num_rows == info["total_frames"], (table.num_rows, info["total_frames"])
    for key, ft in info["features"].items():
        if ft["dtype"] == "video":
            assert key not in table.schema.names, f"video feature {key} has a data column"
            continue
        assert key in table.schema.names, f"no column {key}"
        if ft["shape"] != [1]:
            assert ft["names"] is not None and len(ft["names"]) == ft["shape"][0], key
    frames = table.to_pandas()
    assert (frames["index"].to_numpy() == np.arange(len(frames))).all(), "index is not 0..N"
    for _, ep in episodes.iterrows():
        rows = frames.iloc[ep["dataset_from_index"]: ep["dataset_to_index"]]
        assert len(rows) == ep["length"], (ep["episode_index"], len(rows), ep["length"])
        assert (rows["episode_index"] == ep["episode_index"]).all()
        k = rows["frame_index"].to_numpy()
        assert (k == np.arange(len(rows))).all(), f"episode {ep['episode_index']} frame_index"
        ts = rows["timestamp"].to_numpy()
        assert np.allclose(ts, k / info["fps"], atol=1e-5), "timestamps are not frame_index / fps"
    return frames


def check_hf_load(data, info, frames):
    """LeRobotDataset's own way in: the parquet cast to the features info.json declares."""
    ds = datasets.Dataset.from_parquet(str(data), features=hf_features(info["features"]))
    assert len(ds) == len(frames)
    row = ds[len(ds) // 2]
    width = info["features"]["observation.state"]["shape"][0]
    assert len(row["observation.state"]) == width
    assert ds.features["action"].length == info["features"]["action"]["shape"][0]


def check_stats(root, info, frames):
    stats = json.loads((root / "meta/stats.json").read_text())
    checked = 0
    for key, ft in info["features"].items():
        if ft["dtype"] == "video":
            s = stats[key]
            assert np.array(s["mean"]).shape == (3, 1, 1), f"{key} image stats shape"
            assert all(0.0 <= v <= 1.0 for v in np.ravel(s["mean"])), key
            continue
        col = frames[key].to_numpy()
        x = np.stack(col).astype(np.float64) if ft["shape"] != [1] else col.astype(np.float64)[:, None]
        s = stats[key]
        assert s["count"] == [len(x)], (key, s["count"])
        tol = dict(rtol=1e-5, atol=1e-6)
        assert np.allclose(s["min"], x.min(axis=0), **tol), key
        assert np.allclose(s["max"], x.max(axis=0), **tol), key
        assert np.allclose(s["mean"], x.mean(axis=0), **tol), key
        assert np.allclose(s["std"], x.std(axis=0), **tol), key
        for q, p in QUANTILES.items():
            assert np.allclose(s[q], np.quantile(x, p, axis=0), **tol), (key, q)
        checked += 1
    return checked


def joint_ticks(recording):
    """The /joints messages of a recording: times, positions, targets."""
    t, pos, tgt = [], [], []
    with open(recording, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/joints"]):
            m = json.loads(message.data)
            t.append(m["t"])
            pos.append(m["position"])
            tgt.append(m["target"])
    return np.array(t), np.array(pos), np.array(tgt)


def check_against_recording(frames, ep, recording, fps):
    """observation.state is /joints interpolated at the frame times, action the latest target."""
    t, pos, tgt = joint_ticks(recording)
    rows = frames.iloc[ep["dataset_from_index"]: ep["dataset_to_index"]]
    state = np.stack(rows["observation.state"].to_numpy())
    action = np.stack(rows["action"].to_numpy())
    times = t[0] + rows["frame_index"].to_numpy() / fps
    assert times[-1] <= t[-1] + 1e-6 and t[-1] - times[-1] < 1.0 / fps + 1e-6, "episode span"
    worst_state = worst_action = 0.0
    for j in range(state.shape[1]):
        expect = np.interp(times, t, pos[:, j])
        worst_state = max(worst_state, float(np.abs(state[:, j] - expect).max()))
        latest = np.searchsorted(t, times + 1e-9, side="right") - 1
        worst_action = max(worst_action, float(np.abs(action[:, j] - tgt[latest, j]).max()))
    assert worst_state < 1e-5, f"observation.state off the recording by {worst_state}"
    assert worst_action < 1e-5, f"action off the recording's targets by {worst_action}"
    return worst_state, worst_action


def decode(video):
    """Every frame of a video (or a PNG): presentation time (s) and RGB array."""
    out = []
    with av.open(str(video)) as c:
        stream = c.streams.video[0]
        for frame in c.decode(stream):
            pts = frame.pts * stream.time_base if frame.pts is not None else 0
            out.append((float(pts), frame.to_ndarray(format="rgb24")))
    return out


def check_videos(root, info, episodes):
    decoded = {}
    for key, ft in info["features"].items():
        if ft["dtype"] != "video":
            continue
        h, w, ch = ft["shape"]
        assert ft["info"]["video.codec"] == "h264" and ch == 3
        for _, ep in episodes.iterrows():
            c, f = ep[f"videos/{key}/chunk_index"], ep[f"videos/{key}/file_index"]
            path = root / info["video_path"].format(video_key=key, chunk_index=c, file_index=f)
            if path not in decoded:
                assert path.is_file(), f"{path}: the video_path template names no file"
                decoded[path] = decode(path)
            frames = decoded[path]
            start = ep[f"videos/{key}/from_timestamp"]
            span = ep[f"videos/{key}/to_timestamp"] - start
            assert math.isclose(span, ep["length"] / info["fps"], abs_tol=1e-6), (key, span)
            inside = [x for x in frames if start - 1e-4 <= x[0] < start + span - 1e-4]
            assert len(inside) == ep["length"], (key, ep["episode_index"], len(inside), ep["length"])
            assert inside[0][1].shape == (h, w, 3), inside[0][1].shape
        total = sum(episodes["length"])
        assert len(frames) == total, (key, len(frames), total)
    return decoded


def check_against_pngs(spec, info, episodes, decoded, root):
    """Video frames at an episode's timestamps against the same frames rendered to PNG.

    Each sampled video frame k is compared (mean squared error over the image) with PNGs
    k-3 .. k+3: H.264's own error is about the same against all seven, so where the arm moves
    (PNG k differs from both its neighbours by an MSE over 1.5) PNG k must be the closest: a
    video one frame early or late fails. On the demo's frames the closest is PNG k in 50 of 50
    such samples, by 0.4 to 22 (about the motion's own MSE). Every frame's own error must stay that of the codec (RMSE under 5.5 levels).
    """
    episode, camera, directory = spec.split(":", 2)
    ep = episodes[episodes["episode_index"] == int(episode)].iloc[0]
    key = f"observation.images.{camera}"
    video = root / info["video_path"].format(video_key=key, chunk_index=0, file_index=0)
    start = ep[f"videos/{key}/from_timestamp"]
    frames = [x[1] for x in decoded[video] if start - 1e-4 <= x[0]][: ep["length"]]
    pngs = sorted(pathlib.Path(directory).glob("frame_*.png"))
    assert len(pngs) >= len(frames) - 1, (len(pngs), len(frames))
    refs = {}

    def png(j):
        if j not in refs:
            refs[j] = decode(pngs[j])[0][1].astype(np.float64)
        return refs[j]

    worst, moving = 0.0, 0
    for k in range(3, min(len(pngs), len(frames)) - 3, 7):
        v = frames[k].astype(np.float64)
        mse = {j: float(((v - png(j)) ** 2).mean()) for j in range(k - 3, k + 4)}
        worst = max(worst, mse[k])
        motion = min(float(((png(k) - png(j)) ** 2).mean()) for j in (k - 1, k + 1))
        if motion > 1.5:
            moving += 1
            assert min(mse, key=mse.get) == k, f"video frame {k} is closest to PNG {mse}"
    assert worst < 30.0, f"a video frame differs from its PNG by RMSE {worst ** 0.5:.1f} levels"
    assert moving >= 3, f"only {moving} sampled frames show the arm moving"
    return worst ** 0.5, moving


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("recordings", nargs="+")
    ap.add_argument("--frames-dir")
    a = ap.parse_args()
    root = pathlib.Path(a.dataset)
    info = json.loads((root / "meta/info.json").read_text())
    data = check_info(root, info)
    episodes = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pandas()
    assert len(episodes) == info["total_episodes"] == len(a.recordings)
    tasks = pd.read_parquet(root / "meta/tasks.parquet")
    assert tasks.index.name == "task", tasks.index.name
    assert len(tasks) == info["total_tasks"]
    frames = check_frames(data, info, episodes)
    for _, ep in episodes.iterrows():
        task = tasks.iloc[int(frames["task_index"].iloc[ep["dataset_from_index"]])].name
        assert list(ep["tasks"]) == [task], (list(ep["tasks"]), task)
    check_hf_load(data, info, frames)
    checked = check_stats(root, info, frames)
    worst = [
        check_against_recording(frames, ep, rec, info["fps"])
        for (_, ep), rec in zip(episodes.iterrows(), a.recordings)
    ]
    decoded = check_videos(root, info, episodes)
    png = check_against_pngs(a.frames_dir, info, episodes, decoded, root) if a.frames_dir else None
    print(json.dumps({
        "frames": len(frames),
        "episodes": len(episodes),
        "stats_checked": checked,
        "state_error": max(w[0] for w in worst),
        "videos": len(decoded),
        "png_rmse_levels": png and png[0],
        "png_moving_frames_timed": png and png[1],
    }))


if __name__ == "__main__":
    sys.exit(main())
