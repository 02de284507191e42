<?xml version="1.0"?>
<!-- FANUC M-16iB/20, ESTIMATED dynamics (not FANUC data). Kinematics: ROS-Industrial fanuc_m16ib_support,
     current ("rosi_head", commit 8fee5e3) frame convention. Inertials: links_recommended of
     shared/m16ib/m16ib_model.json (uniform-density convex hulls, 220 kg total, 6 kg wrist-motor lump in link_3).
     Payload: 18.37 kg (paper, section V) as a 0.1 m cube, COM 0.1 m beyond the flange along flange +x.
     Friction (fc) and damping (fv) are the assumed joint-side values; pinocchio RNEA ignores them and
     pathlife adds them itself (models/robot.py). Rotor inertias are in m16ib.toml, not here. -->
<robot name="fanuc_m16ib20">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.01474 0.00174 0.11393" rpy="0 0 0"/>
      <mass value="57.7086"/>
      <inertia ixx="0.81019" ixy="0.00609" ixz="0.01161" iyy="0.92109" iyz="0.00355" izz="1.18637"/>
    </inertial>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.05842 -0.01494 -0.09258" rpy="0 0 0"/>
      <mass value="60.8422"/>
      <inertia ixx="0.95899" ixy="-0.04888" ixz="-0.21501" iyy="1.23694" iyz="-0.0057" izz="0.94887"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="-0 0.15294 0.334" rpy="0 0 0"/>
      <mass value="43.0208"/>
      <inertia ixx="2.75276" ixy="-0" ixz="1e-05" iyy="2.84927" iyz="-0.06711" izz="0.20334"/>
    </inertial>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.03224 -0.0025 0.06333" rpy="0 0 0"/>
      <mass value="39.1728"/>
      <inertia ixx="0.43577" ixy="0.04123" ixz="0.00753" iyy="0.43335" iyz="0.05136" izz="0.46502"/>
    </inertial>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.52131 -0.00573 -0" rpy="0 0 0"/>
      <mass value="16.3937"/>
      <inertia ixx="0.04856" ixy="0.0114" ixz="0" iyy="0.44776" iyz="0" izz="0.46512"/>
    </inertial>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="-0.00747 0.00227 -0.00444" rpy="0 0 0"/>
      <mass value="2.362"/>
      <inertia ixx="0.00319" ixy="2e-05" ixz="-7e-05" iyy="0.00749" iyz="0" izz="0.00708"/>
    </inertial>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.01142 0 -0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00037" ixy="-0" ixz="0" iyy="0.0002" iyz="-0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.525" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="1396.5" velocity="2.8798"/>
    <dynamics friction="69.825" damping="24.246"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="2.7925" effort="1402.3" velocity="2.8798"/>
    <dynamics friction="70.115" damping="24.347"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <origin xyz="0 0 0.77" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.9671" upper="5.0615" effort="382.7" velocity="3.0543"/>
    <dynamics friction="19.135" damping="6.265"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.4907" upper="3.4907" effort="45.2" velocity="6.1087"/>
    <dynamics friction="2.26" damping="0.37"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <origin xyz="0.74 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.4435" upper="2.4435" effort="44.6" velocity="5.9341"/>
    <dynamics friction="2.23" damping="0.376"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-7.854" upper="7.854" effort="32.5" velocity="9.0757"/>
    <dynamics friction="1.625" damping="0.179"/>
  </joint>
  <link name="flange"/>
  <joint name="joint_6-flange" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link_6"/>
    <child link="flange"/>
  </joint>
  <!-- tool0: ROS-I convention, z along flange +x (the approach direction) -->
  <link name="tool0"/>
  <joint name="flange-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
    <parent link="flange"/>
    <child link="tool0"/>
  </joint>
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="18.37"/>
      <inertia ixx="0.0306167" ixy="0" ixz="0" iyy="0.0306167" iyz="0" izz="0.0306167"/>
    </inertial>
  </link>
  <joint name="flange-payload" type="fixed">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="flange"/>
    <child link="payload"/>
  </joint>
</robot>
