<?xml version="1.0"?>
<!-- a Phantom-like 3-DOF haptic master; by make_robots.py -->
<robot name="haptic_3dof">
  <!-- the desk stand, fixed to the world -->
  <link name="base">
  </link>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7" upper="1.7" effort="1" velocity="10"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5.375e-05" ixy="0" ixz="0" iyy="5.375e-05" iyz="0" izz="6.75e-05"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.7" effort="1" velocity="10"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.0675 0 0" rpy="0 1.57079632679 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.2085e-05" ixy="0" ixz="0" iyy="9.2085e-05" iyz="0" izz="1.92e-06"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.135 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="1" velocity="10"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.0675 0 0" rpy="0 1.57079632679 0"/>
      <mass value="0.045"/>
      <inertia ixx="6.874875e-05" ixy="0" ixz="0" iyy="6.874875e-05" iyz="0" izz="8.1e-07"/>
    </inertial>
  </link>
  <joint name="stylus_mount" type="fixed">
    <parent link="forearm"/>
    <child link="stylus"/>
    <origin xyz="0.135 0 0" rpy="0 0.3 0"/>
  </joint>
  <link name="stylus">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.67916666667e-05" ixy="0" ixz="0" iyy="1.67916666667e-05" iyz="0" izz="2.5e-07"/>
    </inertial>
  </link>
</robot>
