<?xml version="1.0"?>
<!-- A UR5-like arm for pathlife's tests, written for them: joint placements from Universal Robots'
     published UR5 kinematics (DH: d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915,
     d5 = 0.09465, d6 = 0.0823 m; the ROS-Industrial ur_description layout) and its published link
     masses; centres of mass and inertias are rough solid-cylinder estimates, not UR data. -->
<robot name="ur5_like">
  <link name="base_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.0044333" ixy="0" ixz="0" iyy="0.0044333" iyz="0" izz="0.0072"/></inertial>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="3.7"/><inertia ixx="0.010267" ixy="0" ixz="0" iyy="0.010267" iyz="0" izz="0.00666"/></inertial>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.28" rpy="0 0 0"/><mass value="8.393"/><inertia ixx="0.13389" ixy="0" ixz="0" iyy="0.13389" iyz="0" izz="0.015107"/></inertial>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.25" rpy="0 0 0"/><mass value="2.275"/><inertia ixx="0.030284" ixy="0" ixz="0" iyy="0.030284" iyz="0" izz="0.0023034"/></inertial>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.219"/><inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/></inertial>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.219"/><inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/></inertial>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1879"/><inertia ixx="8.4696e-05" ixy="0" ixz="0" iyy="8.4696e-05" iyz="0" izz="0.00013212"/></inertial>
  </link>
  <link name="tool0"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.15"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.15"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.141593" upper="3.141593" effort="150" velocity="3.15"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.15"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.15"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.15"/>
  </joint>
  <joint name="tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
</robot>
