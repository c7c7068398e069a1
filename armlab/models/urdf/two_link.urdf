<?xml version="1.0"?>
<!--
  armlab's two-link arm of the seed's Chapter 4 (Fig. 4.1, Eqs. (4.42)-(4.46)).

  Physical parameters as stated in Sec. 4.3 of the seed:
    link 1:   m1 = 1 kg,  l1 = 1 m,  lc1 = 0.5 m,  I1 = 0.12 kg m^2 (about its COM)
    end link: me = 2 kg,  lce = 0.6 m,  Ie = 0.25 kg m^2,  delta_e = 0 (COM on the link axis)
  so that a1 = 3.34, a2 = 0.97, a3 = 1.2, a4 = 0 kg m^2.

  The arm moves in the vertical x-z plane of the base; gravity acts along -z.
  Both joints turn about +y. A rotation by q about +y takes the link's +x axis to
  (cos q, 0, -sin q), so the height of a point at distance r along link 1 is
  -r sin(q1): this is exactly the sign of G in (4.44),
    G1 = -(m1 lc1 + me l1) g cos(q1) - me g lce cos(q1 + q2),  G2 = -me g lce cos(q1 + q2).
  q = (0, 0) is the arm stretched out horizontally; q = (-pi/2, 0) is the arm fully
  extended straight up (the unstable equilibrium); q = (pi/2, 0) hangs straight down.

  Only iyy (the inertia about the joint axes) enters planar motion; ixx and izz are
  those of a thin rod along x (izz = iyy, small ixx) so that the tensor is physical.
-->
<robot name="two_link">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>
    </inertial>
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <transmission name="joint1_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="joint2_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
