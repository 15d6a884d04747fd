<?xml version="1.0"?>
<!-- Written by tools/arms/make-urdfs.py: the planar two-link arm of Spong,
     Hutchinson & Vidyasagar (2006, sec. 7.4) with uniform rods, m = 1 kg, l = 1 m,
     in the vertical x-z plane; friction ours. See docs/arms.md. -->
<robot name="planar-2link">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200.0" velocity="10.0"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0002" ixy="0.0" ixz="0.0" iyy="0.08343333333333335" iyz="0.0" izz="0.08343333333333335"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200.0" velocity="10.0"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0002" ixy="0.0" ixz="0.0" iyy="0.08343333333333335" iyz="0.0" izz="0.08343333333333335"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tool"/>
</robot>
