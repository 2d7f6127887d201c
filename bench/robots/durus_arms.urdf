<?xml version="1.0"?>
<!--
  DURUS WITH ARMS (bench/robots/durus_arms.urdf, written by bench/robots/make_durus_arms.py; do not edit by hand)
  The DURUS model below (legs, foot springs, waist, torso: every figure unchanged) with two arms of four
  revolute joints each on the torso link WaistPitchLink: <Side>ShoulderPitch (+y), <Side>ShoulderRoll (+x),
  <Side>ShoulderYaw (+z), <Side>ElbowPitch (+y). The arms are not DURUS's and not from the source below: their
  figures are round numbers of a humanoid of this size (the generator's docstring lists them). Upper arm 2.5 kg,
  forearm 1.5 kg, 0.4 kg at each of the two shoulder links; 89.9 kg in all, 31 coordinates with the floating
  base. The arms are mirror images: roll and yaw change sign under the mirror y -> -y, pitch does not.

  DURUS, the 23-DOF spring-legged humanoid (AMBER Lab / SRI International), written for hybridc.

  SOURCE AND LICENCE
  The mass, centre-of-mass, inertia, joint placement, joint axis and joint limit figures of this model are
  derived from the DURUS model "durus_model.urdf" (matlab/durus/) and the foot figures from the DURUS test
  script (matlab/durus/test.m) published in the history of FROST, the Fast Robot Optimization and Simulation
  Toolkit (https://github.com/ayonga/frost-dev), Copyright (c) 2016, AMBER Lab @ Georgia Institute of
  Technology, distributed under the BSD 3-Clause License. This file is not a copy of that model: every figure
  has been re-expressed in the frame convention below (the numbers are the source's numbers, permuted and
  sign-changed by the constant rotation of each link frame; nothing was re-measured or refitted). Meshes are
  not included. The licence of the source, whose terms apply to the derived data in this file:

    All components of this project are licensed under the BSD 3-Clause License
    shown below. Where noted in the source code, some portions may
    be subject to other permissive, non-viral licenses.

    Copyright (c) 2016, AMBER Lab @ Georgia Institute of Technology
    All rights reserved.

    Redistribution and use in source and binary forms, with or without
    modification, are permitted provided that the following conditions are met:

     * Redistributions of source code must retain the above copyright notice,
       this list of conditions and the following disclaimer.
     * Redistributions in binary form must reproduce the above copyright
       notice, this list of conditions and the following disclaimer in the
       documentation and/or other materials provided with the distribution.
     * Neither the name of Georgia Institute of Technology nor the names of its
       contributors may be used to endorse or promote products derived from
       this software without specific prior written permission.

    THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
    AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
    IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
    ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT OWNER OR CONTRIBUTORS BE
    LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
    CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
    SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
    INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
    CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
    ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
    POSSIBILITY OF SUCH DAMAGE.

  Later releases of FROST carry the same BSD 3-Clause terms under the notice
  "Copyright (c) 2021, Cyberbotics Lab @ Ohio State University".

  CONVENTIONS
  * World frame: x forward, y left, z up. At the zero configuration (base at the identity, every joint 0)
    every link frame is aligned with the world frame; all <origin> elements have rpy = 0 and every joint
    axis is a coordinate axis. Link frame origins are the joint positions of the source model.
  * Revolute joints, right-hand rule about the axis, positive as stated next to each joint:
      yaw   joints about +z  (WaistYaw, LeftHipYaw, RightHipYaw)
      roll  joints about +x  (WaistRoll, LeftHipRoll, RightHipRoll, LeftAnkleRoll, RightAnkleRoll)
      pitch joints about +y  (WaistPitch, LeftHipPitch, RightHipPitch, LeftKneePitch, RightKneePitch,
                              LeftAnklePitch, RightAnklePitch)
    With pitch about +y, positive pitch moves a segment that hangs below its joint backward. Knee flexion is
    POSITIVE (limits 0 ... pi, 0 = straight leg); positive hip pitch is hip extension (thigh backward);
    positive ankle pitch is plantarflexion (toe down).
  * The passive prismatic foot springs LeftFootSpring / RightFootSpring act along the leg, world +z at the
    zero configuration (the source axis is -x of its spring-link frame). Positive = the foot moves up
    toward the ankle, i.e. compression; range -0.01 ... 0.05 m. Their stiffness, damping and rest position are
    NOT in this file: they are spec parameters of the gait problem.
  * Link and joint names are those of the source. The base link keeps its source name BaseRotZLink; it is
    the pelvis, its origin is the hip-yaw height on the mid-plane, 0.2295 m below the waist joints.

  SIGN FLIPS RELATIVE TO THE SOURCE
  None. Every source joint axis, re-expressed in the world-aligned frames, already points along +x, +y or
  +z as required above, so every coordinate (including the spring) has the same sign and zero as in the
  source model, and the joint limits are the source's. The change of frames is a constant rotation of each
  link frame about its own origin, so the dynamics in these coordinates are identical to the source's.

  COORDINATES
  pinocchio, buildModelFromUrdf(path, JointModelFreeFlyer()): nq = 24, nv = 23,
    q = [x, y, z, qx, qy, qz, qw (base position and unit quaternion),
         LeftHipYaw, LeftHipRoll, LeftHipPitch, LeftKneePitch, LeftAnklePitch, LeftAnkleRoll, LeftFootSpring,
         RightHipYaw, RightHipRoll, RightHipPitch, RightKneePitch, RightAnklePitch, RightAnkleRoll,
         RightFootSpring, WaistYaw, WaistRoll, WaistPitch]
  (pinocchio's depth-first order; v starts with the base twist in the base frame). hybridc's floating base
  gives 23 coordinates: BasePosX, BasePosY, BasePosZ, BaseRotZ, BaseRotY, BaseRotX, then the 17 joints in
  the same order.

  MASS
  Total 80.29545 kg (about 80.3 kg), 18 bodies; the foot points below are massless.

  FOOT POINTS (massless links on fixed joints, children of LeftFootSpringLink / RightFootSpringLink; all lie
  in the sole plane, 0.07149 m below the spring-link origin; the offsets are in the spring-link frame,
  which is world-aligned at the zero configuration)
  * LeftFootContact / RightFootContact: the contact point of the source, (0.07149, 0, 0) in the source's
    spring-link frame = (0, 0, -0.07149) here. The contact normal is the source link's -x axis, which is
    world +z at the zero configuration (up from the ground through the sole). At the zero configuration the
    contact points are at (0, +/-0.1078, -0.97449) in the base frame, the lowest points of the robot.
  * Sole edges about the contact point. The source gives, for both feet, the distances to the rolling edges
    for positive / negative contact moment about the link's y axis, 0.1 / 0.2, and about its z axis,
    0.2 / 0.1. The source link's y axis is world +x and its z axis is world -y, so:
      Toe   0.2 ahead of the contact point   (+x)     LeftToe,  RightToe    (0.2, 0, -0.07149)
      Heel  0.1 behind it                    (-x)     LeftHeel, RightHeel   (-0.1, 0, -0.07149)
      +y (left-hand) edge 0.1, -y (right-hand) edge 0.2, the same for both feet because the source uses one
      geometry for both and its two spring-link frames have the same orientation:
      RightSoleInner (0, 0.1, -0.07149)   RightSoleOuter (0, -0.2, -0.07149)
      LeftSoleOuter  (0, 0.1, -0.07149)   LeftSoleInner  (0, -0.2, -0.07149)
    The fore-aft figures look like a real foot: a 0.30 m long sole with the ankle 0.1 m from the heel,
    consistent with the foot-link centre of mass 0.04 m ahead of the ankle. The lateral figures do not: they
    give a 0.30 m wide sole (0.3 x 0.3 m in all), wider than the 0.2156 m between the two leg axes, so that
    at the zero configuration the two soles would overlap by 0.084 m, and the two feet are not mirror
    images. Treat the side points as the source's contact-wrench (ZMP) bounds, not as the physical outline
    of the sole.
-->
<robot name="durus_arms">

  <!-- base: the pelvis -->
  <link name="BaseRotZLink">
    <inertial>
      <origin xyz="0.01107 -0.00019 0.12791" rpy="0 0 0"/>
      <mass value="4.13245"/>
      <inertia ixx="0.0281" ixy="-1e-05" ixz="-8e-05" iyy="0.00956" iyz="3e-05" izz="0.03139"/>
    </inertial>
  </link>

  <!-- waist and torso -->
  <!-- WaistYaw: positive about +z: the torso turns to the left -->
  <joint name="WaistYaw" type="revolute">
    <origin xyz="0 0 0.2295" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="BaseRotZLink"/>
    <child link="WaistYawLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="WaistYawLink">
    <inertial>
      <origin xyz="-0.00812 -6e-05 -0.04716" rpy="0 0 0"/>
      <mass value="0.93834"/>
      <inertia ixx="0.0012" ixy="0" ixz="-0.00033" iyy="0.00182" iyz="0" izz="0.00164"/>
    </inertial>
  </link>
  <!-- WaistRoll: positive about +x: the torso leans to the right (its top moves toward -y) -->
  <joint name="WaistRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="WaistYawLink"/>
    <child link="WaistRollLink"/>
    <limit lower="-0.785398163397" upper="0.785398163397" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="WaistRollLink">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.12018"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="0.00016"/>
    </inertial>
  </link>
  <!-- WaistPitch: positive about +y: the torso leans forward (its top moves toward +x) -->
  <joint name="WaistPitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="WaistRollLink"/>
    <child link="WaistPitchLink"/>
    <limit lower="-0.785398163397" upper="0.785398163397" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="WaistPitchLink">
    <inertial>
      <origin xyz="-0.07861 -0.00144 0.20457" rpy="0 0 0"/>
      <mass value="30.14264"/>
      <inertia ixx="0.55056" ixy="0.01271" ixz="0.00573" iyy="0.48475" iyz="0.00106" izz="0.61755"/>
    </inertial>
  </link>

  <!-- left arm -->
  <!-- LeftShoulderPitch: positive about +y: the arm swings backward -->
  <joint name="LeftShoulderPitch" type="revolute">
    <origin xyz="-0.07 0.21 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="WaistPitchLink"/>
    <child link="LeftShoulderPitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="150" velocity="10.0"/>
  </joint>
  <link name="LeftShoulderPitchLink">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <!-- LeftShoulderRoll: positive about +x: the left arm moves out to the side -->
  <joint name="LeftShoulderRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="LeftShoulderPitchLink"/>
    <child link="LeftShoulderRollLink"/>
    <limit lower="-0.349065850399" upper="1.57079632679" effort="150" velocity="10.0"/>
  </joint>
  <link name="LeftShoulderRollLink">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <!-- LeftShoulderYaw: positive about +z: the upper arm turns about its own axis, its front to the left -->
  <joint name="LeftShoulderYaw" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="LeftShoulderRollLink"/>
    <child link="LeftShoulderYawLink"/>
    <limit lower="-1.0471975512" upper="1.0471975512" effort="80" velocity="10.0"/>
  </joint>
  <link name="LeftShoulderYawLink">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.01733" ixy="0" ixz="0" iyy="0.01733" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <!-- LeftElbowPitch: positive about +y: the forearm swings backward; flexion (forearm forward) is negative -->
  <joint name="LeftElbowPitch" type="revolute">
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="LeftShoulderYawLink"/>
    <child link="LeftElbowPitchLink"/>
    <limit lower="-2.35619449019" upper="0" effort="80" velocity="10.0"/>
  </joint>
  <link name="LeftElbowPitchLink">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0104" ixy="0" ixz="0" iyy="0.0104" iyz="0" izz="0.0012"/>
    </inertial>
  </link>

  <!-- right arm -->
  <!-- RightShoulderPitch: positive about +y: the arm swings backward -->
  <joint name="RightShoulderPitch" type="revolute">
    <origin xyz="-0.07 -0.21 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="WaistPitchLink"/>
    <child link="RightShoulderPitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="150" velocity="10.0"/>
  </joint>
  <link name="RightShoulderPitchLink">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <!-- RightShoulderRoll: positive about +x: the right arm moves in, toward the torso (out to the side is negative) -->
  <joint name="RightShoulderRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="RightShoulderPitchLink"/>
    <child link="RightShoulderRollLink"/>
    <limit lower="-1.57079632679" upper="0.349065850399" effort="150" velocity="10.0"/>
  </joint>
  <link name="RightShoulderRollLink">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <!-- RightShoulderYaw: positive about +z: the upper arm turns about its own axis, its front to the left -->
  <joint name="RightShoulderYaw" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="RightShoulderRollLink"/>
    <child link="RightShoulderYawLink"/>
    <limit lower="-1.0471975512" upper="1.0471975512" effort="80" velocity="10.0"/>
  </joint>
  <link name="RightShoulderYawLink">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.01733" ixy="0" ixz="0" iyy="0.01733" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <!-- RightElbowPitch: positive about +y: the forearm swings backward; flexion (forearm forward) is negative -->
  <joint name="RightElbowPitch" type="revolute">
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="RightShoulderYawLink"/>
    <child link="RightElbowPitchLink"/>
    <limit lower="-2.35619449019" upper="0" effort="80" velocity="10.0"/>
  </joint>
  <link name="RightElbowPitchLink">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0104" ixy="0" ixz="0" iyy="0.0104" iyz="0" izz="0.0012"/>
    </inertial>
  </link>

  <!-- left leg -->
  <!-- LeftHipYaw: positive about +z: the leg turns its toe to the left -->
  <joint name="LeftHipYaw" type="revolute">
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="BaseRotZLink"/>
    <child link="LeftHipYawLink"/>
    <limit lower="-0.523598775598" upper="0.523598775598" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="LeftHipYawLink">
    <inertial>
      <origin xyz="0.00234 -0.0153 -0.0263" rpy="0 0 0"/>
      <mass value="3.60581"/>
      <inertia ixx="0.02313" ixy="-0.00054" ixz="-0.00121" iyy="0.02175" iyz="0.00391" izz="0.00604"/>
    </inertial>
  </link>
  <!-- LeftHipRoll: positive about +x: the leg swings toward +y (left hip: abduction; right hip: adduction) -->
  <joint name="LeftHipRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="LeftHipYawLink"/>
    <child link="LeftHipRollLink"/>
    <limit lower="-0.349065850399" upper="1.0471975512" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="LeftHipRollLink">
    <inertial>
      <origin xyz="-0.00467 0.05192 -0.02256" rpy="0 0 0"/>
      <mass value="2.98347"/>
      <inertia ixx="0.01384" ixy="0.00068" ixz="-0.00027" iyy="0.00568" iyz="-0.00345" izz="0.01185"/>
    </inertial>
  </link>
  <!-- LeftHipPitch: positive about +y: the thigh swings backward (hip extension) -->
  <joint name="LeftHipPitch" type="revolute">
    <origin xyz="0 0.0148 -0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="LeftHipRollLink"/>
    <child link="LeftHipPitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="LeftHipPitchLink">
    <inertial>
      <origin xyz="0.00558 0.019 -0.15096" rpy="0 0 0"/>
      <mass value="6.80204"/>
      <inertia ixx="0.12999" ixy="-0.00051" ixz="0.00833" iyy="0.13326" iyz="-0.02211" izz="0.02235"/>
    </inertial>
  </link>
  <!-- LeftKneePitch: positive about +y: the shank swings backward relative to the thigh (knee flexion; straight leg = 0) -->
  <joint name="LeftKneePitch" type="revolute">
    <origin xyz="0 0 -0.37" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="LeftHipPitchLink"/>
    <child link="LeftKneePitchLink"/>
    <limit lower="0" upper="3.14159265359" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="LeftKneePitchLink">
    <inertial>
      <origin xyz="0.00365 0.00025 -0.1176" rpy="0 0 0"/>
      <mass value="6.29377"/>
      <inertia ixx="0.06716" ixy="5e-05" ixz="0.00031" iyy="0.0684" iyz="0.0052" izz="0.01553"/>
    </inertial>
  </link>
  <!-- LeftAnklePitch: positive about +y: the toe goes down relative to the shank (plantarflexion) -->
  <joint name="LeftAnklePitch" type="revolute">
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="LeftKneePitchLink"/>
    <child link="LeftAnklePitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="LeftAnklePitchLink">
    <inertial>
      <origin xyz="0.00209 0 0" rpy="0 0 0"/>
      <mass value="0.15469"/>
      <inertia ixx="0.00031" ixy="0" ixz="0" iyy="9e-05" iyz="0" izz="0.00036"/>
    </inertial>
  </link>
  <!-- LeftAnkleRoll: positive about +x: the +y edge of the sole goes up relative to the shank -->
  <joint name="LeftAnkleRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="LeftAnklePitchLink"/>
    <child link="LeftAnkleRollLink"/>
    <limit lower="-0.523598775598" upper="1.0471975512" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="LeftAnkleRollLink">
    <inertial>
      <origin xyz="-0.00229 0 -0.01912" rpy="0 0 0"/>
      <mass value="0.66819"/>
      <inertia ixx="0.00115" ixy="0" ixz="-3e-05" iyy="0.00101" iyz="0" izz="0.00046"/>
    </inertial>
  </link>
  <!-- LeftFootSpring: positive along +z: the foot moves up toward the ankle (spring compression; the leg shortens) -->
  <joint name="LeftFootSpring" type="prismatic">
    <origin xyz="0 0 -0.148" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="LeftAnkleRollLink"/>
    <child link="LeftFootSpringLink"/>
    <limit lower="-0.01" upper="0.05" effort="0.0" velocity="2.0"/>
  </joint>
  <link name="LeftFootSpringLink">
    <inertial>
      <origin xyz="0.03984 0.00037 -0.04583" rpy="0 0 0"/>
      <mass value="1.97295"/>
      <inertia ixx="0.00675" ixy="-0.0001" ixz="8e-05" iyy="0.0131" iyz="0" izz="0.00957"/>
    </inertial>
  </link>

  <!-- left leg: massless foot points on LeftFootSpringLink, all in the sole plane -->
  <link name="LeftFootContact"/>
  <joint name="LeftFootContactJoint" type="fixed">
    <origin xyz="0 0 -0.07149" rpy="0 0 0"/>
    <parent link="LeftFootSpringLink"/>
    <child link="LeftFootContact"/>
  </joint>
  <link name="LeftToe"/>
  <joint name="LeftToeJoint" type="fixed">
    <origin xyz="0.2 0 -0.07149" rpy="0 0 0"/>
    <parent link="LeftFootSpringLink"/>
    <child link="LeftToe"/>
  </joint>
  <link name="LeftHeel"/>
  <joint name="LeftHeelJoint" type="fixed">
    <origin xyz="-0.1 0 -0.07149" rpy="0 0 0"/>
    <parent link="LeftFootSpringLink"/>
    <child link="LeftHeel"/>
  </joint>
  <link name="LeftSoleInner"/>
  <joint name="LeftSoleInnerJoint" type="fixed">
    <origin xyz="0 -0.2 -0.07149" rpy="0 0 0"/>
    <parent link="LeftFootSpringLink"/>
    <child link="LeftSoleInner"/>
  </joint>
  <link name="LeftSoleOuter"/>
  <joint name="LeftSoleOuterJoint" type="fixed">
    <origin xyz="0 0.1 -0.07149" rpy="0 0 0"/>
    <parent link="LeftFootSpringLink"/>
    <child link="LeftSoleOuter"/>
  </joint>

  <!-- right leg -->
  <!-- RightHipYaw: positive about +z: the leg turns its toe to the left -->
  <joint name="RightHipYaw" type="revolute">
    <origin xyz="0 -0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="BaseRotZLink"/>
    <child link="RightHipYawLink"/>
    <limit lower="-0.523598775598" upper="0.523598775598" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="RightHipYawLink">
    <inertial>
      <origin xyz="0.00234 0.0153 -0.0263" rpy="0 0 0"/>
      <mass value="3.60581"/>
      <inertia ixx="0.02313" ixy="0.00054" ixz="-0.00121" iyy="0.02175" iyz="-0.00391" izz="0.00604"/>
    </inertial>
  </link>
  <!-- RightHipRoll: positive about +x: the leg swings toward +y (left hip: abduction; right hip: adduction) -->
  <joint name="RightHipRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="RightHipYawLink"/>
    <child link="RightHipRollLink"/>
    <limit lower="-1.0471975512" upper="0.349065850399" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="RightHipRollLink">
    <inertial>
      <origin xyz="-0.00467 -0.05192 -0.02256" rpy="0 0 0"/>
      <mass value="2.98347"/>
      <inertia ixx="0.01384" ixy="-0.00068" ixz="-0.00027" iyy="0.00568" iyz="0.00345" izz="0.01185"/>
    </inertial>
  </link>
  <!-- RightHipPitch: positive about +y: the thigh swings backward (hip extension) -->
  <joint name="RightHipPitch" type="revolute">
    <origin xyz="0 -0.0148 -0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="RightHipRollLink"/>
    <child link="RightHipPitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="RightHipPitchLink">
    <inertial>
      <origin xyz="0.00558 -0.019 -0.15096" rpy="0 0 0"/>
      <mass value="6.80204"/>
      <inertia ixx="0.12999" ixy="0.00051" ixz="0.00833" iyy="0.13326" iyz="0.02211" izz="0.02235"/>
    </inertial>
  </link>
  <!-- RightKneePitch: positive about +y: the shank swings backward relative to the thigh (knee flexion; straight leg = 0) -->
  <joint name="RightKneePitch" type="revolute">
    <origin xyz="0 0 -0.37" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="RightHipPitchLink"/>
    <child link="RightKneePitchLink"/>
    <limit lower="0" upper="3.14159265359" effort="450.0" velocity="10.0"/>
  </joint>
  <link name="RightKneePitchLink">
    <inertial>
      <origin xyz="0.00365 -0.00025 -0.1176" rpy="0 0 0"/>
      <mass value="6.29377"/>
      <inertia ixx="0.06716" ixy="-5e-05" ixz="0.00031" iyy="0.0684" iyz="-0.0052" izz="0.01553"/>
    </inertial>
  </link>
  <!-- RightAnklePitch: positive about +y: the toe goes down relative to the shank (plantarflexion) -->
  <joint name="RightAnklePitch" type="revolute">
    <origin xyz="0 0 -0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="RightKneePitchLink"/>
    <child link="RightAnklePitchLink"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="RightAnklePitchLink">
    <inertial>
      <origin xyz="0.00209 0 0" rpy="0 0 0"/>
      <mass value="0.15469"/>
      <inertia ixx="0.00031" ixy="0" ixz="0" iyy="9e-05" iyz="0" izz="0.00036"/>
    </inertial>
  </link>
  <!-- RightAnkleRoll: positive about +x: the +y edge of the sole goes up relative to the shank -->
  <joint name="RightAnkleRoll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="RightAnklePitchLink"/>
    <child link="RightAnkleRollLink"/>
    <limit lower="-1.0471975512" upper="0.523598775598" effort="400.0" velocity="10.0"/>
  </joint>
  <link name="RightAnkleRollLink">
    <inertial>
      <origin xyz="-0.00229 0 -0.01912" rpy="0 0 0"/>
      <mass value="0.66819"/>
      <inertia ixx="0.00115" ixy="0" ixz="-3e-05" iyy="0.00101" iyz="0" izz="0.00046"/>
    </inertial>
  </link>
  <!-- RightFootSpring: positive along +z: the foot moves up toward the ankle (spring compression; the leg shortens) -->
  <joint name="RightFootSpring" type="prismatic">
    <origin xyz="0 0 -0.148" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="RightAnkleRollLink"/>
    <child link="RightFootSpringLink"/>
    <limit lower="-0.01" upper="0.05" effort="0.0" velocity="2.0"/>
  </joint>
  <link name="RightFootSpringLink">
    <inertial>
      <origin xyz="0.03984 -0.00037 -0.04583" rpy="0 0 0"/>
      <mass value="1.97295"/>
      <inertia ixx="0.00675" ixy="0.0001" ixz="8e-05" iyy="0.0131" iyz="0" izz="0.00957"/>
    </inertial>
  </link>

  <!-- right leg: massless foot points on RightFootSpringLink, all in the sole plane -->
  <link name="RightFootContact"/>
  <joint name="RightFootContactJoint" type="fixed">
    <origin xyz="0 0 -0.07149" rpy="0 0 0"/>
    <parent link="RightFootSpringLink"/>
    <child link="RightFootContact"/>
  </joint>
  <link name="RightToe"/>
  <joint name="RightToeJoint" type="fixed">
    <origin xyz="0.2 0 -0.07149" rpy="0 0 0"/>
    <parent link="RightFootSpringLink"/>
    <child link="RightToe"/>
  </joint>
  <link name="RightHeel"/>
  <joint name="RightHeelJoint" type="fixed">
    <origin xyz="-0.1 0 -0.07149" rpy="0 0 0"/>
    <parent link="RightFootSpringLink"/>
    <child link="RightHeel"/>
  </joint>
  <link name="RightSoleInner"/>
  <joint name="RightSoleInnerJoint" type="fixed">
    <origin xyz="0 0.1 -0.07149" rpy="0 0 0"/>
    <parent link="RightFootSpringLink"/>
    <child link="RightSoleInner"/>
  </joint>
  <link name="RightSoleOuter"/>
  <joint name="RightSoleOuterJoint" type="fixed">
    <origin xyz="0 -0.2 -0.07149" rpy="0 0 0"/>
    <parent link="RightFootSpringLink"/>
    <child link="RightSoleOuter"/>
  </joint>
</robot>
