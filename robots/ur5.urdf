<?xml version="1.0"?>
<!-- Written by tools/arms/make-urdfs.py: UR5 (CB3) from Universal Robots' DH
     parameters, masses and centres of mass (as quoted by Corke's Robotics Toolbox,
     mdl_ur5.m); inertias are solid cylinders (ours). See docs/arms.md. -->
<robot name="ur5">
  <link name="base_link"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.0 -0.0019300000000000016 0.063549" rpy="1.5707963267948966 0.0 0.0"/>
      <mass value="3.7"/>
      <inertia ixx="0.010267499999999999" ixy="0.0" ixz="0.0" iyy="0.00666" iyz="0.0" izz="0.010267499999999999"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 0.0 0.089159" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0.0 0.11336" rpy="0.0 0.0 0.0"/>
      <mass value="8.393"/>
      <inertia ixx="0.0151074" ixy="0.0" ixz="0.0" iyy="0.13388583541666668" iyz="0.0" izz="0.13388583541666668"/>
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.24225 0.0 0.0265" rpy="0.0 0.0 0.0"/>
      <mass value="2.33"/>
      <inertia ixx="0.004194" ixy="0.0" ixz="0.0" iyy="0.03197149546875" iyz="0.0" izz="0.03197149546875"/>
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0.0 -0.01634 0.10735" rpy="1.5707963267948966 0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.00207991875" ixy="0.0" ixz="0.0" iyy="0.0012342375" iyz="0.0" izz="0.00207991875"/>
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.0 0.0 0.10915" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0.0 0.01634 0.09645" rpy="-1.5707963267948966 0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.00207991875" ixy="0.0" ixz="0.0" iyy="0.0012342375" iyz="0.0" izz="0.00207991875"/>
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0.0 0.0 0.081141" rpy="0.0 0.0 0.0"/>
      <mass value="0.1897"/>
      <inertia ixx="8.5507275e-05" ixy="0.0" ixz="0.0" iyy="8.5507275e-05" iyz="0.0" izz="0.0001333828125"/>
    </inertial>
  </link>
  <joint name="tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0 0.0823" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tool0"/>
</robot>
