#!/usr/bin/env python3
"""MuJoCo's physics step on glovetwin's demo world, for the physics comparison in
docs/campaigns.md.

The same robot, loaded by MuJoCo's own URDF importer from `robots/assist6/assist6.urdf` (its
cylinders and boxes, masses and inertias), mounted where the demo mounts it (0.74 m up), the
demo's table (0.8 m × 1.2 m × 4 cm, top at 0.72 m), a floor and the 7 cm, 80 g ball resting on
the table; a position actuator per joint capped at the URDF effort, with gains that give the
demo's motor law (stiffness 10 000 s⁻², damping 200 or 100 s⁻¹ times the joint's inertia at
home); the arm's links collide with the table, floor and ball, not with each other (as in
glovetwin). MuJoCo's settings for a held pinch: 2 ms step, `implicitfast`, elliptic friction
cones with `impratio` 10 (with pyramidal cones a pinched ball slides out), its default Newton
solver.

    python3 -m pip install mujoco
    python3 benches/mujoco_step.py [--json]

It prints the step time (µs; median and least of 7 rounds of 20 000 steps, `mj_step` with
`nstep`, so no Python call per step) at home with the ball resting, and with the gripper closed
on nothing, in the format of `cargo bench --bench step`; it fails if the scene does not hold
still. Compare only with figures taken on the same machine in the same sitting, interleaved
(`benches/upstream/rapier_ab.sh` does that).
"""
import json
import os
import statistics
import sys
import time
import tomllib
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOT = os.path.join(ROOT, "robots", "assist6")
URDF = os.path.join(ROBOT, "assist6.urdf")
BASE_Z = 0.74  # SceneConfig's base_xyz
TABLE_TOP = 0.72  # SceneConfig's table: centre z 0.70, 4 cm thick
BALL_RADIUS = 0.035
with open(os.path.join(ROBOT, "assist6.toml"), "rb") as f:
    CONFIG = tomllib.load(f)
ARM, FINGERS = CONFIG["arm_joints"], CONFIG["finger_joints"]
HOME, OPEN = CONFIG["home"], CONFIG["gripper"]["open"]
MOTORS = CONFIG["motors"]
EFFORT = {
    j.get("name"): float(j.find("limit").get("effort"))
    for j in ET.parse(URDF).getroot().iter("joint")
    if j.find("limit") is not None
}
STEPS = 20_000
ROUNDS = 7


def build() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec.from_file(URDF)
    spec.option.timestep = 0.002
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    world = spec.worldbody
    # The URDF root link is fused into the world: lift its geoms and the arm to the mount.
    for geom in world.geoms:
        geom.pos = [geom.pos[0], geom.pos[1], geom.pos[2] + BASE_Z]
    for body in world.bodies:
        body.pos = [body.pos[0], body.pos[1], body.pos[2] + BASE_Z]
    # Arm: contype 1, conaffinity 2 (not with itself); table and floor 2/1; ball 3/3.
    for geom in spec.geoms:
        geom.contype, geom.conaffinity, geom.friction = 1, 2, [1.0, 0.005, 0.0001]
    world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], contype=2, conaffinity=1)
    world.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.4, 0.6, 0.02], pos=[0.55, 0, 0.70],
                   contype=2, conaffinity=1, friction=[0.5, 0.005, 0.0001])
    ball = world.add_body(name="ball", pos=[0.45, 0, TABLE_TOP + BALL_RADIUS])
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[BALL_RADIUS, 0, 0], mass=0.08,
                  contype=3, conaffinity=3, friction=[0.9, 0.005, 0.0001])
    model = spec.compile()
    data = mujoco.MjData(model)
    for name, q in zip(ARM + FINGERS, HOME + OPEN):
        data.joint(name).qpos = q
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    for name, q in zip(ARM + FINGERS, HOME + OPEN):
        dof = model.joint(name).dofadr[0]
        inertia = mass[dof, dof]
        role = "finger" if name in FINGERS else "arm"
        stiffness, damping = MOTORS[f"{role}_stiffness"], MOTORS[f"{role}_damping"]
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=stiffness * inertia, kv=damping * inertia)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-EFFORT[name], EFFORT[name]]
    model, data = spec.recompile(model, data)
    for name, q in zip(ARM + FINGERS, HOME + OPEN):
        data.actuator(name).ctrl = q
    return model, data


def step_us(model, data) -> tuple[float, float]:
    """Median and least step time (µs) over the rounds."""
    mujoco.mj_step(model, data, nstep=500)
    rounds = []
    for _ in range(ROUNDS):
        t0 = time.perf_counter()
        mujoco.mj_step(model, data, nstep=STEPS)
        rounds.append((time.perf_counter() - t0) / STEPS * 1e6)
    return statistics.median(rounds), min(rounds)


def main() -> None:
    model, data = build()
    home, home_min = step_us(model, data)
    error = max(abs(data.joint(n).qpos[0] - q) for n, q in zip(ARM, HOME))
    ball_z = data.body("ball").xpos[2]
    for name in FINGERS:
        data.actuator(name).ctrl = 0.0
    shut, shut_min = step_us(model, data)
    if not np.isfinite(data.qpos).all() or abs(ball_z - (TABLE_TOP + BALL_RADIUS)) > 0.005:
        sys.exit(f"mujoco_step.py: the scene did not hold still (ball centre at z {ball_z:.4f} m)")
    out = {
        "mujoco": mujoco.__version__,
        "nv": model.nv,
        "ngeom": model.ngeom,
        "home_step_us": home,
        "home_least_us": home_min,
        "closed_step_us": shut,
        "closed_least_us": shut_min,
        "home_joint_error_rad": error,
        "ball_z": ball_z,
    }
    if "--json" in sys.argv:
        print(json.dumps(out))
        return
    print(
        f"step assist6 (MuJoCo {out['mujoco']}, {model.nv} dofs, {model.ngeom} geoms): "
        f"home {home:.2f} µs (least {home_min:.2f}), gripper closed {shut:.2f} µs "
        f"(least {shut_min:.2f}); median of {ROUNDS} rounds of {STEPS} steps, 2 ms; "
        f"arm within {error * 1e3:.2f} mrad of home"
    )


if __name__ == "__main__":
    main()
