<?xml version="1.0"?>
<!-- armlab test arm "skew5": five revolute joints whose axes are not all frame axes
     (Pinocchio reads them as RevoluteUnaligned, RX, RY, and negative axes), rotated joint
     origins, offset centres of mass and full inertia tensors, a fixed joint inside the
     chain and a continuous joint. Not a robot: a fixture for the compiled kernels'
     canonicalization (tests/models/kernels). -->
<robot name="skew5">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.01 -0.02 0.08" rpy="0.1 0.2 0.3"/><mass value="3.2"/><inertia ixx="0.031" ixy="0.002" ixz="-0.001" iyy="0.027" iyz="0.0015" izz="0.018"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0.01 -0.02" rpy="0 0.3 0"/><mass value="2.4"/><inertia ixx="0.012" ixy="-0.001" ixz="0.0008" iyy="0.035" iyz="0.0005" izz="0.033"/></inertial></link>
  <link name="l2b"><inertial><origin xyz="0.05 0 0.01"/><mass value="0.4"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0005"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.02 0.11 0.01" rpy="-0.2 0 0.4"/><mass value="1.7"/><inertia ixx="0.016" ixy="0.0012" ixz="0.0004" iyy="0.006" iyz="-0.0007" izz="0.015"/></inertial></link>
  <link name="l4"><inertial><origin xyz="-0.01 0.02 0.06"/><mass value="0.9"/><inertia ixx="0.004" ixy="0.0003" ixz="-0.0002" iyy="0.0045" iyz="0.0001" izz="0.0021"/></inertial></link>
  <link name="l5"><inertial><origin xyz="0.0 0.01 0.03" rpy="0.5 -0.1 0.2"/><mass value="0.5"/><inertia ixx="0.0011" ixy="0.0001" ixz="0.00005" iyy="0.0009" iyz="-0.0001" izz="0.0007"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0.05 -0.1 0.2"/><axis xyz="0.6 0 0.8"/><limit lower="-2.5" upper="2.5" effort="80" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.02 0.03 0.16" rpy="1.5708 0 0.3"/><axis xyz="0 -1 0"/><limit lower="-2" upper="2" effort="60" velocity="2"/></joint>
  <joint name="j2b" type="fixed"><parent link="l2"/><child link="l2b"/><origin xyz="0.3 0 0" rpy="0 0 0.7"/></joint>
  <joint name="j3" type="revolute"><parent link="l2b"/><child link="l3"/><origin xyz="0.05 0.0 0.02" rpy="0 -0.4 0"/><axis xyz="1 0 0"/><limit lower="-2.8" upper="2.8" effort="40" velocity="3"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/><origin xyz="0 0.22 0" rpy="-1.2 0.1 0"/><axis xyz="0 0 -1"/><limit effort="20" velocity="3"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0.01 0 0.12" rpy="0.3 0.3 -0.3"/><axis xyz="0.267 -0.534 0.802"/><limit lower="-3" upper="3" effort="10" velocity="4"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool"/><origin xyz="0 0 0.05"/></joint>
</robot>
