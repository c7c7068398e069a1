<?xml version="1.0"?>
<!-- A made-up 6-DOF serial arm (not a real robot): six_dof_arm.urdf with an S-R-S
     shoulder whose first and third axes (z) are coaxial at q2 = 0, with a slender
     upper arm between them (its inertia about that axis 3e-4 kg m^2), as on 7-DOF
     arms of that kind. Where the path crosses q2 = 0 the inertia the j1 - j3 twist
     feels collapses, and a per-joint local damping sized at the start pose gives a
     mode of several hundred 1/s: the fixture of the delay loop's stiff-substep rule.
     Principal moments satisfy the triangle inequalities. -->
<robot name="coaxial_shoulder_test_arm">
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
    <limit lower="-2.8" upper="2.8" effort="80" velocity="2.5"/>
    <dynamics damping="0.4" friction="0.3"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0 0.18"/><mass value="2.6"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="80" velocity="2.5"/>
    <dynamics damping="0.5" friction="0.2"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0.03 0.1 0.05" rpy="-0.3 0.2 0.0"/><mass value="1.9"/>
      <inertia ixx="0.018" ixy="0.001" ixz="-0.0005" iyy="0.009" iyz="0.0007" izz="0.016"/></inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="3.0"/>
    <dynamics damping="0.3" friction="0.15"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0.12 -0.01 0.0" rpy="0.5 0 0"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.010"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.02 0.28 0.04" rpy="-0.4 0 0.6"/><axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="20" velocity="3.5"/>
    <dynamics damping="0.2" friction="0.1"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0.02 0.03 0.06" rpy="0.1 0.2 0.3"/><mass value="0.8"/>
      <inertia ixx="0.0016" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0012"/></inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.22 0.0 -0.03" rpy="0 -0.5 0"/><axis xyz="0.7071067811865476 0.7071067811865476 0"/>
    <limit lower="-2.0" upper="2.0" effort="15" velocity="4.0"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0.0 0.01 0.03"/><mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.03 0.02 0.1" rpy="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="4.5"/>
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
