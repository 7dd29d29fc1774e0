#!/usr/bin/env python3
"""MuJoCo's offscreen renderer on a scene like glovetwin's demo, for the render comparison in
docs/performance.md: a 6-DOF arm of capsules and boxes with a two-finger gripper, a 7 cm ball, a table on
four legs and a floor, one light; 314 frames at 640×480 (the quick-grasp fixture's count at
45 fps), the arm moving through its joints; with and without shadows; with each frame written as
a PNG (Pillow), as `glovetwin replay --frames` writes them.

    python3 -m pip install mujoco pillow
    MUJOCO_GL=egl python3 benches/mujoco_render.py [OUT_DIR]

Run it on the same machine, in the same session, as `glovetwin replay
tests/fixtures/recordings/quick-grasp.mcap --frames DIR --size 640x480 --fps 45` (with and
without `--no-shadows`): frames/s only compare within one run.
"""
import math
import os
import sys
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")
import mujoco  # noqa: E402
from PIL import Image  # noqa: E402

SCENE = """
<mujoco model="glovetwin-like">
  <visual><quality shadowsize="1024"/><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".8 .8 .78" rgb2=".7 .7 .68" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="10 10"/>
  </asset>
  <worldbody>
    <light name="sun" pos="1 -1 3" dir="-0.3 0.3 -1" castshadow="{shadows}" directional="true"/>
    <geom type="plane" size="3 3 0.1" material="floor"/>
    <body pos="0.55 0 0.70">
      <geom type="box" size="0.4 0.6 0.02" rgba=".55 .35 .2 1"/>
      <geom type="box" size="0.02 0.02 0.34" pos="0.36 0.56 -0.36" rgba=".55 .35 .2 1"/>
      <geom type="box" size="0.02 0.02 0.34" pos="-0.36 0.56 -0.36" rgba=".55 .35 .2 1"/>
      <geom type="box" size="0.02 0.02 0.34" pos="0.36 -0.56 -0.36" rgba=".55 .35 .2 1"/>
      <geom type="box" size="0.02 0.02 0.34" pos="-0.36 -0.56 -0.36" rgba=".55 .35 .2 1"/>
    </body>
    <geom type="cylinder" size="0.08 0.37" pos="0 0 0.37" rgba=".15 .15 .17 1"/>
    <geom type="sphere" size="0.035" pos="0.45 0 0.755" rgba=".9 .3 .1 1"/>
    <body pos="0 0 0.74">
      <joint name="j1" axis="0 0 1"/>
      <geom type="cylinder" size="0.06 0.05" pos="0 0 0.05" rgba=".15 .15 .17 1"/>
      <body pos="0 0 0.16">
        <joint name="j2" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.43" size="0.045" rgba=".72 .74 .78 1"/>
        <body pos="0 0 0.43">
          <joint name="j3" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.30" size="0.04" rgba=".72 .74 .78 1"/>
          <body pos="0 0 0.30">
            <joint name="j4" axis="0 0 1"/>
            <geom type="cylinder" size="0.035 0.04" pos="0 0 0.04" rgba=".15 .15 .17 1"/>
            <body pos="0 0 0.08">
              <joint name="j5" axis="0 1 0"/>
              <geom type="cylinder" size="0.035 0.04" pos="0 0 0.04" rgba=".72 .74 .78 1"/>
              <body pos="0 0 0.08">
                <joint name="j6" axis="0 0 1"/>
                <geom type="box" size="0.03 0.065 0.02" pos="0 0 0.02" rgba=".15 .15 .17 1"/>
                <geom type="box" size="0.01 0.006 0.035" pos="0 0.04 0.075" rgba=".2 .4 .8 1"/>
                <geom type="box" size="0.01 0.006 0.035" pos="0 -0.04 0.075" rgba=".2 .4 .8 1"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

FRAMES = 314


def run(shadows: bool, out_dir: str) -> float:
    model = mujoco.MjModel.from_xml_string(SCENE.format(shadows="true" if shadows else "false"))
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, 480, 640)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = [0.35, 0.0, 0.8]
    camera.distance, camera.azimuth, camera.elevation = 2.2, -135.0, -25.0
    mujoco.mj_forward(model, data)
    renderer.update_scene(data, camera)
    renderer.render()  # warm-up: shader compilation and the first upload are not counted
    start = time.perf_counter()
    for i in range(FRAMES):
        s = i / FRAMES
        data.qpos[:] = [0.6 * math.sin(2 * math.pi * s), 0.3 + 0.2 * s, 1.9 - 0.3 * s,
                        0.0, 0.94, 0.5 * s]
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera)
        pixels = renderer.render()
        Image.fromarray(pixels).save(os.path.join(out_dir, f"frame_{i:05}.png"), compress_level=1)
    return FRAMES / (time.perf_counter() - start)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp()
    for shadows in (True, False):
        d = os.path.join(out, "shadows" if shadows else "no-shadows")
        os.makedirs(d, exist_ok=True)
        fps = run(shadows, d)
        print(f"mujoco {mujoco.__version__} ({os.environ['MUJOCO_GL']}) 640x480 "
              f"{'shadows' if shadows else 'no shadows'}: {fps:.1f} frames/s, PNG written")


if __name__ == "__main__":
    main()
