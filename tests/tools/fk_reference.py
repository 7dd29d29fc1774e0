#!/usr/bin/env python3
"""Writes forward-kinematics reference poses computed by yourdfpy, an independent URDF library,
for tests/suite/fk_reference.rs to compare glovetwin's FK against (1e-6 m, 1e-6 rad).

    pip install yourdfpy==0.0.60
    python3 tests/tools/fk_reference.py > tests/fixtures/fk_reference.json
"""
import json
import random

import numpy as np
import yourdfpy

CASES = [
    ("robots/assist6/assist6.urdf", ["tcp", "gripper_link", "forearm_link", "finger_left_link"]),
    ("tests/fixtures/urdf/two_link.urdf", ["tip", "l3"]),
    ("robots/panda7/panda7.urdf", ["panda_hand_tcp", "panda_link4", "panda_rightfinger"]),
    ("robots/xarm6/xarm6.urdf", ["link_tcp", "link3", "left_finger", "right_finger", "right_inner_knuckle"]),
    ("robots/iiwa7/iiwa7.urdf", ["iiwa_link_ee", "iiwa_link_4"]),
]


def quat_xyzw(m):
    # Shepperd's method on a rotation matrix.
    r = m[:3, :3]
    t = np.trace(r)
    if t > 0:
        s = np.sqrt(t + 1.0) * 2
        w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    else:
        i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
        if i == 0:
            s = np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
            w, x, y, z = (r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
        elif i == 1:
            s = np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
            w, x, y, z = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s
        else:
            s = np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
            w, x, y, z = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s
    return [float(x), float(y), float(z), float(w)]


def main():
    rng = random.Random(2010)
    out = {"tool": f"yourdfpy {yourdfpy.__version__}", "cases": []}
    for path, links in CASES:
        robot = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
        names = list(robot.actuated_joint_names)
        samples = []
        for _ in range(50):
            q = []
            for n in names:
                j = robot.joint_map[n]
                lo, hi = j.limit.lower, j.limit.upper
                q.append(rng.uniform(lo, hi))
            robot.update_cfg(q)
            poses = {}
            for link in links:
                m = robot.get_transform(frame_to=link, frame_from=robot.base_link)
                poses[link] = {"position": [float(v) for v in m[:3, 3]], "quaternion_xyzw": quat_xyzw(m)}
            samples.append({"q": q, "poses": poses})
        out["cases"].append({"urdf": path, "joints": names, "samples": samples})
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
