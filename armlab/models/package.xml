<?xml version="1.0"?>
<package format="2">
  <name>armlab_models</name>
  <version>0.1.0</version>
  <description>armlab's robot models: the Baxter arms derived from Rethink Robotics' baxter_common URDF.</description>
  <maintainer email="armlab@example.org">armlab</maintainer>
  <license>BSD</license>
</package>
