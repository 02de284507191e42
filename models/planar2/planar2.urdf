<?xml version="1.0"?>
<!-- A 2-link planar arm in the vertical x-z plane (both joints about +y), for fast tests.
     Made-up but physically consistent numbers: 1.0 m and 0.8 m links as uniform rods,
     a 5 kg point-like payload at the tip. -->
<robot name="planar2">
  <link name="base_link"/>
  <link name="link_1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="1.6767" iyz="0" izz="1.6767"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.5383" iyz="0" izz="0.5383"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="600" velocity="3.14"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="200" velocity="3.14"/>
  </joint>
  <link name="tool0"/>
  <joint name="link_2-tool0" type="fixed">
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="tool0"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="tool0-payload" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="tool0"/>
    <child link="payload"/>
  </joint>
</robot>
