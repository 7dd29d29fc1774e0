#!/usr/bin/env python3
"""Writes the URDFs of glovetwin's Panda-like, xArm6-like and iiwa-like arms.

Each is written for this repository from its maker's published kinematics (joint origins, axes,
limits, link masses); the geometry is ours: a cylinder per link segment and a housing per joint,
boxes for palms and pads. A link's inertia is that of its main primitive (a solid of uniform
density) scaled to the link's published mass, about that primitive's centre. Run it from the
repository root: python3 robots/tools/write_urdfs.py
"""
import math
import os

PI = math.pi
# Width of the finger pads across the closing direction (m). Franka's and UFactory's are about
# 2 cm; with 2 cm, a glove's hand 1 cm off across the pads closed them on the ball's side, the
# contact sat on the pad's edge and pushed the ball out along it (14 mm of slip on one seed in
# 20). 3.5 cm holds it.
PAD_WIDTH = 0.035


def fmt(v):
    return " ".join(f"{x:.6g}" if abs(x) > 1e-12 else "0" for x in v)


def cyl_between(a, b, r):
    """A cylinder from point a to point b (link frame): its origin, rpy and length."""
    d = [b[i] - a[i] for i in range(3)]
    L = math.sqrt(sum(x * x for x in d))
    c = [(a[i] + b[i]) / 2 for i in range(3)]
    # rpy taking z onto d: pitch about y then yaw about z (fixed axes: R = Rz(yaw) Ry(pitch)).
    pitch = math.acos(max(-1.0, min(1.0, d[2] / L)))
    yaw = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 else 0.0
    return ("cylinder", c, [0.0, pitch, yaw], (r, L))


def inertia(shape, m):
    kind, _, _, dims = shape
    if kind == "cylinder":
        r, L = dims
        i = m * (3 * r * r + L * L) / 12
        return (i, i, m * r * r / 2)
    x, y, z = dims
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


def geom(shape):
    kind, _, _, dims = shape
    if kind == "cylinder":
        return f'<cylinder radius="{dims[0]:.6g}" length="{dims[1]:.6g}"/>'
    return f'<box size="{fmt(dims)}"/>'


def housing(r, L, at=(0, 0, 0), rpy=(0, 0, 0)):
    return ("cylinder", list(at), list(rpy), (r, L))


def box(size, at, rpy=(0, 0, 0)):
    return ("box", list(at), list(rpy), tuple(size))


def link(name, mass, shapes, material, collide=True, main=0):
    """A link whose inertia is its main shape's; every shape drawn, and collided if `collide`."""
    out = [f'  <link name="{name}">']
    if mass > 0:
        s = shapes[main]
        ixx, iyy, izz = inertia(s, mass)
        out.append(
            f'    <inertial>\n      <origin xyz="{fmt(s[1])}" rpy="{fmt(s[2])}"/>\n'
            f'      <mass value="{mass:.6g}"/>\n'
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
            f"    </inertial>"
        )
    for s in shapes:
        o = f'<origin xyz="{fmt(s[1])}" rpy="{fmt(s[2])}"/>'
        out.append(f'    <visual>\n      {o}\n      <geometry>{geom(s)}</geometry>\n'
                   f'      <material name="{material}"/>\n    </visual>')
        if collide:
            out.append(f'    <collision>\n      {o}\n      <geometry>{geom(s)}</geometry>\n    </collision>')
    out.append("  </link>")
    return "\n".join(out)


def joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 0, 1),
          limit=None, mimic=None, damping=None):
    out = [f'  <joint name="{name}" type="{kind}">',
           f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
           f'    <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>']
    if kind != "fixed":
        out.append(f'    <axis xyz="{fmt(axis)}"/>')
    if limit:
        lo, hi, eff, vel = limit
        out.append(f'    <limit lower="{lo:.6g}" upper="{hi:.6g}" effort="{eff:.6g}" velocity="{vel:.6g}"/>')
    if damping is not None:
        out.append(f'    <dynamics damping="{damping:.6g}" friction="0"/>')
    if mimic:
        j, mult, off = mimic
        out.append(f'    <mimic joint="{j}" multiplier="{mult:.6g}" offset="{off:.6g}"/>')
    out.append("  </joint>")
    return "\n".join(out)


MATERIALS = """  <material name="white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="pad"><color rgba="0.2 0.4 0.8 1"/></material>"""


def robot(name, comment, parts):
    return (f'<?xml version="1.0"?>\n<!--\n{comment.strip()}\n\n'
            f"  Written by robots/tools/write_urdfs.py; edit that, not this file.\n-->\n"
            f'<robot name="{name}">\n{MATERIALS}\n\n' + "\n\n".join(parts) + "\n</robot>\n")


