<?xml version="1.0"?>
<!--
  heeltoe_walker: a planar biped with rigid feet for hybridc's heel-toe tests: tests/specs/robots/springfoot.urdf
  with its foot springs welded (fixed joints), so that a foot can roll onto its heel or toe without a passive
  coordinate in the way. Round figures, not a real robot.

  Conventions: x forward, z up, every revolute joint a pitch joint about +y (hip positive = thigh backward,
  knee positive = flexion, ankle positive = toe down). The base link is the torso, whose origin is the hip; the
  legs hang along -z at zero joint angles.
    torso  10.0 kg, COM 0.20 m above the hip, Iyy 0.40 kg m^2
    thigh   3.0 kg, 0.35 m, COM 0.12 m below the hip, Iyy 0.035
    shin    2.0 kg, 0.35 m, COM 0.15 m below the knee, Iyy 0.020
    foot    0.3 kg at the ankle joint and 0.7 kg 0.03 m ahead of and 0.08 m below it; sole 0.10 m below the
            ankle, toe 0.12 m ahead of the contact point under the ankle, heel 0.06 m behind it
  Total 22 kg. Out-of-plane inertias equal Iyy (they play no role in planar motion).
-->
<robot name="heeltoe_walker">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.4" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/>
    </inertial>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.035"/>
    </inertial>
  </link>
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="right_ankle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.03 0 -0.08" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="right_sole"/>
  <link name="right_toe"/>
  <link name="right_heel"/>
  <joint name="right_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="right_thigh"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <origin xyz="0 0 -0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="right_ankle" type="revolute">
    <origin xyz="0 0 -0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_shin"/>
    <child link="right_ankle"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="right_foot_weld" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="right_ankle"/>
    <child link="right_foot"/>
  </joint>
  <joint name="right_sole_joint" type="fixed">
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <parent link="right_foot"/>
    <child link="right_sole"/>
  </joint>
  <joint name="right_toe_joint" type="fixed">
    <origin xyz="0.12 0 -0.1" rpy="0 0 0"/>
    <parent link="right_foot"/>
    <child link="right_toe"/>
  </joint>
  <joint name="right_heel_joint" type="fixed">
    <origin xyz="-0.06 0 -0.1" rpy="0 0 0"/>
    <parent link="right_foot"/>
    <child link="right_heel"/>
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.035"/>
    </inertial>
  </link>
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="left_ankle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.03 0 -0.08" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="left_sole"/>
  <link name="left_toe"/>
  <link name="left_heel"/>
  <joint name="left_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="left_thigh"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <origin xyz="0 0 -0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="left_ankle" type="revolute">
    <origin xyz="0 0 -0.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_shin"/>
    <child link="left_ankle"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="20"/>
  </joint>
  <joint name="left_foot_weld" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="left_ankle"/>
    <child link="left_foot"/>
  </joint>
  <joint name="left_sole_joint" type="fixed">
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <parent link="left_foot"/>
    <child link="left_sole"/>
  </joint>
  <joint name="left_toe_joint" type="fixed">
    <origin xyz="0.12 0 -0.1" rpy="0 0 0"/>
    <parent link="left_foot"/>
    <child link="left_toe"/>
  </joint>
  <joint name="left_heel_joint" type="fixed">
    <origin xyz="-0.06 0 -0.1" rpy="0 0 0"/>
    <parent link="left_foot"/>
    <child link="left_heel"/>
  </joint>
</robot>
