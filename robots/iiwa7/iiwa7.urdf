<?xml version="1.0"?>
<!--
iiwa7: a KUKA LBR iiwa 7 R800-like bare 7-DOF arm (no gripper), written for glovetwin.

  Kinematics from KUKA's published figures as in iiwa_stack's iiwa_description (BSD-2-Clause):
  axis heights (0.34 m base to A2, 0.4 m A2 to A4, 0.4 m A4 to A6, 0.126 m A6 to the flange),
  joint limits, torques, velocities and link masses of the LBR iiwa 7 R800. Geometry is
  simplified to cylinders; KUKA's meshes are not included. It has no gripper: its config mounts
  glovetwin's add-on gripper on iiwa_link_ee ([gripper] mount).

  Written by robots/tools/write_urdfs.py; edit that, not this file.
-->
<robot name="iiwa7">
  <material name="white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="pad"><color rgba="0.2 0.4 0.8 1"/></material>

  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0155" ixy="0" ixz="0" iyy="0.0155" iyz="0" izz="0.01225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="176" velocity="1.7104"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <mass value="3.4525"/>
      <inertia ixx="0.00850897" ixy="0" ixz="0" iyy="0.00850897" iyz="0" izz="0.00729341"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="176" velocity="1.7104"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="3.4821"/>
      <inertia ixx="0.0102069" ixy="0" ixz="0" iyy="0.0102069" iyz="0" izz="0.00735594"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0 0.21" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="1.7453"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <mass value="4.0562"/>
      <inertia ixx="0.00999684" ixy="0" ixz="0" iyy="0.00999684" iyz="0" izz="0.00856872"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="110" velocity="2.2689"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="3.4822"/>
      <inertia ixx="0.0102072" ixy="0" ixz="0" iyy="0.0102072" iyz="0" izz="0.00735615"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0 0.21" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="110" velocity="2.4435"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <mass value="2.1633"/>
      <inertia ixx="0.00439871" ixy="0" ixz="0" iyy="0.00439871" iyz="0" izz="0.00270413"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.13"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.13"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="40" velocity="3.1416"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 0 0.0105" rpy="0 0 0"/>
      <mass value="2.3466"/>
      <inertia ixx="0.00155286" ixy="0" ixz="0" iyy="0.00155286" iyz="0" izz="0.00293325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.021"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.021"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="40" velocity="3.1416"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <mass value="3.129"/>
      <inertia ixx="0.00248364" ixy="0" ixz="0" iyy="0.00248364" iyz="0" izz="0.00391125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>

  <link name="iiwa_link_ee"/>
</robot>
