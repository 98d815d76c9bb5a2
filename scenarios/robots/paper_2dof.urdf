<?xml version="1.0"?>
<!-- the paper's 2-DOF arm; written by make_robots.py -->
<robot name="paper_2dof">
  <link name="base">
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.032136" ixy="0" ixz="0" iyy="0.032136" iyz="0" izz="0.05356"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 -0.07225 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.02485079625" ixy="0" ixz="0" iyy="0.02485079625" iyz="0" izz="0.04141799375"/>
    </inertial>
  </link>
</robot>
