"""LeRobot's own reader on a dataset written by `glovetwin export lerobot`: LeRobotDataset
loads the local directory, and every frame asked for comes back with the shapes info.json
declares, its video frames decoded at the episode's timestamps (LeRobot raises when a
decoded frame is more than its tolerance, 1e-4 s, from the time asked for).

    python3 lerobot_load.py DATASET

Needs the `lerobot` package (PyPI; it brings torch, about 8 GB installed): not part of
scripts/test, see docs/datasets.md.
"""

import json
import sys

try:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
except ImportError as e:
    print(f"{e.name} is missing: pip install lerobot (see docs/datasets.md)", file=sys.stderr)
    sys.exit(3)

ds = LeRobotDataset("glovetwin/export", root=sys.argv[1])
info = ds.meta.info
features = info.features if hasattr(info, "features") else info["features"]
n = len(ds)
assert n == ds.meta.total_frames, (n, ds.meta.total_frames)
checked = 0
for i in sorted({0, 1, n // 3, n // 2, n - 2, n - 1}):
    item = ds[i]
    for key, ft in features.items():
        if ft["dtype"] == "video":
            h, w, c = ft["shape"]
            assert tuple(item[key].shape) == (c, h, w), (key, item[key].shape)
            assert 0.0 <= float(item[key].min()) and float(item[key].max()) <= 1.0, key
        elif tuple(ft["shape"]) != (1,):
            assert tuple(item[key].shape) == tuple(ft["shape"]), (key, item[key].shape)
    assert int(item["index"]) == i
    assert isinstance(item["task"], str) and item["task"]
    checked += 1
print(json.dumps({"frames": n, "episodes": ds.num_episodes, "items_checked": checked,
                  "cameras": ds.meta.camera_keys}))
