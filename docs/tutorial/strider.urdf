<?xml version="1.0"?>
<!--
  STRIDER: a planar five-link biped with knees and point feet, for the tutorial docs/adding-a-robot.md.
  It is not a real robot; the figures are round numbers of a small walker:

    link    mass    length   centre of mass              Iyy about the centre of mass
    torso   10 kg   0.50 m   0.20 m above the hip        0.21 kg m^2 (a 0.5 m rod)
    thigh    3 kg   0.45 m   0.18 m below the hip        0.05 kg m^2
    shin   1.5 kg   0.45 m   0.20 m below the knee       0.025 kg m^2
    total   19 kg; the legs are 0.90 m long when straight

  Conventions: x forward, z up, every joint a pitch joint about +y. The base link is the torso, whose origin
  is the hip; the legs hang along -z at zero joint angles. A positive knee angle folds the shin backwards.
  Each foot is a massless link fixed at the end of its shin, so that the foot point is the link's origin.
  Ixx = Iyy and Izz = 0.01 make each inertia physically valid; they play no role in planar motion.
-->
<robot name="strider">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.20" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.21" ixy="0" ixz="0" iyy="0.21" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.18" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="right_foot"/>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.18" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="left_foot"/>

  <joint name="right_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="right_thigh"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="20"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <limit lower="0" upper="1.6" effort="60" velocity="20"/>
  </joint>
  <joint name="right_ankle" type="fixed">
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <parent link="right_shin"/>
    <child link="right_foot"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="left_thigh"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="20"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <limit lower="0" upper="1.6" effort="60" velocity="20"/>
  </joint>
  <joint name="left_ankle" type="fixed">
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <parent link="left_shin"/>
    <child link="left_foot"/>
  </joint>
</robot>
