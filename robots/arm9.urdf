<?xml version="1.0"?>
<!--
  arm9: robots/dual-arm12.urdf's base with its arm 1 alone, the shoulder moved to the
  base's centre line (y = 0); 9 DOF. Joint order (q7..q9): j1_shoulder1_yaw, j2_upper1_pitch, j3_fore1_pitch.
  Written by robots/one_arm.py; the dynamics read only the inertials.
-->
<robot name="arm9">
  <link name="base">
    <visual><origin xyz="0 0 0" rpy="0 0 0" /><geometry><box size="0.75 0.75 0.75" /></geometry><material name="gold"><color rgba="0.85 0.7 0.3 1" /></material></visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="100" />
      <inertia ixx="9.3" ixy="0" ixz="0" iyy="9.3" iyz="0" izz="9.3" />
    </inertial>
  </link>

  <link name="shoulder_1">
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.06" length="0.2" /></geometry><material name="grey"><color rgba="0.6 0.6 0.65 1" /></material></visual>
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0" />
      <mass value="5" />
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02" />
    </inertial>
  </link>
  <joint name="j1_shoulder1_yaw" type="revolute">
    <parent link="base" />
    <child link="shoulder_1" />
    <origin xyz="0.375 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="upper_1">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.04" length="0.75" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0" />
      <mass value="10" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47" />
    </inertial>
  </link>
  <joint name="j2_upper1_pitch" type="revolute">
    <parent link="shoulder_1" />
    <child link="upper_1" />
    <origin xyz="0.2 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  <link name="fore_1">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0" /><geometry><cylinder radius="0.035" length="0.75" /></geometry><material name="white"><color rgba="0.9 0.9 0.9 1" /></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0" />
      <mass value="10" />
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47" />
    </inertial>
  </link>
  <joint name="j3_fore1_pitch" type="revolute">
    <parent link="upper_1" />
    <child link="fore_1" />
    <origin xyz="0.75 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0" />
  </joint>

  </robot>
