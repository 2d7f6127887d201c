<?xml version="1.0"?>
<!--
  PACER: a 3-D point-foot biped with knees, for specs/pacer.yaml. It is not a real robot; the figures are round
  numbers of a small walker, STRIDER's (docs/tutorial/strider.urdf) with hips that also roll:

    link          mass    size                      centre of mass               inertia about it (xx, yy, zz)
    torso         10 kg   0.50 m tall, hips 0.20 m  0.20 m above the hip line    0.21, 0.21, 0.05 kg m^2
    hip (x2)      0.5 kg  the roll-to-pitch housing at the hip joint           0.001 each
    thigh (x2)    3 kg    0.45 m                    0.18 m below the hip         0.05, 0.05, 0.01
    shin (x2)     1.5 kg  0.45 m                    0.20 m below the knee        0.025, 0.025, 0.01
    total         20 kg; the legs are 0.90 m long when straight, the hips 0.20 m apart

  Conventions: x forward, y left, z up. The base link is the torso, whose origin is the middle of the hip line;
  the hips sit 0.10 m to either side. Each leg has a hip roll joint about +x (both legs about +x, so the mirror
  y -> -y negates them), then a hip pitch joint and a knee about +y; the legs hang along -z at zero joint
  angles, a positive hip pitch swings the thigh backwards and a positive knee angle folds the shin backwards.
  Each foot is a massless link fixed at the end of its shin, so that the foot point is the link's origin.
-->
<robot name="pacer">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.20" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.21" ixy="0" ixz="0" iyy="0.21" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <link name="right_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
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
  <link name="left_hip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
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

  <joint name="right_hip_roll" type="revolute">
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="torso"/>
    <child link="right_hip"/>
    <limit lower="-0.6" upper="0.6" effort="60" velocity="20"/>
  </joint>
  <joint name="right_hip_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_hip"/>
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
  <joint name="left_hip_roll" type="revolute">
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="torso"/>
    <child link="left_hip"/>
    <limit lower="-0.6" upper="0.6" effort="60" velocity="20"/>
  </joint>
  <joint name="left_hip_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_hip"/>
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
