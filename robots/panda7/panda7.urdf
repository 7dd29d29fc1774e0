<?xml version="1.0"?>
<!--
panda7: a Franka Emika Panda-like 7-DOF arm with its parallel gripper, written for glovetwin.

  Kinematics from Franka's published description: joint origins (the DH table of the Franka
  Control Interface documentation, as in franka_description, Apache-2.0), joint limits, efforts,
  velocities and link masses. Geometry is simplified to cylinders and boxes; Franka's meshes are
  not included. The second finger is a mimic of the first (multiplier 1), as in Franka's URDF;
  finger value q is the distance (m) from the gripper's mid-plane to the pad's inner face,
  0.04 open (8 cm gap), 0 closed. The tool centre point panda_hand_tcp sits 0.1034 m out of the
  hand, between the pads, as Franka's does.

  Written by robots/tools/write_urdfs.py; edit that, not this file.
-->
<robot name="panda7">
  <material name="white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="pad"><color rgba="0.2 0.4 0.8 1"/></material>

  <link name="panda_link0">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="2.92"/>
      <inertia ixx="0.0178363" ixy="0" ixz="0" iyy="0.0178363" iyz="0" izz="0.005256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link1">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="4.97"/>
      <inertia ixx="0.0114724" ixy="0" ixz="0" iyy="0.0114724" iyz="0" izz="0.008946"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link2">
    <inertial>
      <origin xyz="0 -0.125 0" rpy="0 1.5708 -1.5708"/>
      <mass value="0.646"/>
      <inertia ixx="0.00394598" ixy="0" ixz="0" iyy="0.00394598" iyz="0" izz="0.0011628"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.125 0" rpy="0 1.5708 -1.5708"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 -0.125 0" rpy="0 1.5708 -1.5708"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link3">
    <inertial>
      <origin xyz="0.04125 0 -0.09" rpy="0 0.942 0"/>
      <mass value="3.23"/>
      <inertia ixx="0.0052437" ixy="0" ixz="0" iyy="0.0052437" iyz="0" izz="0.00488537"/>
    </inertial>
    <visual>
      <origin xyz="0.04125 0 -0.09" rpy="0 0.942 0"/>
      <geometry><cylinder radius="0.055" length="0.102011"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.04125 0 -0.09" rpy="0 0.942 0"/>
      <geometry><cylinder radius="0.055" length="0.102011"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.04125 0.15 0" rpy="0 1.5708 1.83916"/>
      <mass value="3.59"/>
      <inertia ixx="0.0316761" ixy="0" ixz="0" iyy="0.0316761" iyz="0" izz="0.00542987"/>
    </inertial>
    <visual>
      <origin xyz="-0.04125 0.15 0" rpy="0 1.5708 1.83916"/>
      <geometry><cylinder radius="0.055" length="0.311137"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.04125 0.15 0" rpy="0 1.5708 1.83916"/>
      <geometry><cylinder radius="0.055" length="0.311137"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.23"/>
      <inertia ixx="0.00472269" ixy="0" ixz="0" iyy="0.00472269" iyz="0" izz="0.00124537"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link6">
    <inertial>
      <origin xyz="0.044 0 0" rpy="0 1.5708 0"/>
      <mass value="1.67"/>
      <inertia ixx="0.00192314" ixy="0" ixz="0" iyy="0.00192314" iyz="0" izz="0.00169087"/>
    </inertial>
    <visual>
      <origin xyz="0.044 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.045" length="0.088"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.045" length="0.088"/></geometry>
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

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>

  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.735"/>
      <inertia ixx="0.000764094" ixy="0" ixz="0" iyy="0.000764094" iyz="0" izz="0.000744187"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

  <link name="panda_link8"/>

  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.785398"/>
  </joint>

  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.00258542" ixy="0" ixz="0" iyy="0.000371083" iyz="0" izz="0.00265233"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <geometry><box size="0.06 0.2 0.05"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <geometry><box size="0.06 0.2 0.05"/></geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <dynamics damping="1" friction="0"/>
  </joint>

  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.006 0.027" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.275e-05" ixy="0" ixz="0" iyy="1.72542e-05" iyz="0" izz="5.70417e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.006 0.027" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.054"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.006 0.027" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.054"/></geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <dynamics damping="1" friction="0"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>

  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 -0.006 0.027" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.275e-05" ixy="0" ixz="0" iyy="1.72542e-05" iyz="0" izz="5.70417e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 0.027" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.054"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0.027" rpy="0 0 0"/>
      <geometry><box size="0.035 0.012 0.054"/></geometry>
    </collision>
  </link>

  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>

  <link name="panda_hand_tcp"/>
</robot>
