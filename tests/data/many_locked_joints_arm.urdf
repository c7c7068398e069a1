<?xml version="1.0"?>
<!-- Fixture: a two-link arm carrying a six-finger hand of 36 movable joints, all off the chain base -> fore (locked at zero, their mass carried). Made-up inertias. -->
<robot name="many_locked_joints_arm">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0 0 0.1"/><mass value="1.2"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
  <link name="fore"><inertial><origin xyz="0 0 0.1"/><mass value="0.8"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="2"/></joint>
  <link name="palm"><inertial><origin xyz="0 0 0.03"/><mass value="0.4"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial></link>
  <joint name="palm_joint" type="fixed"><parent link="fore"/><child link="palm"/><origin xyz="0 0 0.25"/></joint>
  <link name="finger0_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_0_joint" type="revolute"><parent link="palm"/><child link="finger0_0"/><origin xyz="-0.025 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger0_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_1_joint" type="revolute"><parent link="finger0_0"/><child link="finger0_1"/><origin xyz="-0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger0_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_2_joint" type="revolute"><parent link="finger0_1"/><child link="finger0_2"/><origin xyz="-0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger0_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_3_joint" type="revolute"><parent link="finger0_2"/><child link="finger0_3"/><origin xyz="-0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger0_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_4_joint" type="revolute"><parent link="finger0_3"/><child link="finger0_4"/><origin xyz="-0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger0_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger0_5_joint" type="revolute"><parent link="finger0_4"/><child link="finger0_5"/><origin xyz="-0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_0_joint" type="revolute"><parent link="palm"/><child link="finger1_0"/><origin xyz="-0.015 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_1_joint" type="revolute"><parent link="finger1_0"/><child link="finger1_1"/><origin xyz="-0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_2_joint" type="revolute"><parent link="finger1_1"/><child link="finger1_2"/><origin xyz="-0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_3_joint" type="revolute"><parent link="finger1_2"/><child link="finger1_3"/><origin xyz="-0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_4_joint" type="revolute"><parent link="finger1_3"/><child link="finger1_4"/><origin xyz="-0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger1_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger1_5_joint" type="revolute"><parent link="finger1_4"/><child link="finger1_5"/><origin xyz="-0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_0_joint" type="revolute"><parent link="palm"/><child link="finger2_0"/><origin xyz="-0.005 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_1_joint" type="revolute"><parent link="finger2_0"/><child link="finger2_1"/><origin xyz="-0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_2_joint" type="revolute"><parent link="finger2_1"/><child link="finger2_2"/><origin xyz="-0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_3_joint" type="revolute"><parent link="finger2_2"/><child link="finger2_3"/><origin xyz="-0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_4_joint" type="revolute"><parent link="finger2_3"/><child link="finger2_4"/><origin xyz="-0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger2_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger2_5_joint" type="revolute"><parent link="finger2_4"/><child link="finger2_5"/><origin xyz="-0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_0_joint" type="revolute"><parent link="palm"/><child link="finger3_0"/><origin xyz="0.005 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_1_joint" type="revolute"><parent link="finger3_0"/><child link="finger3_1"/><origin xyz="0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_2_joint" type="revolute"><parent link="finger3_1"/><child link="finger3_2"/><origin xyz="0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_3_joint" type="revolute"><parent link="finger3_2"/><child link="finger3_3"/><origin xyz="0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_4_joint" type="revolute"><parent link="finger3_3"/><child link="finger3_4"/><origin xyz="0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger3_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger3_5_joint" type="revolute"><parent link="finger3_4"/><child link="finger3_5"/><origin xyz="0.005 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_0_joint" type="revolute"><parent link="palm"/><child link="finger4_0"/><origin xyz="0.015 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_1_joint" type="revolute"><parent link="finger4_0"/><child link="finger4_1"/><origin xyz="0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_2_joint" type="revolute"><parent link="finger4_1"/><child link="finger4_2"/><origin xyz="0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_3_joint" type="revolute"><parent link="finger4_2"/><child link="finger4_3"/><origin xyz="0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_4_joint" type="revolute"><parent link="finger4_3"/><child link="finger4_4"/><origin xyz="0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger4_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger4_5_joint" type="revolute"><parent link="finger4_4"/><child link="finger4_5"/><origin xyz="0.015 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_0"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_0_joint" type="revolute"><parent link="palm"/><child link="finger5_0"/><origin xyz="0.025 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_1"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_1_joint" type="revolute"><parent link="finger5_0"/><child link="finger5_1"/><origin xyz="0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_2"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_2_joint" type="revolute"><parent link="finger5_1"/><child link="finger5_2"/><origin xyz="0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_3"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_3_joint" type="revolute"><parent link="finger5_2"/><child link="finger5_3"/><origin xyz="0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_4"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_4_joint" type="revolute"><parent link="finger5_3"/><child link="finger5_4"/><origin xyz="0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
  <link name="finger5_5"><inertial><origin xyz="0 0 0.01"/><mass value="0.01"/><inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger5_5_joint" type="revolute"><parent link="finger5_4"/><child link="finger5_5"/><origin xyz="0.025 0 0.02"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="3"/></joint>
</robot>