def chain(parts, links, joints):
    for l, j in zip(links, joints + [None]):
        parts.append(l)
        if j:
            parts.append(j)


def panda():
    """Franka Emika Panda: joint origins, limits and masses as published by Franka
    (franka_description, Apache-2.0; the DH table of the Franka Control Interface docs)."""
    # (xyz, rpy) of each joint in its parent, limits (lower, upper, effort, velocity), link mass.
    J = [((0, 0, 0.333), (0, 0, 0), (-2.8973, 2.8973, 87, 2.175)),
         ((0, 0, 0), (-PI / 2, 0, 0), (-1.7628, 1.7628, 87, 2.175)),
         ((0, -0.316, 0), (PI / 2, 0, 0), (-2.8973, 2.8973, 87, 2.175)),
         ((0.0825, 0, 0), (PI / 2, 0, 0), (-3.0718, -0.0698, 87, 2.175)),
         ((-0.0825, 0.384, 0), (-PI / 2, 0, 0), (-2.8973, 2.8973, 12, 2.61)),
         ((0, 0, 0), (PI / 2, 0, 0), (-0.0175, 3.7525, 12, 2.61)),
         ((0.088, 0, 0), (PI / 2, 0, 0), (-2.8973, 2.8973, 12, 2.61))]
    masses = [2.92, 4.97, 0.646, 3.23, 3.59, 1.23, 1.67, 0.735]
    r = 0.06
    # Segment of each link towards its child joint's origin, and a housing on its own joint axis.
    shapes = [
        [cyl_between((0, 0, 0.0), (0, 0, 0.25), r)],                              # link0
        [cyl_between((0, 0, -0.19), (0, 0, -0.06), r), housing(r, 0.12)],          # link1
        [cyl_between((0, 0.0, 0), (0, -0.25, 0), r), housing(r, 0.12)],           # link2
        [cyl_between((0, 0, -0.12), (0.0825, 0, -0.06), 0.055), housing(0.055, 0.12)],  # link3
        [cyl_between((0, 0, 0), (-0.0825, 0.30, 0), 0.055), housing(0.055, 0.12)],  # link4
        [cyl_between((0, 0, -0.26), (0, 0, -0.06), 0.045), housing(0.05, 0.11)],    # link5
        [cyl_between((0, 0, 0), (0.088, 0, 0), 0.045), housing(0.05, 0.10)],        # link6
        [housing(0.045, 0.08, at=(0, 0, 0.03))],                                   # link7
    ]
    parts = []
    mats = ["white", "white", "white", "white", "dark", "white", "white", "dark"]
    links = [link(f"panda_link{i}", masses[i], shapes[i], mats[i]) for i in range(8)]
    joints = [joint(f"panda_joint{i+1}", "revolute", f"panda_link{i}", f"panda_link{i+1}",
                    xyz, rpy, limit=lim, damping=0.1) for i, (xyz, rpy, lim) in enumerate(J)]
    chain(parts, links, joints)
    parts.append(joint("panda_joint8", "fixed", "panda_link7", "panda_link8", (0, 0, 0.107)))
    parts.append('  <link name="panda_link8"/>')
    parts.append(joint("panda_hand_joint", "fixed", "panda_link8", "panda_hand", rpy=(0, 0, -PI / 4)))
    # The hand: a palm 5.84 cm deep to the finger joints, 0.73 kg.
    parts.append(link("panda_hand", 0.73, [box((0.06, 0.20, 0.05), (0, 0, 0.029))], "white"))
    # Fingers: q is the distance from the mid-plane to the pad's inner face, 0 to 0.04 m (8 cm
    # open, Franka's stroke); the second finger mimics the first (multiplier 1), as Franka's does.
    for side, name, mimic in ((1, "panda_finger_joint1", None),
                              (-1, "panda_finger_joint2", ("panda_finger_joint1", 1, 0))):
        child = "panda_leftfinger" if side > 0 else "panda_rightfinger"
        parts.append(joint(name, "prismatic", "panda_hand", child, (0, 0, 0.0584),
                           axis=(0, side, 0), limit=(0, 0.04, 20, 0.2), mimic=mimic, damping=1.0))
        parts.append(link(child, 0.05, [box((PAD_WIDTH, 0.012, 0.054), (0, side * 0.006, 0.027))], "pad"))
    parts.append(joint("panda_hand_tcp_joint", "fixed", "panda_hand", "panda_hand_tcp", (0, 0, 0.1034)))
    parts.append('  <link name="panda_hand_tcp"/>')
    comment = """  panda7: a Franka Emika Panda-like 7-DOF arm with its parallel gripper, written for glovetwin.

  Kinematics from Franka's published description: joint origins (the DH table of the Franka
  Control Interface documentation, as in franka_description, Apache-2.0), joint limits, efforts,
  velocities and link masses. Geometry is simplified to cylinders and boxes; Franka's meshes are
  not included. The second finger is a mimic of the first (multiplier 1), as in Franka's URDF;
  finger value q is the distance (m) from the gripper's mid-plane to the pad's inner face,
  0.04 open (8 cm gap), 0 closed. The tool centre point panda_hand_tcp sits 0.1034 m out of the
  hand, between the pads, as Franka's does."""
    return robot("panda7", comment, parts)


