<?xml version="1.0"?>
<!-- Test arm with a prismatic joint between revolute ones, on tilted axes, so the
     Euler-Lagrange oracle's derivatives are exercised for slider-before-hinge and
     hinge-before-slider. Made-up inertias. -->
<robot name="slider_arm">
  <link name="base"/>
  <link name="column"><inertial><origin xyz="0.02 0 0.1"/><mass value="3.0"/>
    <inertia ixx="0.04" ixy="0.001" ixz="0" iyy="0.05" iyz="0.002" izz="0.02"/></inertial></link>
  <joint name="turn" type="revolute"><parent link="base"/><child link="column"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="80" velocity="2"/></joint>
  <link name="carriage"><inertial><origin xyz="0.05 0.01 0"/><mass value="1.5"/>
    <inertia ixx="0.006" ixy="0" ixz="0.0005" iyy="0.008" iyz="0" izz="0.007"/></inertial></link>
  <joint name="reach" type="prismatic"><parent link="column"/><child link="carriage"/>
    <origin xyz="0 0 0.3" rpy="0.2 -0.1 0.3"/><axis xyz="0.8 0 0.6"/><limit lower="-0.2" upper="0.4" effort="150" velocity="0.5"/></joint>
  <link name="forearm"><inertial><origin xyz="0.12 0 0.01"/><mass value="0.9"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.005" iyz="0.0003" izz="0.005"/></inertial></link>
  <joint name="elbow" type="revolute"><parent link="carriage"/><child link="forearm"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="2"/></joint>
  <link name="slide2"><inertial><origin xyz="0 0 0.02"/><mass value="0.4"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/></inertial></link>
  <joint name="extend" type="prismatic"><parent link="forearm"/><child link="slide2"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="50" velocity="0.3"/></joint>
</robot>
