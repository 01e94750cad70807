<?xml version="1.0"?>
<!--
  arm13: robots/dual-arm20.urdf's base with its arm 1 alone, the shoulder moved to the
  base's centre line (y = 0); 13 DOF. Joint order (q7..q13): k1_shoulder_yaw, k1_shoulder_pitch, k1_upper_roll, k1_elbow_pitch, k1_fore_roll, k1_wrist_pitch, k1_wrist_yaw.
  Written by robots/one_arm.py; the dynamics read only the inertials.
-->
<robot name="arm13">
  <link name="base">
    <visual><origin xyz="0 0 0" rpy="0 0 0" /><geometry><box size="0.75 0.75 0.75" /></geometry><material name="gold"><color rgba="0.85 0.7 0.3 1" /></material></visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="100" />
      <inertia ixx="9.3" ixy="0" ixz="0" iyy="9.3" iyz="0" izz="9.3" />
    </inertial>
  </link>


  <link name="shoulder_1">
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.06" length="0.2" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.009" ixy="0" ixz="0" iyy="0.0211667" iyz="0" izz="0.0211667" />
    </inertial>
  </link>
  <joint name="k1_shoulder_yaw" type="revolute">
    <parent link="base" />
    <child link="shoulder_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="upper_a_1">
    <visual><origin xyz="0.1875 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.04" length="0.375" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.1875 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.0605938" iyz="0" izz="0.0605938" />
    </inertial>
  </link>
  <joint name="k1_shoulder_pitch" type="revolute">
    <parent link="shoulder_1" />
    <child link="upper_a_1" />
    <origin xyz="0.2 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="upper_b_1">
    <visual><origin xyz="0.1875 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.04" length="0.375" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.1875 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.0605938" iyz="0" izz="0.0605938" />
    </inertial>
  </link>
  <joint name="k1_upper_roll" type="revolute">
    <parent link="upper_a_1" />
    <child link="upper_b_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="fore_a_1">
    <visual><origin xyz="0.1875 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.035" length="0.375" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.1875 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.0030625" ixy="0" ixz="0" iyy="0.060125" iyz="0" izz="0.060125" />
    </inertial>
  </link>
  <joint name="k1_elbow_pitch" type="revolute">
    <parent link="upper_b_1" />
    <child link="fore_a_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="fore_b_1">
    <visual><origin xyz="0.1875 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.035" length="0.375" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.1875 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.0030625" ixy="0" ixz="0" iyy="0.060125" iyz="0" izz="0.060125" />
    </inertial>
  </link>
  <joint name="k1_fore_roll" type="revolute">
    <parent link="fore_a_1" />
    <child link="fore_b_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="wrist_1">
    <visual><origin xyz="0.05 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.03" length="0.1" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0" />
      <mass value="1" />
      <inertia ixx="0.00045" ixy="0" ixz="0" iyy="0.00105833" iyz="0" izz="0.00105833" />
    </inertial>
  </link>
  <joint name="k1_wrist_pitch" type="revolute">
    <parent link="fore_b_1" />
    <child link="wrist_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="hand_1">
    <visual><origin xyz="0.05 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.025" length="0.1" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.00015625" ixy="0" ixz="0" iyy="0.000494792" iyz="0" izz="0.000494792" />
    </inertial>
  </link>
  <joint name="k1_wrist_yaw" type="revolute">
    <parent link="wrist_1" />
    <child link="hand_1" />
    <origin xyz="0.1 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  </robot>
