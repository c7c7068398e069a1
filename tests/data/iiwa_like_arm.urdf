<?xml version="1.0"?>
<!-- A made-up iiwa-like 7-joint arm: rotated joint frames (rpy), an axis along -z, a continuous last joint, a fixed mount, flange and tool. Made-up inertias. -->
<robot name="iiwa_like">
  <link name="world_base"/>
  <link name="base"><inertial><origin xyz="0 0 0.05"/><mass value="4"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="world_base"/><child link="base"/><origin xyz="0 0 0.1" rpy="0 0 0.3"/></joint>
  <link name="l1"><inertial><origin xyz="0 -0.03 0.12"/><mass value="4"/><inertia ixx="0.1" iyy="0.09" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.15"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="176" velocity="1.7"/></joint>
  <link name="l2"><inertial><origin xyz="0.0003 0.059 0.042"/><mass value="4"/><inertia ixx="0.05" iyy="0.018" izz="0.044" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.19" rpy="1.5708 0 3.1416"/><axis xyz="0 0 1"/><limit lower="-2.0" upper="2.0" effort="176" velocity="1.7"/></joint>
  <link name="l3"><inertial><origin xyz="0 0.03 0.13"/><mass value="3"/><inertia ixx="0.08" iyy="0.075" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0.21 0" rpy="1.5708 0 3.1416"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="110" velocity="1.7"/></joint>
  <link name="l4"><inertial><origin xyz="0 0.067 0.034"/><mass value="2.7"/><inertia ixx="0.03" iyy="0.01" izz="0.029" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0 0.19" rpy="1.5708 0 0"/><axis xyz="0 0 -1"/><limit lower="-2.0" upper="2.0" effort="110" velocity="2.2"/></joint>
  <link name="l5"><inertial><origin xyz="0.0001 0.021 0.076"/><mass value="1.7"/><inertia ixx="0.02" iyy="0.018" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0 0.21 0" rpy="-1.5708 3.1416 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="110" velocity="2.3"/></joint>
  <link name="l6"><inertial><origin xyz="0 0.0006 0.0004"/><mass value="1.8"/><inertia ixx="0.005" iyy="0.0036" izz="0.0047" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0 0.06 0.18" rpy="1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-2.0" upper="2.0" effort="40" velocity="3.1"/></joint>
  <link name="l7"><inertial><origin xyz="0 0 0.02"/><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j7" type="continuous"><parent link="l6"/><child link="l7"/><origin xyz="0 0.081 0.06" rpy="-1.5708 3.1416 0"/><axis xyz="0 0 1"/><limit effort="40" velocity="3.1"/></joint>
  <link name="flange"/>
  <joint name="flange_joint" type="fixed"><parent link="l7"/><child link="flange"/><origin xyz="0 0 0.045"/></joint>
  <link name="tool"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="flange"/><child link="tool"/><origin xyz="0 0 0.05"/></joint>
</robot>
