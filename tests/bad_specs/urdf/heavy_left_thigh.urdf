<?xml version="1.0"?>
<!--
  RABBIT, the planar five-link point-foot biped, written for hybridc.

  Figures (mass, length, centre-of-mass distance, inertia about the COM about the pitch axis):
    torso  12.0 kg, 0.63 m, COM 0.24 m above the hip,  Iyy 1.33 kg m^2
    femur   6.8 kg, 0.40 m, COM 0.11 m below the hip,  Iyy 0.47 kg m^2
    tibia   3.2 kg, 0.40 m, COM 0.24 m below the knee, Iyy 0.20 kg m^2
  taken from the published RABBIT parameters (Chevallereau et al., IEEE CSM 2003) as listed in the
  five-link walker example of FROST (BSD-3-Clause, (c) AMBER Lab).

  Conventions of this file: x forward, z up, every joint a pitch joint about +y. The base link is the
  torso, whose origin is the hip; the legs hang along -z at zero joint angles. The out-of-plane inertias
  (Ixx, Izz) play no role in planar motion; they are set so that each inertia is physically valid
  (Ixx = Iyy, Izz = 0.01). Joint limits are generous and only make the joints 1-DOF revolute joints.
-->
<robot name="rabbit">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="1.33" ixy="0" ixz="0" iyy="1.33" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="6.8"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.20" ixy="0" ixz="0" iyy="0.20" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="7.48"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.20" ixy="0" ixz="0" iyy="0.20" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_foot"/>
  <link name="left_foot"/>

  <joint name="right_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="right_thigh"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="right_ankle_point" type="fixed">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="right_shin"/>
    <child link="right_foot"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="left_thigh"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="left_ankle_point" type="fixed">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="left_shin"/>
    <child link="left_foot"/>
  </joint>
</robot>
