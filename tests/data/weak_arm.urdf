<?xml version="1.0"?>
<!-- A made-up 6-DOF serial arm with weak actuators (not a real robot): the links of
     six_dof_arm.urdf with a fifth of its effort limits, as on humanoid arms whose
     shoulder holds little more than the arm's own weight. The generic path at the
     centre of the joint ranges needs more torque than the limits allow (the plant
     clamps at them): the fixture of the generic path's effort rule. -->
<robot name="weak_test_arm">
  <link name="world_base"/>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="4.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="world_base"/><child link="base_link"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.0 0.4"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.01 0.02 0.12" rpy="0.2 -0.1 0.3"/><mass value="3.2"/>
      <inertia ixx="0.031" ixy="0" ixz="0" iyy="0.027" iyz="0" izz="0.012"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="16" velocity="2.5"/>
    <dynamics damping="0.4" friction="0.3"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.18 0.01 -0.02" rpy="0.0 0.4 0.1"/><mass value="2.6"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.041" iyz="0" izz="0.039"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.05 0.03 0.2" rpy="0.3 0 -0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="16" velocity="2.5"/>
    <dynamics damping="0.5" friction="0.2"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0.03 0.1 0.05" rpy="-0.3 0.2 0.0"/><mass value="1.9"/>
      <inertia ixx="0.018" ixy="0.001" ixz="-0.0005" iyy="0.009" iyz="0.0007" izz="0.016"/></inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.35 0 0.02" rpy="0 0.1 0.25"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="8" velocity="3.0"/>
    <dynamics damping="0.3" friction="0.15"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0.12 -0.01 0.0" rpy="0.5 0 0"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.010"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.02 0.28 0.04" rpy="-0.4 0 0.6"/><axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="4" velocity="3.5"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0.02 0.03 0.06" rpy="0.1 0.2 0.3"/><mass value="0.8"/>
      <inertia ixx="0.0016" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0012"/></inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.22 0.0 -0.03" rpy="0 -0.5 0"/><axis xyz="0.7071067811865476 0.7071067811865476 0"/>
    <limit lower="-2.0" upper="2.0" effort="3" velocity="4.0"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0.0 0.01 0.03"/><mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.03 0.02 0.1" rpy="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.1" upper="3.1" effort="2" velocity="4.5"/>
    <dynamics damping="0.05" friction="0.02"/>
  </joint>
  <link name="tool">
    <inertial><origin xyz="0.06 0 0.01" rpy="0 0.3 0"/><mass value="0.6"/>
      <inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0009"/></inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="link6"/><child link="tool"/>
    <origin xyz="0.05 0 0.04" rpy="0 0 0.3"/>
  </joint>
  <link name="tool_tip"/>
  <joint name="tip_mount" type="fixed">
    <parent link="tool"/><child link="tool_tip"/>
    <origin xyz="0.12 0 0"/>
  </joint>
</robot>
