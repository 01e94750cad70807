<?xml version="1.0"?>
<!--
  dual-arm12: sffr14 without its antenna — a free-floating base and two
  3-DOF arms, 12 DOF (the stack sizes itself from this file: no code names
  its joint count). Same base, arms and inertials as robots/sffr14.urdf.

  Joint order (q7..q12):
    j1_shoulder1_yaw (z), j2_upper1_pitch (y), j3_fore1_pitch (y)   arm 1 (+y side)
    j4_shoulder2_yaw (z), j5_upper2_pitch (y), j6_fore2_pitch (y)   arm 2 (-y side)
  End-effector points: (0.75, 0, 0) in fore_1 and in fore_2. Total mass 150 kg.
-->
<robot name="dual-arm12">
  <link name="base">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.75 0.75 0.75"/></geometry><material name="gold"><color rgba="0.85 0.7 0.3 1"/></material></visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="100"/>
      <inertia ixx="9.3" ixy="0" ixz="0" iyy="9.3" iyz="0" izz="9.3"/>
    </inertial>
  </link>

  <link name="shoulder_1">
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.06" length="0.2"/></geometry><material name="grey"><color rgba="0.6 0.6 0.65 1"/></material></visual>
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="j1_shoulder1_yaw" type="revolute">
    <parent link="base"/>
    <child link="shoulder_1"/>
    <origin xyz="0.375 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>

  <link name="upper_1">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.04" length="0.75"/></geometry><material name="white"><color rgba="0.9 0.9 0.9 1"/></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
  </link>
  <joint name="j2_upper1_pitch" type="revolute">
    <parent link="shoulder_1"/>
    <child link="upper_1"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>

  <link name="fore_1">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.035" length="0.75"/></geometry><material name="white"><color rgba="0.9 0.9 0.9 1"/></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
  </link>
  <joint name="j3_fore1_pitch" type="revolute">
    <parent link="upper_1"/>
    <child link="fore_1"/>
    <origin xyz="0.75 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>

  <link name="shoulder_2">
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.06" length="0.2"/></geometry><material name="grey"><color rgba="0.6 0.6 0.65 1"/></material></visual>
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="j4_shoulder2_yaw" type="revolute">
    <parent link="base"/>
    <child link="shoulder_2"/>
    <origin xyz="0.375 -0.25 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>

  <link name="upper_2">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.04" length="0.75"/></geometry><material name="white"><color rgba="0.9 0.9 0.9 1"/></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
  </link>
  <joint name="j5_upper2_pitch" type="revolute">
    <parent link="shoulder_2"/>
    <child link="upper_2"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>

  <link name="fore_2">
    <visual><origin xyz="0.375 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.035" length="0.75"/></geometry><material name="white"><color rgba="0.9 0.9 0.9 1"/></material></visual>
    <inertial>
      <origin xyz="0.375 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
  </link>
  <joint name="j6_fore2_pitch" type="revolute">
    <parent link="upper_2"/>
    <child link="fore_2"/>
    <origin xyz="0.75 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1.0"/>
  </joint>
</robot>
