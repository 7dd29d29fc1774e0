<?xml version="1.0"?>
<!--
xarm6: a UFactory xArm6-like 6-DOF arm with a four-bar parallel gripper, written for glovetwin.

  Kinematics from UFactory's published description (xarm_ros's xarm_description, BSD-3-Clause):
  joint origins, limits, efforts, velocities and link masses of the xArm6. Geometry is simplified
  to cylinders and boxes; UFactory's meshes are not included. The gripper follows the xArm
  gripper's layout: one drive joint (0 open, 0.85 rad closed) and five mimic joints, the outer
  and inner knuckles of both sides and the two fingers, which turn back as the knuckles swing so
  the pads stay parallel. Pad faces 43 mm from the mid-plane when open (8.6 cm gap, the xArm
  gripper's 86 mm); the tool centre point link_tcp is 0.145 m out of the gripper base, as on the
  xArm.

  Written by robots/tools/write_urdfs.py; edit that, not this file.
-->
<robot name="xarm6">
  <material name="white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="pad"><color rgba="0.2 0.4 0.8 1"/></material>

  <link name="link_base">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.00972" ixy="0" ixz="0" iyy="0.00972" iyz="0" izz="0.00486"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.18"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="link_base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.267" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" effort="50" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="2.382"/>
      <inertia ixx="0.00347375" ixy="0" ixz="0" iyy="0.00347375" iyz="0" izz="0.0029775"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.059" upper="2.0944" effort="50" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.02675 -0.14225 0" rpy="0 1.5708 -1.38492"/>
      <mass value="1.869"/>
      <inertia ixx="0.0139984" ixy="0" ixz="0" iyy="0.0139984" iyz="0" izz="0.00189236"/>
    </inertial>
    <visual>
      <origin xyz="0.02675 -0.14225 0" rpy="0 1.5708 -1.38492"/>
      <geometry><cylinder radius="0.045" length="0.289487"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.02675 -0.14225 0" rpy="0 1.5708 -1.38492"/>
      <geometry><cylinder radius="0.045" length="0.289487"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0535 -0.2845 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.927" upper="0.19198" effort="32" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.03875 0.125 0" rpy="0 1.5708 1.27019"/>
      <mass value="1.6383"/>
      <inertia ixx="0.0101822" ixy="0" ixz="0" iyy="0.0101822" iyz="0" izz="0.00165878"/>
    </inertial>
    <visual>
      <origin xyz="0.03875 0.125 0" rpy="0 1.5708 1.27019"/>
      <geometry><cylinder radius="0.045" length="0.261737"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.03875 0.125 0" rpy="0 1.5708 1.27019"/>
      <geometry><cylinder radius="0.045" length="0.261737"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0775 0.3425 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" effort="32" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link4">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="1.7269"/>
      <inertia ixx="0.00139591" ixy="0" ixz="0" iyy="0.00139591" iyz="0" izz="0.00138152"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.07"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.07"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.69297" upper="3.14159" effort="32" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link5">
    <inertial>
      <origin xyz="0.038 0.025 0" rpy="0 1.5708 0.581905"/>
      <mass value="1.3045"/>
      <inertia ixx="0.00142147" ixy="0" ixz="0" iyy="0.00142147" iyz="0" izz="0.0010436"/>
    </inertial>
    <visual>
      <origin xyz="0.038 0.025 0" rpy="0 1.5708 0.581905"/>
      <geometry><cylinder radius="0.04" length="0.0909725"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.038 0.025 0" rpy="0 1.5708 0.581905"/>
      <geometry><cylinder radius="0.04" length="0.0909725"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.076 0.097 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28319" upper="6.28319" effort="20" velocity="3.14"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="link6">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="0.17"/>
      <inertia ixx="6.48125e-05" ixy="0" ixz="0" iyy="6.48125e-05" iyz="0" izz="0.000104125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="gripper_fix" type="fixed">
    <parent link="link6"/>
    <child link="xarm_gripper_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="xarm_gripper_base_link">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.0006755" ixy="0" ixz="0" iyy="0.000259" iyz="0" izz="0.0005915"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.05 0.12 0.07"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.05 0.12 0.07"/></geometry>
    </collision>
  </link>

  <joint name="drive_joint" type="revolute">
    <parent link="xarm_gripper_base_link"/>
    <child link="left_outer_knuckle"/>
    <origin xyz="0 0.034 0.07" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.85" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
  </joint>

  <link name="left_outer_knuckle">
    <inertial>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="5.22167e-06" ixy="0" ixz="0" iyy="5.22167e-06" iyz="0" izz="3.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.055"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="left_inner_knuckle_joint" type="revolute">
    <parent link="xarm_gripper_base_link"/>
    <child link="left_inner_knuckle"/>
    <origin xyz="0 0.018 0.058" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.85" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>

  <link name="left_inner_knuckle">
    <inertial>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="5.16667e-06" ixy="0" ixz="0" iyy="5.16667e-06" iyz="0" izz="2.5e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.005" length="0.055"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="left_finger_joint" type="revolute">
    <parent link="left_outer_knuckle"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.055" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.85" upper="0" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
    <mimic joint="drive_joint" multiplier="-1" offset="0"/>
  </joint>

  <link name="left_finger">
    <inertial>
      <origin xyz="0 0.015 0.02" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="6.61e-06" ixy="0" ixz="0" iyy="9.3125e-06" iyz="0" izz="3.4225e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.015 0.02" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.05"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.015 0.02" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.05"/></geometry>
    </collision>
  </link>

  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="xarm_gripper_base_link"/>
    <child link="right_outer_knuckle"/>
    <origin xyz="0 -0.034 0.07" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.85" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>

  <link name="right_outer_knuckle">
    <inertial>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="5.22167e-06" ixy="0" ixz="0" iyy="5.22167e-06" iyz="0" izz="3.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.055"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="right_inner_knuckle_joint" type="revolute">
    <parent link="xarm_gripper_base_link"/>
    <child link="right_inner_knuckle"/>
    <origin xyz="0 -0.018 0.058" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.85" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>

  <link name="right_inner_knuckle">
    <inertial>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="5.16667e-06" ixy="0" ixz="0" iyy="5.16667e-06" iyz="0" izz="2.5e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.005" length="0.055"/></geometry>
      <material name="dark"/>
    </visual>
  </link>

  <joint name="right_finger_joint" type="revolute">
    <parent link="right_outer_knuckle"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.055" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.85" upper="0" effort="2" velocity="2"/>
    <dynamics damping="0.02" friction="0"/>
    <mimic joint="drive_joint" multiplier="-1" offset="0"/>
  </joint>

  <link name="right_finger">
    <inertial>
      <origin xyz="0 -0.015 0.02" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="6.61e-06" ixy="0" ixz="0" iyy="9.3125e-06" iyz="0" izz="3.4225e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.015 0.02" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.05"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.015 0.02" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.05"/></geometry>
    </collision>
  </link>

  <joint name="tcp_joint" type="fixed">
    <parent link="xarm_gripper_base_link"/>
    <child link="link_tcp"/>
    <origin xyz="0 0 0.145" rpy="0 0 0"/>
  </joint>

  <link name="link_tcp"/>
</robot>