def xarm6():
    """UFactory xArm6: joint origins, limits and masses as in xarm_ros's xarm_description (BSD-3)."""
    J = [((0, 0, 0.267), (0, 0, 0), (-2 * PI, 2 * PI, 50, 3.14)),
         ((0, 0, 0), (-PI / 2, 0, 0), (-2.059, 2.0944, 50, 3.14)),
         ((0.0535, -0.2845, 0), (0, 0, 0), (-3.927, 0.19198, 32, 3.14)),
         ((0.0775, 0.3425, 0), (-PI / 2, 0, 0), (-2 * PI, 2 * PI, 32, 3.14)),
         ((0, 0, 0), (PI / 2, 0, 0), (-1.69297, PI, 32, 3.14)),
         ((0.076, 0.097, 0), (-PI / 2, 0, 0), (-2 * PI, 2 * PI, 20, 3.14))]
    masses = [2.7, 2.382, 1.869, 1.6383, 1.7269, 1.3045, 0.17]
    shapes = [
        [cyl_between((0, 0, 0), (0, 0, 0.18), 0.06)],
        [cyl_between((0, 0, -0.15), (0, 0, -0.05), 0.05), housing(0.05, 0.1)],
        [cyl_between((0, 0, 0), (0.0535, -0.2845, 0), 0.045), housing(0.05, 0.1)],
        [cyl_between((0, 0, 0), (0.0775, 0.25, 0), 0.045), housing(0.045, 0.09)],
        [cyl_between((0, 0, -0.05), (0, 0, 0.02), 0.04), housing(0.04, 0.08)],
        [cyl_between((0, 0, 0), (0.076, 0.05, 0), 0.04), housing(0.04, 0.08)],
        [housing(0.035, 0.03, at=(0, 0, -0.015))],
    ]
    parts = []
    links = [link("link_base" if i == 0 else f"link{i}", masses[i], shapes[i],
                  "white" if i % 2 == 0 else "dark") for i in range(7)]
    joints = [joint(f"joint{i+1}", "revolute", "link_base" if i == 0 else f"link{i}", f"link{i+1}",
                    xyz, rpy, limit=lim, damping=0.1) for i, (xyz, rpy, lim) in enumerate(J)]
    chain(parts, links, joints)
    parts.append(joint("gripper_fix", "fixed", "link6", "xarm_gripper_base_link"))
    parts.append(link("xarm_gripper_base_link", 0.42, [box((0.05, 0.12, 0.07), (0, 0, 0.035))], "white"))
    # The four-bar fingers: on each side an outer knuckle (the drive joint on the left) and an
    # inner knuckle swing inwards about x by q; the finger rotates back by q at the outer
    # knuckle's tip, so its pad stays parallel (a parallelogram). Five mimics of drive_joint.
    bar, y0, z0 = 0.055, 0.034, 0.07  # bar length, knuckle pivot (m): pad face at 0.043 open
    for side, s in (("left", 1), ("right", -1)):
        outer = "drive_joint" if side == "left" else "right_outer_knuckle_joint"
        mim = None if side == "left" else ("drive_joint", 1, 0)
        # Rotating about x by +q swings the bar's tip (along +z) towards -y on the left: axis
        # (s, 0, 0) so both sides close.
        parts.append(joint(outer, "revolute", "xarm_gripper_base_link", f"{side}_outer_knuckle",
                           (0, s * y0, z0), axis=(s, 0, 0), limit=(0, 0.85, 2, 2.0), mimic=mim,
                           damping=0.02))
        parts.append(link(f"{side}_outer_knuckle", 0.02,
                          [cyl_between((0, 0, 0), (0, 0, bar), 0.006)], "dark", collide=False))
        parts.append(joint(f"{side}_inner_knuckle_joint", "revolute", "xarm_gripper_base_link",
                           f"{side}_inner_knuckle", (0, s * (y0 - 0.016), z0 - 0.012),
                           axis=(s, 0, 0), limit=(0, 0.85, 2, 2.0), mimic=("drive_joint", 1, 0),
                           damping=0.02))
        parts.append(link(f"{side}_inner_knuckle", 0.02,
                          [cyl_between((0, 0, 0), (0, 0, bar), 0.005)], "dark", collide=False))
        parts.append(joint(f"{side}_finger_joint", "revolute", f"{side}_outer_knuckle",
                           f"{side}_finger", (0, 0, bar), axis=(s, 0, 0),
                           limit=(-0.85, 0, 2, 2.0), mimic=("drive_joint", -1, 0), damping=0.02))
        parts.append(link(f"{side}_finger", 0.03,
                          [box((PAD_WIDTH, 0.012, 0.05), (0, s * 0.015, 0.02))], "pad"))
    parts.append(joint("tcp_joint", "fixed", "xarm_gripper_base_link", "link_tcp", (0, 0, 0.145)))
    parts.append('  <link name="link_tcp"/>')
    comment = """  xarm6: a UFactory xArm6-like 6-DOF arm with a four-bar parallel gripper, written for glovetwin.

  Kinematics from UFactory's published description (xarm_ros's xarm_description, BSD-3-Clause):
  joint origins, limits, efforts, velocities and link masses of the xArm6. Geometry is simplified
  to cylinders and boxes; UFactory's meshes are not included. The gripper follows the xArm
  gripper's layout: one drive joint (0 open, 0.85 rad closed) and five mimic joints, the outer
  and inner knuckles of both sides and the two fingers, which turn back as the knuckles swing so
  the pads stay parallel. Pad faces 43 mm from the mid-plane when open (8.6 cm gap, the xArm
  gripper's 86 mm); the tool centre point link_tcp is 0.145 m out of the gripper base, as on the
  xArm."""
    return robot("xarm6", comment, parts)


