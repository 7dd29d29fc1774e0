<?xml version="1.0"?>
<!--
  assist6: a 6-DOF wheelchair-mountable assistive arm of the Kinova class, written for glovetwin.

  Layout: yaw / pitch / pitch / roll / pitch / roll, then a two-finger parallel gripper with
  prismatic fingers. Shoulder-to-TCP reach 0.895 m (0.43 m upper arm, 0.30 m forearm to the wrist
  pitch axis, 0.165 m wrist + gripper). Total mass about 6.6 kg, effort and velocity limits in the
  range of Kinova Jaco / Gen3 actuators. Masses and inertias are those of the solid primitives
  drawn below (cylinders and boxes), so the URDF is self-consistent.

  Finger joint value q is the distance (m) from the gripper's mid-plane to the pad's inner face:
  0.05 fully open (10 cm gap), 0 fully closed.
-->
<robot name="assist6">
  <material name="carbon"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="aluminium"><color rgba="0.72 0.74 0.78 1"/></material>
  <material name="pad"><color rgba="0.2 0.4 0.8 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0027"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.10"/></geometry>
      <material name="carbon"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.10"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="40" velocity="1.4"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00254" ixy="0" ixz="0" iyy="0.00254" iyz="0" izz="0.00197"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.12"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.10"/></geometry>
    </collision>
  </link>

  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="40" velocity="1.2"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 0.215" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0191" ixy="0" ixz="0" iyy="0.0191" iyz="0" izz="0.00122"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.43"/></geometry>
      <material name="carbon"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.33"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0 0.43" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="25" velocity="1.4"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00336" ixy="0" ixz="0" iyy="0.00336" iyz="0" izz="0.00072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.20"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="wrist_roll_1" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="10" velocity="1.6"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000684" ixy="0" ixz="0" iyy="0.000684" iyz="0" izz="0.000368"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.10"/></geometry>
      <material name="carbon"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
    </collision>
  </link>

  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3" upper="2.3" effort="10" velocity="1.6"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00042" ixy="0" ixz="0" iyy="0.00042" iyz="0" izz="0.000306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
    </collision>
  </link>

  <joint name="wrist_roll_2" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="gripper_link"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="10" velocity="2.0"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>

  <link name="gripper_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000571" ixy="0" ixz="0" iyy="0.000217" iyz="0" izz="0.000654"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.04"/></geometry>
      <material name="carbon"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.13 0.04"/></geometry>
    </collision>
  </link>

  <joint name="finger_left" type="prismatic">
    <parent link="gripper_link"/>
    <child link="finger_left_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.05" effort="20" velocity="0.15"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>

  <link name="finger_left_link">
    <inertial>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0000252" ixy="0" ixz="0" iyy="0.0000265" iyz="0" izz="0.0000027"/>
    </inertial>
    <visual>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>

  <joint name="finger_right" type="prismatic">
    <parent link="gripper_link"/>
    <child link="finger_right_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="20" velocity="0.15"/>
    <dynamics damping="1.0" friction="0.0"/>
  </joint>

  <link name="finger_right_link">
    <inertial>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0000252" ixy="0" ixz="0" iyy="0.0000265" iyz="0" izz="0.0000027"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.012 0.07"/></geometry>
    </collision>
  </link>

  <!-- Tool centre point: between the pads, where a grasped ball's centre sits. z points out of the palm. -->
  <joint name="tcp_joint" type="fixed">
    <parent link="gripper_link"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.085" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
</robot>
