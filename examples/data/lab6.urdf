<?xml version="1.0"?>
<!-- armlab test/example arm "lab6": a UR5-like 6-DOF arm. Kinematics and link masses
     after Universal Robots' published UR5 parameters; inertias of solid cylinders.
     Not a calibrated model of any robot: a second serial arm for tests and examples. -->
<robot name="lab6">
  <link name="world_mount"/>
  <joint name="mount_joint" type="fixed"><parent link="world_mount"/><child link="base_link"/><origin xyz="0 0 0.02" rpy="0 0 0"/></joint>
  <link name="base_link"><inertial><mass value="4.0"/><origin xyz="0 0 0"/><inertia ixx="0.00443" ixy="0" ixz="0" iyy="0.00443" iyz="0" izz="0.0072"/></inertial></link>
  <link name="shoulder_link"><inertial><mass value="3.7"/><origin xyz="0 0 0" rpy="0 0 0"/><inertia ixx="0.00777" ixy="0" ixz="0" iyy="0.00777" iyz="0" izz="0.00666"/></inertial><visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></visual></link>
  <link name="upper_arm_link"><inertial><mass value="8.393"/><origin xyz="0 0 0.2125" rpy="0 0 0"/><inertia ixx="0.132451" ixy="0" ixz="0" iyy="0.132451" iyz="0" izz="0.012237"/></inertial><visual><origin xyz="0 0 0.2125"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></visual></link>
  <link name="forearm_link"><inertial><mass value="2.275"/><origin xyz="0 0 0.196" rpy="0 0 0"/><inertia ixx="0.0300421" ixy="0" ixz="0" iyy="0.0300421" iyz="0" izz="0.00182"/></inertial><visual><origin xyz="0 0 0.196"/><geometry><cylinder radius="0.04" length="0.392"/></geometry></visual></link>
  <link name="wrist_1_link"><inertial><mass value="1.219"/><origin xyz="0 0 0" rpy="0 0 0"/><inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0009752" iyz="0" izz="0.0019504"/></inertial><visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></visual></link>
  <link name="wrist_2_link"><inertial><mass value="1.219"/><origin xyz="0 0 0" rpy="0 0 0"/><inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/></inertial><visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></visual></link>
  <link name="wrist_3_link"><inertial><mass value="0.1879"/><origin xyz="0 0 0" rpy="0 0 0"/><inertia ixx="0.000114306" ixy="0" ixz="0" iyy="0.00015032" iyz="0" izz="0.000114306"/></inertial><visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.04" length="0.05"/></geometry></visual></link>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link"/><child link="shoulder_link"/><origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/><dynamics damping="0.5"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/><origin xyz="0 0.13585 0" rpy="0 1.5708 0"/><axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/><dynamics damping="0.5"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/><origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/><dynamics damping="0.5"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/><origin xyz="0 0 0.39225" rpy="0 1.5708 0"/><axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="28" velocity="3.2"/><dynamics damping="0.5"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/><origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.1416" upper="3.1416" effort="28" velocity="3.2"/><dynamics damping="0.5"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/><origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="28" velocity="3.2"/><dynamics damping="0.5"/></joint>
  <link name="flange"><inertial><mass value="0.35"/><origin xyz="0 0.02 0"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/></inertial></link>
  <joint name="flange_joint" type="fixed"><parent link="wrist_3_link"/><child link="flange"/><origin xyz="0 0.0823 0" rpy="0 0 1.570796"/></joint>
  <link name="tool0"/>
  <joint name="tool0_joint" type="fixed"><parent link="flange"/><child link="tool0"/><origin xyz="0 0.05 0" rpy="-1.570796 0 0"/></joint>
  <link name="camera_link"/>
  <joint name="camera_joint" type="fixed"><parent link="forearm_link"/><child link="camera_link"/><origin xyz="0.05 0 0.2"/></joint>
</robot>