def iiwa7():
    """KUKA LBR iiwa 7 R800: axis heights, limits and masses as in iiwa_stack (BSD-2-Clause)."""
    # Axes alternate z, y, z, -y, z, y, z along a straight column: 0.34 m to A2, 0.4 to A4,
    # 0.4 to A6, 0.126 to the flange.
    J = [((0, 0, 0.15), (0, 0, 1), (-2.9671, 2.9671, 176, 1.7104)),
         ((0, 0, 0.19), (0, 1, 0), (-2.0944, 2.0944, 176, 1.7104)),
         ((0, 0, 0.21), (0, 0, 1), (-2.9671, 2.9671, 110, 1.7453)),
         ((0, 0, 0.19), (0, -1, 0), (-2.0944, 2.0944, 110, 2.2689)),
         ((0, 0, 0.21), (0, 0, 1), (-2.9671, 2.9671, 110, 2.4435)),
         ((0, 0, 0.19), (0, 1, 0), (-2.0944, 2.0944, 40, 3.1416)),
         ((0, 0, 0.081), (0, 0, 1), (-3.0543, 3.0543, 40, 3.1416))]
    masses = [5.0, 3.4525, 3.4821, 4.0562, 3.4822, 2.1633, 2.3466, 3.129]
    shapes = [[cyl_between((0, 0, 0), (0, 0, 0.15), 0.07)]]
    for i in range(1, 8):
        nxt = J[i][0][2] if i < 7 else 0.045
        r = 0.065 if i < 5 else 0.05
        # Each link runs up its column to the next axis; housings at the bending axes.
        s = [cyl_between((0, 0, 0.0), (0, 0, nxt - (0.06 if i < 7 else 0.0)), r)]
        shapes.append(s)
    parts = []
    links = [link(f"iiwa_link_{i}", masses[i], shapes[i], "orange" if i % 2 else "dark")
             for i in range(8)]
    joints = [joint(f"iiwa_joint_{i+1}", "revolute", f"iiwa_link_{i}", f"iiwa_link_{i+1}",
                    xyz, axis=axis, limit=lim, damping=0.1) for i, (xyz, axis, lim) in enumerate(J)]
    chain(parts, links, joints)
    parts.append(joint("iiwa_joint_ee", "fixed", "iiwa_link_7", "iiwa_link_ee", (0, 0, 0.045)))
    parts.append('  <link name="iiwa_link_ee"/>')
    comment = """  iiwa7: a KUKA LBR iiwa 7 R800-like bare 7-DOF arm (no gripper), written for glovetwin.

  Kinematics from KUKA's published figures as in iiwa_stack's iiwa_description (BSD-2-Clause):
  axis heights (0.34 m base to A2, 0.4 m A2 to A4, 0.4 m A4 to A6, 0.126 m A6 to the flange),
  joint limits, torques, velocities and link masses of the LBR iiwa 7 R800. Geometry is
  simplified to cylinders; KUKA's meshes are not included. It has no gripper: its config mounts
  glovetwin's add-on gripper on iiwa_link_ee ([gripper] mount)."""
    return robot("iiwa7", comment, parts)


if __name__ == "__main__":
    for name, text in (("panda7", panda()), ("xarm6", xarm6()), ("iiwa7", iiwa7())):
        os.makedirs(f"robots/{name}", exist_ok=True)
        path = f"robots/{name}/{name}.urdf"
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
        print(path)
